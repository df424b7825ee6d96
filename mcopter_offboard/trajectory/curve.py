"""What the circle and the figure-eight share: a horizontal curve about a centre, traversed
at one lap per period after a smooth speed-up."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence

from ..control.interface import Reference
from .base import along_curve
from .smooth import ramped_phase

#: (g, g', g'', g''') of a horizontal offset g(phi) = (x, y) [m, m/rad, ...].
Offsets = tuple[tuple[float, float], ...]


class RampedCurve(ABC):
    """p = c + g(phi(t)), phi(t) from :func:`~mcopter_offboard.trajectory.smooth.ramped_phase`
    with rate 2 pi / ``period_s`` and speed-up time ``ramp_s``; constant yaw (ENU).

    Subclasses give :meth:`offsets`, the curve g and its first three phi-derivatives.
    """

    def __init__(
        self, center_m: Sequence[float], period_s: float, ramp_s: float, yaw_rad: float
    ) -> None:
        self._center = tuple(float(c) for c in center_m)
        self._rate = 2.0 * math.pi / period_s
        self._ramp_s = float(ramp_s)
        self._yaw = float(yaw_rad)

    @property
    def duration_s(self) -> float:
        return math.inf

    @abstractmethod
    def offsets(self, phi: float) -> Offsets:
        """g(phi) and its first three phi-derivatives, each (x, y) [m/rad^k]."""

    def reference(self, t_s: float) -> Reference:
        """Reference at ``t_s`` [s]."""
        phase = ramped_phase(t_s, self._rate, self._ramp_s)
        return along_curve(self._center, self.offsets(phase.s), phase, self._yaw)
