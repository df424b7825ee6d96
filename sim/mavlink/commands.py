"""COMMAND_LONG / COMMAND_INT: every command gets one COMMAND_ACK (the core sends it).

Each handler returns a MAV_RESULT and may send messages first (REQUEST_MESSAGE sends the
message, then the ACCEPTED ack, as PX4 does). Parameters that are NaN or infinite where a
value is required make the command DENIED; NaN where PX4 / ArduPilot allow a default
(take-off altitude, the force code of an arm) means "default". Unknown commands are
UNSUPPORTED.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..autopilot.autopilot import ACCEPTED, DENIED, FAILED, TEMPORARILY_REJECTED, UNSUPPORTED
from ..autopilot.modes import SimPersonality, ardupilot_mode, px4_mode
from .dialect import mavlink
from .streams import NAME_OF

if TYPE_CHECKING:
    from .core import VehicleCore

M = mavlink
#: Force codes of COMPONENT_ARM_DISARM param2.
PX4_FORCE = 21196
ARDUPILOT_FORCE_ARM = 2989
ARDUPILOT_FORCE_DISARM = 21196


@dataclass(frozen=True, slots=True)
class Command:
    """A COMMAND_LONG or COMMAND_INT, params 5-7 as floats (COMMAND_INT x, y scaled 1e-7)."""

    command: int
    params: tuple[float, float, float, float, float, float, float]
    frame: int = 0

    @classmethod
    def from_long(cls, msg: mavlink.MAVLink_message) -> Command:
        p = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
        return cls(msg.command, tuple(float(x) for x in p))  # type: ignore[arg-type]

    @classmethod
    def from_int(cls, msg: mavlink.MAVLink_message) -> Command:
        p = (msg.param1, msg.param2, msg.param3, msg.param4, msg.x * 1e-7, msg.y * 1e-7, msg.z)
        return cls(msg.command, tuple(float(x) for x in p), msg.frame)  # type: ignore[arg-type]

    def p(self, i: int) -> float:
        """Param ``i`` (1-based)."""
        return self.params[i - 1]


def _whole(x: float) -> int | None:
    """``x`` as an integer if it is a finite whole number (0.5 tolerance as PX4's roundf)."""
    if not math.isfinite(x):
        return None
    return round(x)


def arm_disarm(core: VehicleCore, cmd: Command) -> int:
    action = _whole(cmd.p(1))
    if action not in (0, 1) or abs(cmd.p(1) - action) > 1e-3:
        return DENIED
    code = _whole(cmd.p(2)) if math.isfinite(cmd.p(2)) else 0
    ap, t = core.autopilot, core.t_s
    if action == 1:
        force = code == (PX4_FORCE if ap.is_px4 else ARDUPILOT_FORCE_ARM)
        return ap.arm(t, force=force).code
    force = code == (PX4_FORCE if ap.is_px4 else ARDUPILOT_FORCE_DISARM)
    return ap.disarm(force=force).code


def do_set_mode(core: VehicleCore, cmd: Command) -> int:
    base = _whole(cmd.p(1))
    if base is None or not base & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
        return DENIED if base is None else UNSUPPORTED
    return set_custom_mode(core, cmd.p(2), cmd.p(3))


def set_custom_mode(core: VehicleCore, main_or_number: float, sub: float) -> int:
    """Mode change by PX4 (main, sub) or ArduPilot mode number."""
    ap = core.autopilot
    main = _whole(main_or_number)
    if main is None:
        return DENIED
    if ap.is_px4:
        sub_i = _whole(sub) if math.isfinite(sub) else 0
        mode = px4_mode(main, sub_i or 0)
        if mode is None:
            core.say(M.MAV_SEVERITY_CRITICAL, f"Mode {main}.{sub_i} not simulated")
            return TEMPORARILY_REJECTED
    else:
        mode = ardupilot_mode(main)
        if mode is None:
            core.say(M.MAV_SEVERITY_WARNING, f"Mode {main} not simulated")
            return FAILED
    return ap.set_mode(mode, core.t_s).code


#: Largest SET_MESSAGE_INTERVAL interval [us] (MESSAGE_INTERVAL.interval_us is an int32).
INTERVAL_US_MAX = 2**31 - 1


def set_message_interval(core: VehicleCore, cmd: Command) -> int:
    """MAVLink's interval_us: -1 stops the stream, 0 restores its default, otherwise
    1..INT32_MAX us. DENIED: not a number, < -1, beyond int32, or shorter than the physics
    step (a stream cannot be faster than the physics rate, and a request for it is refused
    rather than silently clamped). FAILED: not a stream, or HEARTBEAT."""
    msg_id = _whole(cmd.p(1))
    interval_us = cmd.p(2)
    if msg_id is None or not math.isfinite(interval_us):
        return DENIED
    if interval_us < 0 and interval_us != -1:
        return DENIED
    if interval_us > INTERVAL_US_MAX:
        return DENIED
    if interval_us > 0 and interval_us * 1e-6 < core.dt_s * (1.0 - 1e-9):
        return DENIED
    if NAME_OF.get(msg_id) in core.unstreamed:
        return DENIED  # ArduCopter: no ap_message for it (GCS_Common.cpp)
    ok = core.streams.set_interval(msg_id, interval_us, core.t_s)
    return ACCEPTED if ok else FAILED


def get_message_interval(core: VehicleCore, cmd: Command) -> int:
    msg_id = _whole(cmd.p(1))
    if msg_id is None or not 0 <= msg_id <= 0xFFFF:
        return DENIED
    core.send(core.mav.message_interval_encode(msg_id, core.streams.interval_us(msg_id)))
    return ACCEPTED


def request_message(core: VehicleCore, cmd: Command) -> int:
    msg_id = _whole(cmd.p(1))
    if msg_id is None:
        return DENIED
    return ACCEPTED if core.send_requested(msg_id) else DENIED


def _request(msg_id: int) -> Callable[[VehicleCore, Command], int]:
    def handler(core: VehicleCore, cmd: Command) -> int:
        return ACCEPTED if core.send_requested(msg_id) else DENIED

    return handler


def takeoff(core: VehicleCore, cmd: Command) -> int:
    alt = cmd.p(7)
    if math.isinf(alt):
        return DENIED
    return core.autopilot.takeoff(core.t_s, alt, core.origin.alt_m).code


def land(core: VehicleCore, cmd: Command) -> int:
    return core.autopilot.land(core.t_s).code


def return_to_launch(core: VehicleCore, cmd: Command) -> int:
    return core.autopilot.return_to_launch(core.t_s).code


HANDLERS: dict[int, Callable[[VehicleCore, Command], int]] = {
    M.MAV_CMD_COMPONENT_ARM_DISARM: arm_disarm,
    M.MAV_CMD_DO_SET_MODE: do_set_mode,
    M.MAV_CMD_SET_MESSAGE_INTERVAL: set_message_interval,
    M.MAV_CMD_GET_MESSAGE_INTERVAL: get_message_interval,
    M.MAV_CMD_REQUEST_MESSAGE: request_message,
    M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: _request(M.MAVLINK_MSG_ID_AUTOPILOT_VERSION),
    M.MAV_CMD_GET_HOME_POSITION: _request(M.MAVLINK_MSG_ID_HOME_POSITION),
    M.MAV_CMD_NAV_TAKEOFF: takeoff,
    M.MAV_CMD_NAV_LAND: land,
    M.MAV_CMD_NAV_RETURN_TO_LAUNCH: return_to_launch,
}

#: Commands PX4 accepts with target_system 0 (evaluate_target_ok).
_BROADCAST_OK = (M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, M.MAV_CMD_REQUEST_PROTOCOL_VERSION)


def target_ok(
    personality: SimPersonality, command: int, target_system: int, target_comp: int
) -> bool:
    """Whether a command is for us: PX4's evaluate_target_ok; ArduPilot also takes 0."""
    from .dialect import COMPONENT_ID, SYSTEM_ID

    comp_ok = target_comp in (COMPONENT_ID, M.MAV_COMP_ID_ALL)
    if personality is SimPersonality.PX4:
        if command in _BROADCAST_OK:
            return target_system in (0, SYSTEM_ID)
        return target_system == SYSTEM_ID and comp_ok
    return target_system in (0, SYSTEM_ID) and comp_ok


def execute(core: VehicleCore, cmd: Command) -> int:
    """Run one command; its MAV_RESULT."""
    handler = HANDLERS.get(cmd.command)
    if handler is None:
        return UNSUPPORTED
    return handler(core, cmd)
