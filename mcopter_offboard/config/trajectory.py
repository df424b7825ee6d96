"""Reference trajectories, world frame ENU (z up), metres, seconds, radians.

Bounds (reasons in :mod:`.types`): positions within 10 km of the origin, lengths 1 mm ..
10 km, times 1 ms .. 1 day, headings within one turn (2 pi) either way.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from .types import Duration, Frozen, Heading, Length, PositionVec3, PositiveDuration

#: Most waypoints of one trajectory (a waypoint a second for a day).
MAX_WAYPOINTS = 100_000

_HEADING = "heading, ENU (from east, CCW) [rad], within 2 pi either way (larger: degrees?)"
_RAMP = "smooth speed-up time [s], 0 .. 1 day (the endurance of no multicopter)"


class WaypointsTrajectory(Frozen):
    """Waypoints held ``segment_time_s`` apart; ``smooth`` = quintic, ``step`` = jumps."""

    kind: Literal["waypoints"]
    points_m: tuple[PositionVec3, ...] = Field(
        min_length=1,
        max_length=MAX_WAYPOINTS,
        description="waypoints, ENU [m], each coordinate within 10 km (radio range); at most "
        f"{MAX_WAYPOINTS} (one a second for a day)",
    )
    segment_time_s: PositiveDuration = Field(
        description="time from one waypoint to the next [s], 1 ms (a 1 kHz control period) "
        ".. 1 day (beyond any multicopter's endurance)"
    )
    mode: Literal["smooth", "step"] = Field(default="smooth", description="reference shape")
    yaw_rad: Heading = Field(default=0.0, description=_HEADING)


class HoverTrajectory(Frozen):
    """Hold one point."""

    kind: Literal["hover"]
    position_m: PositionVec3 = Field(
        description="hover point, ENU [m], each coordinate within 10 km (radio range)"
    )
    yaw_rad: Heading = Field(default=0.0, description=_HEADING)


class CircleTrajectory(Frozen):
    """Horizontal circle at constant speed."""

    kind: Literal["circle"]
    center_m: PositionVec3 = Field(
        description="centre, ENU [m], each coordinate within 10 km (radio range)"
    )
    radius_m: Length = Field(description="radius [m], 1 mm .. 10 km (radio range)")
    period_s: PositiveDuration = Field(
        description="time of one lap [s], 1 ms (a 1 kHz control period) .. 1 day"
    )
    yaw_rad: Heading = Field(default=0.0, description=_HEADING)
    ramp_s: Duration = Field(default=2.0, description=_RAMP)


class FigureEightTrajectory(Frozen):
    """Horizontal lemniscate x = A sin(w t), y = B sin(2 w t) / 2 about a centre."""

    kind: Literal["figure_eight"]
    center_m: PositionVec3 = Field(
        description="centre, ENU [m], each coordinate within 10 km (radio range)"
    )
    amplitude_m: tuple[Length, Length] = Field(
        description="(A, B) [m], each 1 mm .. 10 km (radio range)"
    )
    period_s: PositiveDuration = Field(
        description="time of one figure [s], 1 ms (a 1 kHz control period) .. 1 day"
    )
    yaw_rad: Heading = Field(default=0.0, description=_HEADING)
    ramp_s: Duration = Field(default=2.0, description=_RAMP)


TrajectoryConfig = Annotated[
    WaypointsTrajectory | HoverTrajectory | CircleTrajectory | FigureEightTrajectory,
    Field(discriminator="kind"),
]
