"""Collective thrust in Newtons <-> the normalised thrust of SET_ATTITUDE_TARGET.

The controller commands thrust in Newtons; PX4 and ArduPilot take a normalised thrust
``u`` in [0, 1] that is linear in force: each linearises its own motors (PX4 inverts
THR_MDL_FAC per motor, FunctionMotors::updateValues in src/lib/mixer_module; ArduPilot
inverts MOT_THST_EXPO in AP_Motors_Thrust_Linearization.cpp), so a companion must not
invert that curve again. :class:`ThrustModel` is ``u = T / T_max``, with ``T_max`` taken
as ``m g / u_hover`` from the autopilot's hover thrust parameter;
:class:`HoverThrustEstimator` learns, in flight, the ratio ``k`` of the thrust the vehicle
really produces to the thrust the model predicts (battery sag, a wrong hover parameter),
and from it the normalised hover thrust, as PX4's ``mc_hover_thrust_estimator`` does.
See docs/firmware.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class ThrustModel:
    """``T = T_max u``; ``max_thrust_n`` = T_max [N] (the thrust at u = 1)."""

    max_thrust_n: float

    def __post_init__(self) -> None:
        if not self.max_thrust_n > 0:
            raise ValueError(f"max thrust must be > 0 N (got {self.max_thrust_n})")

    def newtons(self, u: float) -> float:
        """Thrust [N] the model predicts for normalised thrust ``u`` (clipped to [0, 1])."""
        return self.max_thrust_n * min(max(u, 0.0), 1.0)

    def normalise(self, thrust_n: float) -> float:
        """Normalised thrust ``u`` in [0, 1] for ``thrust_n`` [N] (clipped; NaN -> 0)."""
        if not math.isfinite(thrust_n) or thrust_n <= 0.0:
            return 0.0
        return min(thrust_n / self.max_thrust_n, 1.0)


class HoverThrustEstimator:
    """Scalar Kalman filter on the thrust scale ``k`` = real thrust / modelled thrust.

    Measurement model (world z up): ``a_up + g = k T_cmd R33 / m``, with ``a_up`` the
    vertical acceleration from successive velocity samples (low-passed), ``T_cmd`` the
    thrust the model was asked for over that interval [N], ``R33`` the cosine of the tilt,
    ``m`` the nominal mass [kg]. ``k`` is a random walk (``process_std`` per sqrt(s)); it
    is only updated in flight (``airborne``) and with tilt below 35 deg.
    ``hover_thrust`` = the normalised thrust that holds ``m g`` given ``k``.
    """

    def __init__(
        self,
        model: ThrustModel,
        mass_kg: float,
        gravity_m_s2: float,
        *,
        process_std: float = 0.05,
        accel_std_m_s2: float = 1.0,
        accel_tau_s: float = 0.05,
    ) -> None:
        self.model = model
        self.mass_kg = mass_kg
        self.g = gravity_m_s2
        self._q = process_std**2
        self._r = accel_std_m_s2**2
        self._tau = accel_tau_s
        self.reset()

    def reset(self) -> None:
        self.scale = 1.0
        self.variance = 0.1**2
        self._last_t: float | None = None
        self._last_v = 0.0
        self._accel = 0.0
        self._thrust = 0.0
        self.updates = 0

    @property
    def hover_thrust(self) -> float:
        """Normalised thrust [0, 1] that holds the nominal weight with the current ``k``."""
        return self.model.normalise(self.mass_kg * self.g / max(self.scale, 1.0e-3))

    def corrected_thrust_n(self, thrust_n: float) -> float:
        """Thrust to ask the model for so that the vehicle produces ``thrust_n`` [N]."""
        return thrust_n / max(self.scale, 1.0e-3)

    def update(
        self, t_s: float, v_up_m_s: float, thrust_cmd_n: float, r33: float, airborne: bool
    ) -> None:
        """One sample: time [s], vertical velocity [m/s], commanded thrust [N], cos(tilt)."""
        last_t, last_v = self._last_t, self._last_v
        self._last_t, self._last_v = t_s, v_up_m_s
        if last_t is None:
            self._thrust = thrust_cmd_n
            return
        dt = t_s - last_t
        if not 0.0 < dt <= 0.1:
            return
        alpha = dt / (self._tau + dt)
        self._accel += alpha * ((v_up_m_s - last_v) / dt - self._accel)
        self._thrust += alpha * (thrust_cmd_n - self._thrust)
        if not airborne or r33 < math.cos(math.radians(35.0)):
            return
        h = self._thrust * r33 / self.mass_kg
        if h < 0.2 * self.g:
            return
        self.variance += self._q * dt
        gain = self.variance * h / (h * h * self.variance + self._r)
        self.scale += gain * (self._accel + self.g - h * self.scale)
        self.scale = min(max(self.scale, 0.3), 3.0)
        self.variance *= 1.0 - gain * h
        self.updates += 1
