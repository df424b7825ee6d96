"""Reference trajectories, world frame ENU (z up), metres, seconds, radians."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from .types import Frozen, NonNegative, Positive, Real, Vec3


class WaypointsTrajectory(Frozen):
    """Waypoints held ``segment_time_s`` apart; ``smooth`` = quintic, ``step`` = jumps."""

    kind: Literal["waypoints"]
    points_m: tuple[Vec3, ...] = Field(min_length=1, description="waypoints, ENU [m]")
    segment_time_s: Positive = Field(description="time from one waypoint to the next [s]")
    mode: Literal["smooth", "step"] = Field(default="smooth", description="reference shape")
    yaw_rad: Real = Field(default=0.0, description="heading, ENU (from east, CCW) [rad]")


class HoverTrajectory(Frozen):
    """Hold one point."""

    kind: Literal["hover"]
    position_m: Vec3 = Field(description="hover point, ENU [m]")
    yaw_rad: Real = Field(default=0.0, description="heading, ENU [rad]")


class CircleTrajectory(Frozen):
    """Horizontal circle at constant speed."""

    kind: Literal["circle"]
    center_m: Vec3 = Field(description="centre, ENU [m]")
    radius_m: Positive = Field(description="radius [m]")
    period_s: Positive = Field(description="time of one lap [s]")
    yaw_rad: Real = Field(default=0.0, description="heading, ENU [rad]")
    ramp_s: NonNegative = Field(default=2.0, description="smooth speed-up time [s]")


class FigureEightTrajectory(Frozen):
    """Horizontal lemniscate x = A sin(w t), y = B sin(2 w t) / 2 about a centre."""

    kind: Literal["figure_eight"]
    center_m: Vec3 = Field(description="centre, ENU [m]")
    amplitude_m: tuple[Positive, Positive] = Field(description="(A, B) [m]")
    period_s: Positive = Field(description="time of one figure [s]")
    yaw_rad: Real = Field(default=0.0, description="heading, ENU [rad]")
    ramp_s: NonNegative = Field(default=2.0, description="smooth speed-up time [s]")


TrajectoryConfig = Annotated[
    WaypointsTrajectory | HoverTrajectory | CircleTrajectory | FigureEightTrajectory,
    Field(discriminator="kind"),
]
