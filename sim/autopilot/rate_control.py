"""PX4's multicopter rate controller (``RateControl``), body FLU.

``torque_n = P e + I - D dw/dt + FF w_sp`` per axis, ``e = w_sp - w`` [rad/s], output in
PX4's normalised torque units (see :mod:`.allocation`). The derivative acts on the
measured angular acceleration, low-passed at IMU_DGYRO_CUTOFF (30 Hz); the integral is
updated only in the air, weighted by ``max(0, 1 - (e / 400 deg/s)^2)`` and clamped to
MC_*R_INT_LIM. The gains are sign-symmetric, so running the loop in FLU instead of PX4's
FRD changes nothing. Default gains: PX4's (MC_ROLLRATE_P 0.15, _I 0.2, _D 0.003;
MC_PITCHRATE_* the same; MC_YAWRATE_P 0.2, _I 0.1, _D 0; integrator limits 0.3).
ArduPilot's AC_PID also low-passes the rate error before P and I (ATC_RAT_*_FLTE; yaw
2.5 Hz by default): ``error_filter_hz`` (0: none).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

Vec = tuple[float, float, float]
_I_FACTOR_RATE = math.radians(400.0)


@dataclass(frozen=True, slots=True)
class RateGains:
    """Per-axis (roll, pitch, yaw) gains of the rate loop, PX4 defaults."""

    p: Vec = (0.15, 0.15, 0.2)
    i: Vec = (0.2, 0.2, 0.1)
    d: Vec = (0.003, 0.003, 0.0)
    ff: Vec = (0.0, 0.0, 0.0)
    int_lim: Vec = (0.3, 0.3, 0.3)
    dgyro_cutoff_hz: float = 30.0
    error_filter_hz: Vec = (0.0, 0.0, 0.0)


class RateController:
    """Stateful rate PID; call :meth:`update` once per rate-loop period."""

    def __init__(self, gains: RateGains | None = None) -> None:
        self.gains = gains or RateGains()
        self.reset()

    def reset(self) -> None:
        """Zero the integrator and the derivative filter."""
        self.integral = [0.0, 0.0, 0.0]
        self._last_w: Vec | None = None
        self._accel = [0.0, 0.0, 0.0]
        self._error: list[float] | None = None

    def update(self, w_sp: Vec, w: Vec, dt_s: float, landed: bool) -> Vec:
        """Normalised torque (roll, pitch, yaw) FLU for rate setpoint ``w_sp`` at rates ``w``."""
        g = self.gains
        if self._last_w is not None and dt_s > 0.0:
            alpha = 1.0 - math.exp(-2.0 * math.pi * g.dgyro_cutoff_hz * dt_s)
            for k in range(3):
                raw = (w[k] - self._last_w[k]) / dt_s
                self._accel[k] += alpha * (raw - self._accel[k])
        self._last_w = (w[0], w[1], w[2])
        errors = self._filtered_error(w_sp, w, dt_s)
        out = []
        for k in range(3):
            e = errors[k]
            out.append(g.p[k] * e + self.integral[k] - g.d[k] * self._accel[k] + g.ff[k] * w_sp[k])
            if not landed:
                f = e / _I_FACTOR_RATE
                i_factor = max(0.0, 1.0 - f * f)
                value = self.integral[k] + i_factor * g.i[k] * e * dt_s
                if math.isfinite(value):
                    lim = g.int_lim[k]
                    self.integral[k] = min(max(value, -lim), lim)
        return (out[0], out[1], out[2])

    def _filtered_error(self, w_sp: Vec, w: Vec, dt_s: float) -> list[float]:
        """The rate error per axis, low-passed where ``error_filter_hz`` is set."""
        raw = [w_sp[k] - w[k] for k in range(3)]
        if self._error is None:
            self._error = raw
            return raw
        for k, hz in enumerate(self.gains.error_filter_hz):
            alpha = 1.0 - math.exp(-2.0 * math.pi * hz * dt_s) if hz > 0.0 else 1.0
            self._error[k] += alpha * (raw[k] - self._error[k])
        return list(self._error)
