"""Horizontal figure-eight (Gerono lemniscate) after a smooth speed-up."""

from __future__ import annotations

import math

from ..config.trajectory import FigureEightTrajectory
from ..control.interface import Reference
from .base import along_curve
from .smooth import ramped_phase


class FigureEight:
    """p = c + (A sin phi, (B / 2) sin 2 phi, 0), ENU.

    phi(t) from :func:`~mcopter_offboard.trajectory.smooth.ramped_phase` with rate
    2 pi / ``period_s``: it starts at rest at the centre c and, after ``ramp_s``, draws one
    figure per period (x spans +-A, y spans +-B/2).
    """

    def __init__(self, cfg: FigureEightTrajectory) -> None:
        self._center = tuple(float(c) for c in cfg.center_m)
        self._a = float(cfg.amplitude_m[0])
        self._b = float(cfg.amplitude_m[1])
        self._rate = 2.0 * math.pi / cfg.period_s
        self._ramp_s = float(cfg.ramp_s)
        self._yaw = float(cfg.yaw_rad)

    @property
    def duration_s(self) -> float:
        return math.inf

    def reference(self, t_s: float) -> Reference:
        """Reference at ``t_s`` [s]."""
        phase = ramped_phase(t_s, self._rate, self._ramp_s)
        a, b = self._a, self._b
        c1, s1 = math.cos(phase.s), math.sin(phase.s)
        c2, s2 = math.cos(2.0 * phase.s), math.sin(2.0 * phase.s)
        f = (
            (a * s1, 0.5 * b * s2),
            (a * c1, b * c2),
            (-a * s1, -2.0 * b * s2),
            (-a * c1, -4.0 * b * c2),
        )
        return along_curve(self._center, f, phase, self._yaw)
