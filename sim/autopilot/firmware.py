"""What the real firmware does beyond the cascade: the facts of ``mcopter-sim --firmware``.

Each fact names the autopilot's source file (PX4-Autopilot main 752ecd3, ArduPilot master
64a9c78, the builds in ../shared/firmware) and what was measured there (docs/firmware.md).

PX4 (SIH quad X):

- estimator rate: EKF2 publishes ``vehicle_odometry`` / ``vehicle_local_position`` /
  ``vehicle_attitude`` once per filter update, every ``EKF2_PREDICT_US`` (10 ms) rounded up
  to whole IMU samples (SIH's 250 Hz): 8 ms, 125 Hz (src/modules/ekf2/EKF2.cpp,
  ``_imu_update``; measured 125 Hz). The MAVLink streams send only a topic that updated
  (src/modules/mavlink/streams/ODOMETRY.hpp, ``_vehicle_odometry_sub.update``), so a
  stream requested faster (SET_MESSAGE_INTERVAL 4 ms, ACCEPTED) still carries 125 Hz.
- estimate error: SIH's GPS and accelerometer noise leave EKF2's velocity off by
  0.2-0.6 m/s for seconds (ULog: velocity and position disagree); modelled as a
  first-order Gauss-Markov velocity error (:class:`EstimateError`).
- land detector: three stages (ground contact, maybe landed, landed), each held for a
  third of LNDMC_TRIG_TIME (1 s; src/modules/land_detector/land_detector_params_mc.c)
  times the hysteresis factor 3 of a vehicle without a distance sensor
  (MulticopterLandDetector.cpp, ``_set_hysteresis_factor``): 1 s per stage, as the SIH
  ULog's ``vehicle_land_detected`` shows (touchdown +1.0 s ground contact, +2.0 s maybe
  landed, +3.0 s landed). Conditions: low thrust (below MPC_THR_MIN + 0.3 (MPC_THR_HOVER -
  MPC_THR_MIN), ``_has_low_throttle``), |v_z| < LNDMC_Z_VEL_MAX 0.25 m/s, |v_xy| <
  LNDMC_XY_VEL_MAX 1.5 m/s, rotation < LNDMC_ROT_MAX 20 deg/s; "landed" leaves at once on
  lift-off (takeoff detection). Commander refuses a disarm while not landed
  (src/modules/commander/Commander.cpp, ``disarm``: event
  ``commander_disarm_denied_not_landed``).
- thrust meaning: the allocator's per-motor thrust becomes the motor command through the
  inverse of ``THR_MDL_FAC`` (src/lib/mixer_module/functions/FunctionMotors.hpp,
  ``updateValues``); SIH's motor is linear (THR_MDL_FAC 0 exact). The simulated motor's
  curve is SIM_THR_CURVE: when the two differ the input is no longer linear in force.
- refusals as EVENT (id 410) only, STATUSTEXT only to a link that heard a MAV_TYPE_GCS
  heartbeat (src/modules/mavlink/streams/STATUSTEXT.hpp, ``is_gcs_connected``).

ArduPilot (ArduCopter SITL quad):

- arming delay: the motors stay shut down ARMING_DELAY_SEC (2 s, ArduCopter/config.h;
  ArduCopter/motors.cpp ``ap.in_arming_delay``) after the arm, then spool up over
  MOT_SPOOL_TIME (0.5 s, libraries/AP_Motors/AP_MotorsMulticopter.cpp,
  ``output_logic``): measured lift-off 3.06 s after the ACK.
- thrust: the input is linear in force after ArduPilot inverts MOT_THST_EXPO
  (libraries/AP_Motors/AP_Motors_Thrust_Linearization.cpp, ``apply_thrust_curve_and_volt_
  scaling``); SITL's motor has propExpo 0.65 = MOT_THST_EXPO (libraries/SITL/SIM_Frame.cpp).
- ATC_ANGLE_BOOST: the GUIDED_NOGPS thrust is divided by cos(tilt) (at least 0.1) and
  faded out inverted (libraries/AC_AttitudeControl/AC_AttitudeControl_Multi.cpp,
  ``get_throttle_boosted``; ArduCopter/mode_guided.cpp sets it for a thrust target).
- land detector: throttle at its lower limit and the 1 Hz low-passed acceleration below
  1 m/s^2 for LAND_DETECTOR_TRIGGER_SEC (1 s, ArduCopter/land_detector.cpp); a MAVLink
  disarm is refused until it says landed (ArduCopter/AP_Arming_Copter.cpp, ``disarm``).
- FS_GCS_ENABLE (default 0): no HEARTBEAT of MAV_GCS_SYSID (255) for FS_GCS_TIMEOUT (5 s)
  while armed: 1 RTL, 5 LAND (others: LAND), disarm if landed (ArduCopter/events.cpp,
  ``failsafe_gcs_check``, ``failsafe_gcs_on_event``).
- ODOMETRY: not a stream of ArduCopter (libraries/GCS_MAVLink/GCS_Common.cpp,
  ``mavlink_id_to_ap_message_id`` has no ODOMETRY): SET_MESSAGE_INTERVAL is DENIED.
- attitude and rate inputs: the angle P gains are ATC_ANG_{RLL,PIT,YAW}_P (4.5, read by
  fly too); a body-rate input is not passed to the rate loop but integrated into the
  attitude target, which the angle P holds (AC_AttitudeControl.cpp,
  ``input_rate_bf_roll_pitch_yaw``, ``attitude_controller_run_quat``; :mod:`.rate_input`),
  so ArduPilot adds an integral of the rate error to the companion's law.
- GUIDED_NOGPS takes only SET_ATTITUDE_TARGET (ArduCopter/mode_guided_nogps.cpp runs
  ``angle_control_run`` only): position and velocity targets are ignored, and so is
  MAV_CMD_NAV_TAKEOFF (``ModeGuidedNoGPS`` has no user take-off).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .modes import SimPersonality

#: PX4 EKF2's output period on SIH: EKF2_PREDICT_US 10 ms in whole 4 ms IMU samples [s].
PX4_ESTIMATOR_PERIOD_S = 0.008
#: ArduCopter SITL: the state rate its streams reach (measured 200 Hz, docs/firmware.md) [s].
ARDUPILOT_ESTIMATOR_PERIOD_S = 0.005
#: ArduCopter/config.h ARMING_DELAY_SEC [s].
ARMING_DELAY_S = 2.0
#: ArduCopter/land_detector.cpp LAND_DETECTOR_TRIGGER_SEC [s] and its acceleration limit.
AP_LAND_TRIGGER_S = 1.0
AP_LAND_ACCEL_MAX_M_S2 = 1.0
#: PX4 ``_has_low_throttle``: below MPC_THR_MIN + this fraction of (hover - min).
PX4_LOW_THROTTLE_FRACTION = 0.3
#: PX4 MulticopterLandDetector: hysteresis factor without a distance-to-bottom sensor.
PX4_HYSTERESIS_FACTOR = 3
#: ArduCopter: the throttle's lower limit flag, as a fraction of hover thrust (12.5 %).
AP_LOW_THROTTLE_FRACTION = 0.125


@dataclass(frozen=True, slots=True)
class EstimateErrorSpec:
    """Velocity error of the estimator: a Gauss-Markov process (1-sigma per axis ENU [m/s],
    time constant ``tau_s``) through a first-order lag of ``smooth_s`` (a filter's error is
    smooth, not white at its output rate); the position estimate stays GPS-anchored."""

    sigma_m_s: tuple[float, float, float]
    tau_s: float
    smooth_s: float = 0.5


#: PX4 SIH / EKF2: 0.25 m/s horizontally over 3 s (docs/firmware.md: 0.2-0.6 m/s for
#: seconds); ArduCopter SITL / EKF3 tracks its ideal sensors to a few cm/s.
ESTIMATE_ERRORS = {
    SimPersonality.PX4: EstimateErrorSpec((0.25, 0.25, 0.05), 3.0, 0.5),
    SimPersonality.ARDUPILOT: EstimateErrorSpec((0.02, 0.02, 0.01), 3.0, 0.5),
}


def estimator_period_s(personality: SimPersonality) -> float:
    """How often the estimator publishes the state the state streams carry [s]."""
    if personality is SimPersonality.PX4:
        return PX4_ESTIMATOR_PERIOD_S
    return ARDUPILOT_ESTIMATOR_PERIOD_S


class EstimateError:
    """Seeded smoothed Gauss-Markov velocity error, advanced once per estimator update; the
    process is scaled so that the smoothed output keeps ``sigma_m_s``."""

    def __init__(self, spec: EstimateErrorSpec, seed: int) -> None:
        self.spec = spec
        self._rng = np.random.default_rng([seed, 0x45_4B_46])  # "EKF": its own stream
        self._t_s = 0.0
        self._markov = np.zeros(3)
        self.v_err_enu = np.zeros(3)
        # var of a first-order lag (smooth_s) of a Gauss-Markov (tau_s): tau / (tau + smooth)
        gain = math.sqrt((spec.tau_s + spec.smooth_s) / spec.tau_s)
        self._sigma = gain * np.asarray(spec.sigma_m_s, dtype=float)

    def at(self, t_s: float) -> np.ndarray:
        """The velocity error ENU [m/s] at time ``t_s`` (advanced over the gap)."""
        dt = t_s - self._t_s
        if dt > 0.0:
            a = math.exp(-dt / self.spec.tau_s)
            noise = self._rng.standard_normal(3)
            self._markov = a * self._markov + self._sigma * math.sqrt(1.0 - a * a) * noise
            b = math.exp(-dt / self.spec.smooth_s) if self.spec.smooth_s > 0.0 else 0.0
            self.v_err_enu = b * self.v_err_enu + (1.0 - b) * self._markov
            self._t_s = t_s
        return self.v_err_enu


def thrust_curve(u: float, factor: float) -> float:
    """Force fraction of motor command ``u`` in [0, 1] for curve ``factor`` (THR_MDL_FAC /
    MOT_THST_EXPO): ``(1 - f) u + f u^2``."""
    return (1.0 - factor) * u + factor * u * u


def inverse_thrust_curve(t: float, factor: float) -> float:
    """The motor command of force fraction ``t``: the firmware's inversion of its curve
    (FunctionMotors::updateValues; AP_Motors_Thrust_Linearization::apply_thrust_curve)."""
    t = min(max(t, 0.0), 1.0)
    if abs(factor) < 1e-6:
        return t
    a = 1.0 - factor
    return (-a + math.sqrt(a * a + 4.0 * factor * t)) / (2.0 * factor)


def angle_boost(thrust: float, cos_tilt: float) -> float:
    """ArduPilot's ``get_throttle_boosted``: thrust / cos(tilt), faded out past 84 deg."""
    inverted = min(max(10.0 * cos_tilt, 0.0), 1.0)
    return min(thrust * inverted / min(max(cos_tilt, 0.1), 1.0), 1.0)


