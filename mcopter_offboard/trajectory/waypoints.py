"""Waypoints ``segment_time_s`` apart: minimum-jerk (smooth) or held (step) between them.

Waypoint k is the reference at t_k = k T (T = ``segment_time_s``): in ``smooth`` mode the
reference moves from waypoint k to k + 1 along the straight line with the rest-to-rest
quintic s(tau) (zero velocity and acceleration at every waypoint); in ``step`` mode it
jumps to waypoint k at t_k and holds it. Before t = 0 it holds the first waypoint, after
the last one it holds the last.
"""

from __future__ import annotations

import math

import numpy as np

from ..config.trajectory import WaypointsTrajectory
from ..control.interface import Reference
from .base import ZERO3, make_reference
from .smooth import min_jerk


class Waypoints:
    """Reference through ``points_m`` (ENU, metres), one every ``segment_time_s`` seconds."""

    def __init__(self, cfg: WaypointsTrajectory) -> None:
        self._points = tuple(tuple(float(c) for c in p) for p in cfg.points_m)
        self._segment_s = float(cfg.segment_time_s)
        self._smooth = cfg.mode == "smooth"
        self._yaw = float(cfg.yaw_rad)
        self._holds = tuple(make_reference(p, ZERO3, ZERO3, ZERO3, self._yaw) for p in self._points)

    @property
    def duration_s(self) -> float:
        """Arrival time at the last waypoint [s]."""
        return self._segment_s * (len(self._points) - 1)

    @property
    def points_m(self) -> np.ndarray:
        """The waypoints, shape (n, 3), ENU [m] (a fresh copy)."""
        return np.array(self._points)

    def reference(self, t_s: float) -> Reference:
        """Reference at ``t_s`` [s]; see the module docstring for the shape."""
        last = len(self._points) - 1
        k = math.floor(t_s / self._segment_s) if t_s > 0.0 else 0
        if k >= last:
            return self._holds[last]
        if not self._smooth:
            return self._holds[k]
        blend = min_jerk(t_s - k * self._segment_s, self._segment_s)
        p0, p1 = self._points[k], self._points[k + 1]
        d = (p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2])
        return make_reference(
            (p0[0] + blend.s * d[0], p0[1] + blend.s * d[1], p0[2] + blend.s * d[2]),
            (blend.d1 * d[0], blend.d1 * d[1], blend.d1 * d[2]),
            (blend.d2 * d[0], blend.d2 * d[1], blend.d2 * d[2]),
            (blend.d3 * d[0], blend.d3 * d[1], blend.d3 * d[2]),
            self._yaw,
        )
