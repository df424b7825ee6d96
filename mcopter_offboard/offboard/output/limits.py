"""The law's output checked before it is sent: every number finite, the thrust capped.

- a setpoint with a non-finite value -> ``controller`` (the flight resets the law and tries
  once more, :mod:`~..mission.control_step`);
- commanded thrust above ``max_thrust_fraction`` of the maximum [N] is clipped; clipped for
  longer than ``thrust_limit_s`` (vehicle time) -> ``thrust``.
"""

from __future__ import annotations

import math

import numpy as np

from ...config.mission import SafetyConfig
from ...control.interface import Setpoint
from ..errors import Fault


def setpoint_is_finite(sp: Setpoint) -> bool:
    """Every number of a setpoint is finite."""
    values = [
        sp.thrust_n,
        *np.asarray(sp.rotor_speeds_rad_s, dtype=float).tolist(),
        *np.asarray(sp.torque_flu_nm, dtype=float).tolist(),
        *np.asarray(sp.q_enu_flu_d, dtype=float).tolist(),
        *np.asarray(sp.w_flu_d, dtype=float).tolist(),
    ]
    return all(math.isfinite(v) for v in values)


class OutputLimits:
    """The thrust cap [N] and its timer; :meth:`check` on each setpoint of the law."""

    def __init__(self, cfg: SafetyConfig, max_thrust_n: float) -> None:
        self.cfg = cfg
        self.thrust_cap_n = cfg.max_thrust_fraction * max_thrust_n
        self._clipped_since: float | None = None

    def reset(self) -> None:
        self._clipped_since = None

    def check(self, sp: Setpoint, demand_n: float, t_s: float) -> tuple[float, Fault | None]:
        """The thrust [N] to send for the law's ``sp`` demanding ``demand_n`` at vehicle time
        ``t_s``, and a fault: ``controller`` for a non-finite setpoint (thrust NaN, the timer
        untouched), ``thrust`` when clipped for too long."""
        if not setpoint_is_finite(sp):
            return math.nan, Fault("controller", "non-finite setpoint")
        return self._limit(demand_n, t_s)

    def _limit(self, thrust_n: float, t_s: float) -> tuple[float, Fault | None]:
        """Clip a commanded thrust [N] to the cap; a fault if clipped for too long."""
        if thrust_n <= self.thrust_cap_n:
            self._clipped_since = None
            return max(thrust_n, 0.0), None
        if self._clipped_since is None:
            self._clipped_since = t_s
        if t_s - self._clipped_since > self.cfg.thrust_limit_s:
            return self.thrust_cap_n, Fault(
                "thrust",
                f"thrust demand {thrust_n:.1f} N above the {self.thrust_cap_n:.1f} N cap for "
                f"{t_s - self._clipped_since:.2f} s",
            )
        return self.thrust_cap_n, None
