"""Mission YAML of ``mcopter-offboard fly``: take-off, trajectory, land, safety limits.

World frame ENU (z up), metres, seconds, radians unless a key says otherwise; positions are
in the vehicle's local frame (its LOCAL_NED origin, converted to ENU). Example:
``configs/missions/paper_square.yaml``. Load with :func:`load_mission`.
"""

from __future__ import annotations

import math
from pathlib import Path

from pydantic import Field, model_validator

from .trajectory import (
    CircleTrajectory,
    FigureEightTrajectory,
    HoverTrajectory,
    TrajectoryConfig,
    WaypointsTrajectory,
)
from .types import (
    MAX_DISTANCE_M,
    MAX_DURATION_S,
    MAX_SPEED_M_S,
    Frozen,
    NonNegative,
    PositionVec3,
    Positive,
)


class TakeoffConfig(Frozen):
    """Vertical climb from the ground to the trajectory's start height, then transit."""

    climb_speed_m_s: Positive = Field(
        default=0.5,
        le=MAX_SPEED_M_S,
        description="mean climb speed [m/s], <= 100 (above any multicopter's speed)",
    )
    transit_speed_m_s: Positive = Field(
        default=0.5,
        le=MAX_SPEED_M_S,
        description="mean horizontal speed to the trajectory start [m/s], <= 100 (above any "
        "multicopter's speed)",
    )
    settle_s: NonNegative = Field(
        default=1.0,
        le=MAX_DURATION_S,
        description="hover at the start point before the trajectory [s], <= 1 day (beyond "
        "any multicopter's endurance)",
    )


class LandConfig(Frozen):
    """Vertical descent from where the trajectory ends, touchdown detection, disarm."""

    descent_speed_m_s: Positive = Field(
        default=0.4,
        le=MAX_SPEED_M_S,
        description="mean descent speed [m/s], <= 100 (above any multicopter's speed)",
    )
    below_ground_m: NonNegative = Field(
        default=0.2,
        le=10.0,
        description="the descent aims this far below the take-off height [m], <= 10 (the "
        "descent reference ends on the ground: a few decimetres suffice)",
    )
    touchdown_height_m: Positive = Field(
        default=0.05,
        le=10.0,
        description="landed: within this height of the take-off point [m], <= 10 (higher is "
        "still flying)",
    )
    touchdown_speed_m_s: Positive = Field(
        default=0.1,
        le=10.0,
        description="landed: vertical speed below this [m/s], <= 10 (faster is a crash)",
    )
    touchdown_s: Positive = Field(
        default=0.3,
        le=MAX_DURATION_S,
        description="landed for this long [s], <= 1 day (beyond any multicopter's endurance)",
    )
    timeout_s: Positive = Field(
        default=30.0,
        le=MAX_DURATION_S,
        description="give up and hand the landing to the autopilot [s], <= 1 day (beyond any "
        "multicopter's endurance)",
    )
    max_height_error_m: Positive = Field(
        default=1.0,
        le=MAX_DISTANCE_M,
        description="not descending: this far above the descent reference, the landing is "
        "handed to the autopilot [m], <= 10 km (radio range)",
    )


class GeofenceConfig(Frozen):
    """An axis-aligned box in the local frame, ENU [m]."""

    min_m: PositionVec3 = Field(
        description="lower corner (x east, y north, z up) [m], each coordinate within 10 km "
        "(a multicopter beyond is out of radio range and sight)"
    )
    max_m: PositionVec3 = Field(description="upper corner [m], each coordinate within 10 km")

    @model_validator(mode="after")
    def _ordered(self) -> GeofenceConfig:
        for axis, lo, hi in zip("xyz", self.min_m, self.max_m, strict=True):
            if not lo < hi:
                raise ValueError(f"geofence {axis}: min_m {lo} must be below max_m {hi}")
        return self

    def contains(self, p: tuple[float, float, float] | list[float]) -> bool:
        return all(lo <= c <= hi for c, lo, hi in zip(p, self.min_m, self.max_m, strict=True))


