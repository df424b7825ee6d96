"""Hold one point at a fixed heading."""

from __future__ import annotations

from ..config.trajectory import HoverTrajectory
from ..control.interface import Reference
from .base import ZERO3, make_reference


class Hover:
    """Constant reference: ``position_m`` (ENU) at ``yaw_rad``, zero derivatives."""

    def __init__(self, cfg: HoverTrajectory) -> None:
        self._ref = make_reference(cfg.position_m, ZERO3, ZERO3, ZERO3, cfg.yaw_rad)

    @property
    def duration_s(self) -> float:
        return 0.0

    def reference(self, t_s: float) -> Reference:
        """The hover point at every time (the same immutable value)."""
        return self._ref
