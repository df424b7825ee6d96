"""Horizontal circle at constant speed after a smooth speed-up."""

from __future__ import annotations

import math

from ..config.trajectory import CircleTrajectory
from .curve import Offsets, RampedCurve


class Circle(RampedCurve):
    """p = c + r (cos phi, sin phi, 0), counter-clockwise seen from above (ENU).

    phi(t) from :func:`~mcopter_offboard.trajectory.smooth.ramped_phase` with rate
    2 pi / ``period_s``: the reference starts at rest at c + (r, 0, 0) and reaches the lap
    speed 2 pi r / period after ``ramp_s``.
    """

    def __init__(self, cfg: CircleTrajectory) -> None:
        super().__init__(cfg.center_m, cfg.period_s, cfg.ramp_s, cfg.yaw_rad)
        self._r = float(cfg.radius_m)

    def offsets(self, phi: float) -> Offsets:
        r, c, s = self._r, math.cos(phi), math.sin(phi)
        return ((r * c, r * s), (-r * s, r * c), (-r * c, -r * s), (r * s, -r * c))
