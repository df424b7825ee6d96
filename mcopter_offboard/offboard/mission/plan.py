"""The reference of a flight as a sequence of timed segments (world ENU, vehicle clock).

A segment is one trajectory of :mod:`mcopter_offboard.trajectory` (built from the schema
of ``config/trajectory.py``) flown over ``[t0, t0 + duration)``, tagged with its
:class:`Phase`:

- take-off: ``climb`` straight up from the ground point to the start height (minimum-jerk
  waypoints, duration = height / climb speed), ``transit`` to the trajectory start if it is
  not above the ground point, ``settle`` hovering there;
- ``trajectory``: the mission's, for ``trajectory_duration_s``;
- ``land``: straight down to ``below_ground_m`` under the take-off height at the descent
  speed, then holding there until touchdown is detected.

On a fault or an interrupt the remaining segments are replaced by a ``hold`` at a point and
a landing from it (:meth:`Plan.hold_then_land`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ...config.mission import MissionConfig
from ...config.trajectory import HoverTrajectory, WaypointsTrajectory
from ...control.interface import Reference
from ...trajectory import make_trajectory
from ...trajectory.base import Trajectory
from ..phase import Phase

MIN_SEGMENT_S = 1.0


@dataclass(frozen=True, slots=True)
class Segment:
    """``trajectory`` evaluated at ``t - t0`` for ``t`` in ``[t0, t0 + duration_s)``."""

    phase: Phase
    t0_s: float
    duration_s: float
    trajectory: Trajectory

    @property
    def end_s(self) -> float:
        return self.t0_s + self.duration_s


@dataclass(frozen=True, slots=True)
class PlanPoint:
    """The plan at one vehicle time: its phase, the reference, and when the segment began [s]."""

    phase: Phase
    ref: Reference
    segment_t0_s: float
    #: the feed-forward lead the reference was taken with [s] (:meth:`Plan.at`)
    ref_lead_s: float
    #: when the take-off climb starts [s] (:attr:`Plan.start_s`)
    takeoff_s: float


def _line(p0: np.ndarray, p1: np.ndarray, speed: float, yaw: float) -> tuple[Trajectory, float]:
    """Minimum-jerk straight line p0 -> p1 at mean ``speed``; (trajectory, duration)."""
    duration = max(float(np.linalg.norm(p1 - p0)) / speed, MIN_SEGMENT_S)
    cfg = WaypointsTrajectory(
        kind="waypoints",
        points_m=(tuple(map(float, p0)), tuple(map(float, p1))),
        segment_time_s=duration,
        yaw_rad=yaw,
    )
    return make_trajectory(cfg), duration


def _hover(p: np.ndarray, yaw: float) -> Trajectory:
    return make_trajectory(
        HoverTrajectory(kind="hover", position_m=tuple(map(float, p)), yaw_rad=yaw)
    )


class Plan:
    """The flight's reference from take-off to touchdown; times on the vehicle clock [s]."""

    def __init__(
        self,
        mission: MissionConfig,
        ground_enu: np.ndarray,
        t0_s: float,
        trajectory_start_s: float | None = None,
    ) -> None:
        """Take-off from ``ground_enu`` at vehicle time ``t0_s``; ``trajectory_start_s``:
        hover at the start point until that vehicle time, if take-off ends earlier (to
        align the trajectory with a simulator scenario's clock)."""
        self.mission = mission
        self.ground_enu = np.asarray(ground_enu, dtype=float).copy()
        self.trajectory = make_trajectory(mission.trajectory)
        duration = mission.trajectory_duration_s
        self.trajectory_duration_s = (
            float(duration) if duration is not None else float(self.trajectory.duration_s)
        )
        start = self.trajectory.reference(0.0)
        self.yaw_rad = float(start.yaw_rad)
        segments: list[Segment] = []
        t = t0_s
        top = np.array([self.ground_enu[0], self.ground_enu[1], start.p_enu[2]])
        climb, d = _line(self.ground_enu, top, mission.takeoff.climb_speed_m_s, self.yaw_rad)
        segments.append(Segment(Phase.TAKEOFF, t, d, climb))
        t += d
        if float(np.linalg.norm(start.p_enu - top)) > 0.01:
            transit, d = _line(top, start.p_enu, mission.takeoff.transit_speed_m_s, self.yaw_rad)
            segments.append(Segment(Phase.TAKEOFF, t, d, transit))
            t += d
        settle_s = mission.takeoff.settle_s
        if trajectory_start_s is not None:
            settle_s = max(settle_s, trajectory_start_s - t)
        if settle_s > 0:
            settle = _hover(start.p_enu, self.yaw_rad)
            segments.append(Segment(Phase.SETTLE, t, settle_s, settle))
            t += settle_s
        self.trajectory_t0_s = t
        segments.append(Segment(Phase.TRAJECTORY, t, self.trajectory_duration_s, self.trajectory))
        t += self.trajectory_duration_s
        end = self.trajectory.reference(self.trajectory_duration_s).p_enu
        segments.extend(self._landing(end, t, Phase.LAND))
        self.segments = segments

    # -- evaluation ---------------------------------------------------------------------------
    def segment_at(self, t_s: float) -> Segment:
        for seg in self.segments:
            if t_s < seg.end_s:
                return seg
        return self.segments[-1]

    def at(self, t_s: float, lead_s: float = 0.0) -> PlanPoint:
        """Phase, reference and segment start at vehicle time ``t_s``; the last segment
        holds forever.

        ``lead_s`` > 0: the acceleration and jerk are those of ``t_s + lead_s`` (the
        feed-forward of an outer loop whose tilt follows with that lag arrives on time);
        position, velocity and heading stay those of ``t_s``.
        """
        seg = self.segment_at(t_s)
        ref = seg.trajectory.reference(t_s - seg.t0_s)
        if lead_s > 0.0:
            ahead = self.segment_at(t_s + lead_s)
            ff = ahead.trajectory.reference(t_s + lead_s - ahead.t0_s)
            ref = dataclasses.replace(ref, a_enu=ff.a_enu, j_enu=ff.j_enu)
        return PlanPoint(seg.phase, ref, seg.t0_s, lead_s, self.segments[0].t0_s)

    def reference(self, t_s: float, lead_s: float = 0.0) -> tuple[Phase, Reference]:
        """Phase and reference at vehicle time ``t_s`` (:meth:`at`)."""
        point = self.at(t_s, lead_s)
        return point.phase, point.ref

    def trajectory_time(self, t_s: float) -> float:
        """Time since the mission trajectory started [s] (negative before)."""
        return t_s - self.trajectory_t0_s

    @property
    def start_s(self) -> float:
        """When the take-off climb starts [s]."""
        return self.segments[0].t0_s

    @property
    def nominal_end_s(self) -> float:
        """When the landing descent of the nominal plan reaches its bottom [s]."""
        return self.segments[-1].t0_s

    # -- changes ------------------------------------------------------------------------------
    def hold_then_land(
        self, t_s: float, point_enu: np.ndarray, hold_s: float, land_phase: Phase
    ) -> None:
        """From ``t_s``: hover at ``point_enu`` for ``hold_s``, then land from there."""
        keep = [s for s in self.segments if s.end_s <= t_s]
        seg_hold = Segment(Phase.HOLD, t_s, hold_s, _hover(point_enu, self.yaw_rad))
        landing = self._landing(np.asarray(point_enu, dtype=float), t_s + hold_s, land_phase)
        self.segments = [*keep, seg_hold, *landing] if hold_s > 0 else [*keep, *landing]

    def _landing(self, p_from: np.ndarray, t_s: float, phase: Phase) -> list[Segment]:
        land = self.mission.land
        bottom = np.array([p_from[0], p_from[1], self.ground_enu[2] - land.below_ground_m])
        descent, d = _line(
            np.asarray(p_from, dtype=float), bottom, land.descent_speed_m_s, self.yaw_rad
        )
        return [
            Segment(phase, t_s, d, descent),
            Segment(phase, t_s + d, math.inf, _hover(bottom, self.yaw_rad)),
        ]
