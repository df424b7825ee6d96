"""What the companion knows of the vehicle (HEARTBEAT, landed state, parameters, texts) and
the command protocol (COMMAND_LONG -> COMMAND_ACK with time-outs and resends).

Nothing here waits: commands are :class:`PendingCommand` objects polled by the loop, so
the setpoint stream never pauses while the vehicle answers.
"""

from __future__ import annotations

import contextlib
import math
import struct
from collections import deque
from dataclasses import dataclass, field

from ..link.mav import mavlink
from .autopilot import Personality, is_vehicle_heartbeat
from .events import EVENT_MESSAGE_TYPES, EventCatalog, describe_event_message, message_source

PENDING, ACCEPTED, REJECTED, TIMED_OUT = "pending", "accepted", "rejected", "timed out"


def result_name(result: int) -> str:
    """MAV_RESULT value -> name, e.g. 1 -> TEMPORARILY_REJECTED."""
    entry = mavlink.enums["MAV_RESULT"].get(result)
    return entry.name.removeprefix("MAV_RESULT_") if entry is not None else f"RESULT_{result}"


def command_name(command: int) -> str:
    entry = mavlink.enums["MAV_CMD"].get(command)
    return entry.name if entry is not None else f"MAV_CMD {command}"


@dataclass
class PendingCommand:
    """A COMMAND_LONG waiting for its COMMAND_ACK; resent with confirmation + 1."""

    command: int
    params: tuple[float, ...]
    timeout_s: float
    retries: int
    sent_mono_s: float = -math.inf
    attempts: int = 0
    status: str = PENDING
    result: int | None = None

    @property
    def done(self) -> bool:
        return self.status != PENDING

    def describe(self) -> str:
        name = command_name(self.command)
        if self.status == REJECTED and self.result is not None:
            return f"{name} {self.status} ({result_name(self.result)})"
        if self.status == TIMED_OUT:
            return f"{name} not acknowledged after {self.attempts} attempts"
        return f"{name} {self.status}"


@dataclass
class VehicleView:
    """The vehicle as seen from its messages; times are companion monotonic [s].

    ``texts`` holds the vehicle's last STATUSTEXTs and PX4 EVENTs (decoded with
    ``events``, PX4's event metadata; without it, id and arguments), oldest first.
    """

    system: int = 0
    component: int = 0
    personality: Personality | None = None
    base_mode: int = 0
    custom_mode: int = 0
    heartbeats: int = 0
    last_heartbeat_mono_s: float = -math.inf
    last_message_mono_s: float = -math.inf
    landed_state: int = 0
    params: dict[str, float] = field(default_factory=dict)
    texts: deque = field(default_factory=lambda: deque(maxlen=20))
    version: object | None = None
    events: EventCatalog = field(default_factory=EventCatalog.empty)
    #: texts received so far (``texts`` keeps the last 20)
    text_count: int = 0
    #: HIGHRES_IMU samples received, and the latest one's specific-force norm [m/s^2] and
    #: vehicle time [s] (the accelerometer: about g at rest or hovering, about 0 falling)
    imu_count: int = 0
    specific_force_m_s2: float = math.nan
    imu_t_s: float = math.nan

    @property
    def armed(self) -> bool:
        return bool(self.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)

    @property
    def in_offboard(self) -> bool:
        return self.personality is not None and self.personality.is_offboard(self.custom_mode)

    @property
    def mode_name(self) -> str:
        if self.personality is None:
            return f"mode {self.custom_mode}"
        return self.personality.mode_name(self.custom_mode)

    @property
    def on_ground(self) -> bool:
        return self.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND

    @property
    def in_air(self) -> bool:
        return self.landed_state == mavlink.MAV_LANDED_STATE_IN_AIR

    def last_text(self) -> str:
        return self.texts[-1] if self.texts else ""