def spool_fraction(t_since_arm_s: float, spool_time_s: float) -> float:
    """ArduCopter: 0 during the arming delay, then a ramp to 1 over MOT_SPOOL_TIME."""
    t = t_since_arm_s - ARMING_DELAY_S
    if t <= 0.0:
        return 0.0
    if spool_time_s <= 0.0:
        return 1.0
    return min(t / spool_time_s, 1.0)


class LandDetector:
    """PX4's three-stage or ArduCopter's one-stage land detector on the estimate.

    :meth:`update` once per physics step; :attr:`landed` starts True (on the ground at
    boot) and drops at once when the vehicle leaves the ground.
    """

    def __init__(self, personality: SimPersonality) -> None:
        self.personality = personality
        self.landed = True
        self.stage = 3  # PX4: 0 air, 1 ground contact, 2 maybe landed, 3 landed
        self._since: float | None = None
        self._accel_lp = 0.0
        self._last_v: np.ndarray | None = None
        self._last_t = 0.0

    def update(
        self,
        t_s: float,
        *,
        on_ground: bool,
        low_thrust: bool,
        v_enu: tuple[float, float, float],
        w_flu: tuple[float, float, float],
        trigger_s: float,
    ) -> bool:
        """Advance to ``t_s``; True when the state changed to landed this step."""
        accel = self._accel(t_s, np.asarray(v_enu, dtype=float))
        if not on_ground:
            self.landed, self.stage, self._since = False, 0, None
            return False
        if self.personality is SimPersonality.PX4:
            calm = (
                abs(v_enu[2]) < 0.25
                and math.hypot(v_enu[0], v_enu[1]) < 1.5
                and max(abs(w) for w in w_flu) < math.radians(20.0)
            )
            ok = low_thrust and calm
        else:
            ok = low_thrust and accel < AP_LAND_ACCEL_MAX_M_S2
        if not ok:
            self._since = None
            if self.personality is SimPersonality.PX4 and not self.landed:
                self.stage = 0
            return False
        if self.landed:
            return False
        if self._since is None:
            self._since = t_s
        held = t_s - self._since
        if self.personality is SimPersonality.PX4:
            stage_s = trigger_s / 3.0 * PX4_HYSTERESIS_FACTOR
            self.stage = min(3, int(held / stage_s))
            done = held >= 3.0 * stage_s
        else:
            done = held >= trigger_s
        if done:
            self.landed, self.stage = True, 3
        return done

    def _accel(self, t_s: float, v: np.ndarray) -> float:
        """The acceleration magnitude low-passed at 1 Hz (ArduCopter's land filter) [m/s^2]."""
        dt = t_s - self._last_t
        if self._last_v is not None and dt > 0.0:
            raw = float(np.linalg.norm(v - self._last_v) / dt)
            alpha = 1.0 - math.exp(-2.0 * math.pi * 1.0 * dt)
            self._accel_lp += alpha * (raw - self._accel_lp)
        self._last_v, self._last_t = v, t_s
        return self._accel_lp
