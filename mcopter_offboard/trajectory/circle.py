"""Horizontal circle at constant speed after a smooth speed-up."""

from __future__ import annotations

import math

from ..config.trajectory import CircleTrajectory
from ..control.interface import Reference
from .base import along_curve
from .smooth import ramped_phase


class Circle:
    """p = c + r (cos phi, sin phi, 0), counter-clockwise seen from above (ENU).

    phi(t) from :func:`~mcopter_offboard.trajectory.smooth.ramped_phase` with rate
    2 pi / ``period_s``: the reference starts at rest at c + (r, 0, 0) and reaches the lap
    speed 2 pi r / period after ``ramp_s``.
    """

    def __init__(self, cfg: CircleTrajectory) -> None:
        self._center = tuple(float(c) for c in cfg.center_m)
        self._r = float(cfg.radius_m)
        self._rate = 2.0 * math.pi / cfg.period_s
        self._ramp_s = float(cfg.ramp_s)
        self._yaw = float(cfg.yaw_rad)

    @property
    def duration_s(self) -> float:
        return math.inf

    def reference(self, t_s: float) -> Reference:
        """Reference at ``t_s`` [s]."""
        phase = ramped_phase(t_s, self._rate, self._ramp_s)
        r, c, s = self._r, math.cos(phase.s), math.sin(phase.s)
        f = ((r * c, r * s), (-r * s, r * c), (-r * c, -r * s), (r * s, -r * c))
        return along_curve(self._center, f, phase, self._yaw)