class Commander:
    """Sends commands to one target and matches their acknowledgements."""

    def __init__(self, link: object, view: VehicleView, timeout_s: float, retries: int) -> None:
        self._link = link
        self._view = view
        self._timeout_s = timeout_s
        self._retries = retries
        self._pending: dict[int, PendingCommand] = {}

    def send(self, command: int, *params: float, now_mono_s: float) -> PendingCommand:
        """Start a command (7 params, missing ones 0); replaces one of the same id."""
        p = tuple(float(x) for x in params) + (0.0,) * (7 - len(params))
        pc = PendingCommand(command, p, self._timeout_s, self._retries)
        self._pending[command] = pc
        self._transmit(pc, now_mono_s)
        return pc

    def poll(self, now_mono_s: float) -> None:
        """Resend or time out every pending command."""
        for pc in list(self._pending.values()):
            if pc.done or now_mono_s - pc.sent_mono_s < pc.timeout_s:
                continue
            if pc.attempts > pc.retries:
                pc.status = TIMED_OUT
                del self._pending[pc.command]
            else:
                self._transmit(pc, now_mono_s)

    def on_ack(self, msg: object, now_mono_s: float) -> None:
        pc = self._pending.get(msg.command)
        if pc is None:
            return
        if msg.result == mavlink.MAV_RESULT_IN_PROGRESS:
            pc.sent_mono_s = now_mono_s  # keep waiting for the final answer
            return
        pc.result = msg.result
        pc.status = ACCEPTED if msg.result == mavlink.MAV_RESULT_ACCEPTED else REJECTED
        del self._pending[pc.command]

    def _transmit(self, pc: PendingCommand, now_mono_s: float) -> None:
        msg = self._link.mav.command_long_encode(
            self._view.system, self._view.component, pc.command, min(pc.attempts, 255), *pc.params
        )
        self._link.send(msg)
        pc.attempts += 1
        pc.sent_mono_s = now_mono_s


def is_target(view: VehicleView, msg: object) -> bool:
    """The message comes from the adopted autopilot: its system *and* component (another
    component of the system, e.g. a companion's own ODOMETRY or a camera's HEARTBEAT, is
    not the autopilot)."""
    return view.system != 0 and message_source(msg) == (view.system, view.component)


def update_view(view: VehicleView, msg: object, rx_mono_s: float) -> None:
    """Fold one received message of the target vehicle (:func:`is_target`) into the view."""
    if not is_target(view, msg):
        return
    view.last_message_mono_s = rx_mono_s
    kind = msg.get_type()
    if kind == "HEARTBEAT":
        if not is_vehicle_heartbeat(msg):
            return
        view.base_mode = msg.base_mode
        view.custom_mode = msg.custom_mode
        view.heartbeats += 1
        view.last_heartbeat_mono_s = rx_mono_s
    elif kind == "EXTENDED_SYS_STATE":
        view.landed_state = msg.landed_state
    elif kind == "PARAM_VALUE":
        view.params[_param_id(msg.param_id)] = param_value(view, msg.param_value, msg.param_type)
    elif kind == "STATUSTEXT":
        view.texts.append(str(msg.text).rstrip("\x00"))
        view.text_count += 1
    elif kind in EVENT_MESSAGE_TYPES:
        with contextlib.suppress(ValueError):  # a damaged frame: nothing to tell
            view.texts.append(describe_event_message(msg, view.events))
            view.text_count += 1
    elif kind == "AUTOPILOT_VERSION":
        view.version = msg
    elif kind == "HIGHRES_IMU":
        view.specific_force_m_s2 = math.sqrt(msg.xacc**2 + msg.yacc**2 + msg.zacc**2)
        view.imu_t_s = msg.time_usec * 1e-6
        view.imu_count += 1


#: MAVLink integer parameter types
INT_PARAM_TYPES = frozenset(
    getattr(mavlink, f"MAV_PARAM_TYPE_{t}")
    for t in ("UINT8", "INT8", "UINT16", "INT16", "UINT32", "INT32")
)


def param_value(view: VehicleView, wire: float, param_type: int) -> float:
    """A PARAM_VALUE's number: PX4 sends integers bytewise in the float field
    (MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE), ArduPilot C-casts them."""
    personality = view.personality
    if param_type in INT_PARAM_TYPES and personality is not None and personality.params_bytewise:
        return float(struct.unpack("<i", struct.pack("<f", wire))[0])
    return float(wire)


def param_wire(view: VehicleView, value: float, param_type: int) -> float:
    """The float field of a PARAM_SET carrying ``value`` (inverse of :func:`param_value`)."""
    if param_type in INT_PARAM_TYPES and view.personality.params_bytewise:
        return struct.unpack("<f", struct.pack("<i", int(value)))[0]
    return float(value)


def _param_id(raw: object) -> str:
    if isinstance(raw, bytes | bytearray):
        raw = raw.decode("ascii", errors="replace")
    return str(raw).rstrip("\x00")
