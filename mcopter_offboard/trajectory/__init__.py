"""Reference trajectories from YAML (world ENU, z up): waypoints, hover, circle, figure-eight.

One module per shape, each a small class with ``reference(t_s) -> Reference`` (see
:class:`~mcopter_offboard.trajectory.base.Trajectory`); :func:`make_trajectory` picks the
class from the config's ``kind``.
"""

from __future__ import annotations

from ..config.trajectory import (
    CircleTrajectory,
    FigureEightTrajectory,
    HoverTrajectory,
    WaypointsTrajectory,
)
from .base import Trajectory
from .circle import Circle
from .figure_eight import FigureEight
from .hover import Hover
from .waypoints import Waypoints

__all__ = ["Circle", "FigureEight", "Hover", "Trajectory", "Waypoints", "make_trajectory"]

_BY_CONFIG = {
    WaypointsTrajectory: Waypoints,
    HoverTrajectory: Hover,
    CircleTrajectory: Circle,
    FigureEightTrajectory: FigureEight,
}


def make_trajectory(
    cfg: WaypointsTrajectory | HoverTrajectory | CircleTrajectory | FigureEightTrajectory,
) -> Trajectory:
    """The trajectory object for one validated trajectory config."""
    try:
        cls = _BY_CONFIG[type(cfg)]
    except KeyError:
        raise TypeError(f"not a trajectory config: {type(cfg).__name__}") from None
    return cls(cfg)