class PlausibilityConfig(Frozen):
    """What a state sample may differ from the last accepted one (a forged or corrupted
    frame is rejected and counted; ``max_rejected`` in a row: a fault, hold, land)."""

    max_time_jump_s: Positive = Field(
        default=1.0,
        le=60.0,
        description="a stamp this much further ahead of the last accepted one than the "
        "receipt times are apart is rejected; a stamp going backwards is too [s]",
    )
    max_speed_m_s: Positive = Field(
        default=20.0,
        le=100.0,
        description="a position further from the last accepted one than this speed x the "
        "stamp interval + position_margin_m is rejected [m/s]",
    )
    position_margin_m: Positive = Field(
        default=0.5, le=100.0, description="allowed on top of the position jump [m]"
    )
    max_rotation_rate_rad_s: Positive = Field(
        default=10.0,
        le=100.0,
        description="an attitude further (rotation angle) from the last accepted one than "
        "this rate x the stamp interval + attitude_margin_deg is rejected [rad/s]",
    )
    attitude_margin_deg: float = Field(
        default=15.0,
        gt=0,
        le=180,
        strict=True,
        description="allowed on top of the attitude jump [deg]",
    )
    max_rejected: int = Field(
        default=5,
        ge=1,
        le=1000,
        description="this many implausible samples in a row: a fault (exit 11), and the "
        "newest becomes the reference (an estimator reset is then flown from)",
    )


class SafetyConfig(Frozen):
    """Limits whose violation ends the mission (hold, then land)."""

    geofence: GeofenceConfig = Field(description="box the vehicle must stay in")
    max_state_age_s: Positive = Field(
        default=0.1,
        le=60.0,
        description="older state: hold (open loop), then autopilot landing [s], <= 60 (a "
        "multicopter flown on a minute-old state is lost)",
    )
    link_timeout_s: Positive = Field(
        default=1.5,
        le=60.0,
        description="nothing from the vehicle for this long: link lost [s], <= 60 (a minute "
        "without telemetry is a lost link)",
    )
    max_tilt_deg: float = Field(
        default=45.0, gt=0, lt=90, strict=True, description="measured tilt limit [deg]"
    )
    max_rate_rad_s: Positive = Field(
        default=5.0,
        le=100.0,
        description="measured body-rate limit, each axis [rad/s], <= 100 (racing multicopters "
        "reach ~ 35)",
    )
    max_thrust_fraction: float = Field(
        default=0.95,
        gt=0,
        le=1,
        strict=True,
        description="commanded thrust is clipped to this fraction of the maximum",
    )
    thrust_limit_s: NonNegative = Field(
        default=0.25,
        le=60.0,
        description="clipped that long without a break: a thrust fault [s], <= 60 (a minute "
        "at full thrust is no longer a transient)",
    )
    hold_s: NonNegative = Field(
        default=2.0,
        le=3600.0,
        description="hold before landing on a fault [s], <= 1 h (about a multicopter's endurance)",
    )
    max_tracking_error_m: Positive = Field(
        default=1.0,
        le=100.0,
        description="position error |p - p_ref| limit from lift-off to the end of the "
        "trajectory (the firmware flights reach 0.4 m) [m]",
    )
    tracking_error_s: NonNegative = Field(
        default=0.5,
        le=60.0,
        description="beyond max_tracking_error_m this long without a break: a fault [s]",
    )
    min_height_m: Positive = Field(
        default=0.2,
        le=100.0,
        description="settling or flying the trajectory lower than this above the take-off "
        "point while the reference is more than twice as high: a ground fault [m]",
    )
    max_link_latency_s: Positive = Field(
        default=0.03,
        le=10.0,
        description="link latency estimate (TIMESYNC round trip; synchronised clocks: at "
        "least the state's age at receipt + half the round trip) limit in flight [s]",
    )
    plausibility: PlausibilityConfig = Field(
        default_factory=PlausibilityConfig, description="state samples rejected as implausible"
    )

    @property
    def max_tilt_rad(self) -> float:
        return math.radians(self.max_tilt_deg)


