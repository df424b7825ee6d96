"""How the law drives an autopilot that closes its own attitude loop (``autopilot:`` section
of a vehicle file): the attitude and rates outputs of ``fly``.

The outer loop (the law's translational block) is designed for the autopilot's attitude
response; these settings say what that response is and how the thrust is sent. See
docs/firmware.md for the values that fly PX4 SIH and ArduCopter SITL.
"""

from __future__ import annotations

from pydantic import Field

from .types import Frozen, Gain1Vec3, NonNegative


class AutopilotInterfaceConfig(Frozen):
    """Attitude / rates outputs: thrust mapping, attitude response, shaping."""

    hover_thrust: float | None = Field(
        default=None,
        gt=0,
        lt=1,
        description="normalised thrust that holds the vehicle's weight, the prior of the "
        "online hover-thrust estimate; null: the autopilot's MPC_THR_HOVER (PX4) or "
        "MOT_THST_HOVER (ArduPilot), else m g / the vehicle's maximum thrust",
    )
    hover_correction: bool = Field(
        default=True,
        description="scale the commanded thrust by the online hover-thrust estimate",
    )
    attitude_lead: bool = Field(
        default=False,
        description="attitude output: shape the attitude setpoint so that the autopilot's "
        "proportional attitude loop commands the rates form's body rates (for a law whose "
        "attitude bandwidth exceeds the autopilot's, e.g. against mcopter-sim)",
    )
    attitude_gain: Gain1Vec3 | None = Field(
        default=None,
        description="rates output: body-rate command per attitude error (FLU x, y, z) "
        "[1/s]; null: the autopilot's own attitude P gains read from the vehicle; each <= "
        "1e5 (a pole beyond 1e5 rad/s has no discrete-time realisation)",
    )
    attitude_time_constant_s: NonNegative = Field(
        default=0.0,
        le=2.0,
        description="the autopilot's attitude response as a first-order lag [s], <= 2 (an "
        "attitude loop slower than 2 s cannot hold a multicopter) "
        "(measured by `mcopter-offboard identify`); the law's acceleration feed-forward is "
        "taken this far ahead on the reference so that the tilt arrives on time",
    )
