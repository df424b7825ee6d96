"""Touchdown evidence from the accelerometer: the vehicle rests on something at low thrust.

A landing's touchdown is normally seen in the estimate (height and vertical speed) or in the
autopilot's land detector. Both read the height estimate, and on PX4 SIH ground contact can
upset EKF2's height by more than a metre (``../shared/firmware/px4-sih/README.md``, "Known SIH
artefacts"): the estimate then climbs while the vehicle sits on the ground, PX4's
MulticopterLandDetector never sees ground contact (``_get_ground_contact_state`` needs
``|vz| <= LNDMC_Z_VEL_MAX``, 0.25 m/s) and refuses the disarm. The accelerometer does not
read the estimate: the specific force ``|f|`` (HIGHRES_IMU, body frame [m/s^2]) is about g
when something bears the vehicle's weight and about thrust / mass when it falls; PX4 calls
``|f| < 2 m/s^2`` free fall (``_get_freefall_state``).

The vehicle counts as *supported* after ``SUPPORTED_S`` of IMU time in which, on every
sample: the thrust is at most ``LOW_THRUST_WEIGHT_FRACTION`` of the weight (the rotors
cannot bear it: airborne, ``|f|`` would be that fraction of g plus drag, below the band),
``|f|`` is above ``FREE_FALL_M_S2`` (not falling), the estimate's vertical speed is below
``MAX_VERTICAL_SPEED_M_S`` (no fall at terminal speed, where drag bears the weight), and the
mean ``|f|`` over the run lies in ``SUPPORTED_BAND`` x g. One sample that breaks a condition
starts the run again. No IMU, no evidence.
"""

from __future__ import annotations

import math

from ..vehicle.view import VehicleView

#: standard gravity [m/s^2]
G_M_S2 = 9.80665
#: PX4's free-fall threshold on |f| (MulticopterLandDetector::_get_freefall_state) [m/s^2]
FREE_FALL_M_S2 = 2.0
#: low thrust: at most this fraction of the weight (airborne, |f| would be about this x g
#: plus drag: on SIH, 1 N/(m/s) per kg, 0.2 g at the 2 m/s speed limit; PX4's maybe-landed
#: without climb-rate control: MPC_MANTHR_MIN + 0.01 = 0.09, 18 % of its hover thrust 0.5)
LOW_THRUST_WEIGHT_FRACTION = 0.35
#: the mean |f| over the run, as a multiple of g: the ground bears the weight
SUPPORTED_BAND = (0.8, 1.25)
#: faster than this vertically (the estimate) is no rest, whatever the IMU says [m/s]
MAX_VERTICAL_SPEED_M_S = 2.0
#: supported this long (IMU clock): touchdown evidence [s]
SUPPORTED_S = 2.0
#: IMU samples a run needs before it counts (at 50 Hz: 0.4 s)
MIN_SAMPLES = 20


class SupportEvidence:
    """The current run of supported IMU samples at low thrust (module docstring)."""

    def __init__(self) -> None:
        self._seen = 0
        self.reset()

    def reset(self) -> None:
        """Start again: the next supported sample begins a new run."""
        self._since_s: float | None = None
        self._last_s = math.nan
        self._sum = 0.0
        self._n = 0

    def observe(self, view: VehicleView, *, low_thrust: bool, v_up_m_s: float) -> None:
        """One cycle: ``low_thrust`` (the thrust sent is low, :data:`LOW_THRUST_WEIGHT_FRACTION`),
        the estimate's vertical speed [m/s], and the IMU sample of ``view`` if it is new."""
        new = view.imu_count != self._seen
        self._seen = view.imu_count
        if not low_thrust or not abs(v_up_m_s) <= MAX_VERTICAL_SPEED_M_S:
            self.reset()
            return
        if not new:
            return
        f, t = view.specific_force_m_s2, view.imu_t_s
        if not (math.isfinite(f) and math.isfinite(t)) or f < FREE_FALL_M_S2:
            self.reset()
            return
        if self._since_s is None or t < self._last_s:
            self.reset()
            self._since_s = t
        self._last_s = t
        self._sum += f
        self._n += 1

    @property
    def mean_m_s2(self) -> float:
        """The run's mean |f| [m/s^2] (NaN without samples)."""
        return self._sum / self._n if self._n else math.nan

    @property
    def run_s(self) -> float:
        """How long the current run has lasted on the IMU clock [s] (0 without one)."""
        return 0.0 if self._since_s is None else self._last_s - self._since_s

    def held_s(self) -> float:
        """How long the vehicle has been supported [s]: the run's length once it has
        ``MIN_SAMPLES`` samples with a mean in the band, else 0."""
        lo, hi = SUPPORTED_BAND
        if self._n < MIN_SAMPLES or not lo * G_M_S2 <= self.mean_m_s2 <= hi * G_M_S2:
            return 0.0
        return self.run_s

    def describe(self) -> str:
        return (
            f"specific force {self.mean_m_s2:.2f} m/s^2 (g {G_M_S2:g}) over {self.run_s:.1f} s "
            f"of {self._n} IMU samples at low thrust, none below {FREE_FALL_M_S2:g} m/s^2"
        )