class OffboardConfig(Frozen):
    """How the link is driven (the rate and output mode come from the command line)."""

    heartbeat_timeout_s: Positive = Field(
        default=10.0,
        le=MAX_DURATION_S,
        description="wait this long for the vehicle's first HEARTBEAT [s], <= 1 day",
    )
    prestream_s: float = Field(
        default=1.2,
        ge=1.0,
        le=60.0,
        strict=True,
        allow_inf_nan=False,
        description="setpoints stream this long (vehicle clock) before the mode switch [s], "
        "<= 60 (autopilots need about 1 s)",
    )
    command_timeout_s: Positive = Field(
        default=0.5,
        le=60.0,
        description="COMMAND_ACK wait [s], <= 60 (an autopilot acknowledges within a second)",
    )
    command_retries: int = Field(default=3, ge=0, le=10, description="resends of a command")
    deadline_factor: float = Field(
        default=1.5,
        gt=1,
        le=10,
        strict=True,
        description="no fresh state this many periods after the last cycle: a missed deadline",
    )
    quiet_streams: bool = Field(
        default=True,
        description="stop, on this link, the default telemetry streams the controller does "
        "not use (ATTITUDE, HIGHRES_IMU, GLOBAL_POSITION_INT ...); restored at the end",
    )


class MissionConfig(Frozen):
    """One flight: take-off, a trajectory for ``trajectory_duration_s``, land, disarm."""

    name: str = Field(description="label in logs and figures")
    takeoff: TakeoffConfig = Field(default_factory=TakeoffConfig, description="take-off")
    trajectory: TrajectoryConfig = Field(description="the reference to fly (ENU)")
    trajectory_duration_s: Positive | None = Field(
        default=None,
        le=MAX_DURATION_S,
        description="how long the trajectory is flown [s]; null: its own duration "
        "(required for circle and figure_eight); <= 1 day (beyond any multicopter's "
        "endurance)",
    )
    land: LandConfig = Field(default_factory=LandConfig, description="landing")
    safety: SafetyConfig = Field(description="limits and failsafes")
    offboard: OffboardConfig = Field(default_factory=OffboardConfig, description="link use")

    @model_validator(mode="after")
    def _consistent(self) -> MissionConfig:
        periodic = isinstance(self.trajectory, CircleTrajectory | FigureEightTrajectory)
        if periodic and self.trajectory_duration_s is None:
            raise ValueError(
                f"trajectory_duration_s: required for a {self.trajectory.kind} trajectory"
            )
        fence = self.safety.geofence
        for where, point in _trajectory_extremes(self.trajectory):
            if not fence.contains(point):
                raise ValueError(
                    f"trajectory.{where} {tuple(point)} lies outside safety.geofence "
                    f"{fence.min_m} .. {fence.max_m}"
                )
        return self


def _trajectory_extremes(cfg: object) -> list[tuple[str, tuple[float, float, float]]]:
    """Points that bound a trajectory (key path, ENU point), for the geofence check."""
    if isinstance(cfg, WaypointsTrajectory):
        return [(f"points_m[{i}]", tuple(p)) for i, p in enumerate(cfg.points_m)]
    if isinstance(cfg, HoverTrajectory):
        return [("position_m", tuple(cfg.position_m))]
    if isinstance(cfg, CircleTrajectory):
        cx, cy, cz = cfg.center_m
        r = cfg.radius_m
        corners = [(cx + sx * r, cy + sy * r, cz) for sx in (-1, 1) for sy in (-1, 1)]
        return [("radius_m", c) for c in corners]
    if isinstance(cfg, FigureEightTrajectory):
        cx, cy, cz = cfg.center_m
        ax, ay = cfg.amplitude_m[0], 0.5 * cfg.amplitude_m[1]
        corners = [(cx + sx * ax, cy + sy * ay, cz) for sx in (-1, 1) for sy in (-1, 1)]
        return [("amplitude_m", c) for c in corners]
    return []


def load_mission(path: str | Path) -> MissionConfig:
    """Load and validate a mission YAML; raises ConfigError naming file, key and reason."""
    from . import load_model

    return load_model(path, MissionConfig)
