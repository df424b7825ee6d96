"""Horizontal figure-eight (Gerono lemniscate) after a smooth speed-up."""

from __future__ import annotations

import math

from ..config.trajectory import FigureEightTrajectory
from .curve import Offsets, RampedCurve


class FigureEight(RampedCurve):
    """p = c + (A sin phi, (B / 2) sin 2 phi, 0), ENU.

    phi(t) from :func:`~mcopter_offboard.trajectory.smooth.ramped_phase` with rate
    2 pi / ``period_s``: it starts at rest at the centre c and, after ``ramp_s``, draws one
    figure per period (x spans +-A, y spans +-B/2).
    """

    def __init__(self, cfg: FigureEightTrajectory) -> None:
        super().__init__(cfg.center_m, cfg.period_s, cfg.ramp_s, cfg.yaw_rad)
        self._a = float(cfg.amplitude_m[0])
        self._b = float(cfg.amplitude_m[1])

    def offsets(self, phi: float) -> Offsets:
        a, b = self._a, self._b
        c1, s1 = math.cos(phi), math.sin(phi)
        c2, s2 = math.cos(2.0 * phi), math.sin(2.0 * phi)
        return (
            (a * s1, 0.5 * b * s2),
            (a * c1, b * c2),
            (-a * s1, -2.0 * b * s2),
            (-a * c1, -4.0 * b * c2),
        )
