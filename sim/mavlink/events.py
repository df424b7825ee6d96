"""PX4's EVENT message (id 410, the events protocol) as the simulated PX4 sends it.

pymavlink's ardupilotmega dialect has no EVENT, so :class:`EventMessage` packs it with the
layout of mavlink common.xml (``<IIHBBB40s``: id, event_time_boot_ms, sequence,
destination_component, destination_system, log_levels, arguments; CRC extra 160) through
pymavlink's own framing (sequence numbers and signing as any other message).

Event ids are PX4's (``events::ID(name)``: component 1 in the top 8 bits, the sub-id of
``../shared/firmware/px4-sih/events/all_events.json`` below), log levels PX4's
(external | internal << 4, src/lib/events/events.h); the arguments are packed
little-endian in the order of the event's ``arguments``.

The events protocol around them (:class:`EventLog`, PX4 src/modules/mavlink/
mavlink_events.cpp): the last ``BUFFER_EVENTS`` (20) events are kept; CURRENT_EVENT_SEQUENCE
(411: sequence, flags; CRC extra 106) goes out every ``CURRENT_SEQUENCE_INTERVAL_S`` (3 s)
with the latest sequence (flag RESET while nothing was sent); a REQUEST_EVENT (412:
first_sequence, last_sequence, target_system, target_component; CRC extra 33) is answered
per sequence, wrapping at 2^16, with the EVENT still held or a RESPONSE_EVENT_ERROR (413:
sequence, sequence_oldest_available, target_system, target_component, reason
UNAVAILABLE 0; CRC extra 77) (``SendProtocol::handle_request_event``). pymavlink's
dialect lacks 411-413 too: 411 and 413 are framed like EVENT, and 412 is registered in
the dialect's decoding table, so its CRC and signature are checked like any message's.
This is the simulator's own copy of those layouts; fly's is
mcopter_offboard/offboard/vehicle/event_replay.py: each checks the other.
"""

from __future__ import annotations

import struct
from collections import deque
from typing import ClassVar

from .dialect import mavlink

#: EVENT (common.xml) message id and CRC extra.
EVENT_ID = 410
EVENT_CRC_EXTRA = 160
_PAYLOAD = struct.Struct("<IIHBBB40s")
#: Log levels (MAV_SEVERITY numbering) and PX4's default internal level (Info).
CRITICAL, INFO = 2, 6


def _px4(sub_id: int) -> int:
    return (1 << 24) | sub_id


#: PX4 events the simulated commander sends: name -> (id, argument struct, log level).
PX4_EVENTS: dict[str, tuple[int, str, int]] = {
    # Commander.cpp disarm(): "Disarming denied: not landed"
    "commander_disarm_denied_not_landed": (_px4(9091509), "", CRITICAL),
    # Commander.cpp arm(): "Arming denied: Resolve system health failures first"
    "commander_arm_denied_resolve_failures": (_px4(133277), "", CRITICAL),
    # Commander.cpp handle_command (mode change): "Switching to mode '{2}' is currently
    # not possible" (arg0 uint32, arg1 navigation_mode_t)
    "commander_modeswitch_not_avail": (_px4(10503063), "<IB", CRITICAL),
}


#: PX4's EventBuffer capacity and SendProtocol's current-sequence period [s]
BUFFER_EVENTS = 20
CURRENT_SEQUENCE_INTERVAL_S = 3.0
#: MAV_EVENT_CURRENT_SEQUENCE_FLAGS_RESET, MAV_EVENT_ERROR_REASON_UNAVAILABLE
FLAG_RESET, REASON_UNAVAILABLE = 1, 0
#: the simulator's own bound on one request's replies (PX4 answers the whole range)
MAX_REPLIES = 256


class EventMessage(mavlink.MAVLink_message):
    """A MAVLink 2 EVENT (common.xml id 410) that pymavlink's ``MAVLink.send`` can frame."""

    id = EVENT_ID
    msgname = "EVENT"
    fieldnames: ClassVar[list[str]] = [
        "destination_component",
        "destination_system",
        "id",
        "event_time_boot_ms",
        "sequence",
        "log_levels",
        "arguments",
    ]
    crc_extra = EVENT_CRC_EXTRA

    def __init__(self, event_id: int, time_boot_ms: int, sequence: int, log_levels: int,
                 arguments: bytes) -> None:  # fmt: skip
        super().__init__(EVENT_ID, "EVENT")
        self._fieldnames = self.fieldnames
        self.destination_component = 0
        self.destination_system = 0
        self.id = event_id
        self.event_time_boot_ms = time_boot_ms
        self.sequence = sequence
        self.log_levels = log_levels
        self.arguments = arguments[:40].ljust(40, b"\0")

    def pack(self, mav: mavlink.MAVLink, force_mavlink1: bool = False) -> bytes:
        payload = _PAYLOAD.pack(
            self.id & 0xFFFFFFFF,
            self.event_time_boot_ms & 0xFFFFFFFF,
            self.sequence & 0xFFFF,
            self.destination_component,
            self.destination_system,
            self.log_levels,
            self.arguments,
        )
        return self._pack(mav, EVENT_CRC_EXTRA, payload, force_mavlink1=False)


def px4_event(name: str, args: tuple[int, ...], time_boot_ms: int, sequence: int) -> EventMessage:
    """The EVENT of PX4 event ``name`` with its arguments, PX4's log levels (external
    ``level``, internal Info)."""
    event_id, fmt, level = PX4_EVENTS[name]
    arguments = struct.pack(fmt, *args) if fmt else b""
    return EventMessage(event_id, time_boot_ms, sequence, level | (INFO << 4), arguments)


class _Framed(mavlink.MAVLink_message):
    """A common.xml message the dialect lacks, framed by pymavlink: ``LAYOUT`` packs the
    values of ``fieldnames`` in that order (wire order)."""

    LAYOUT: ClassVar[struct.Struct]

    def __init__(self, *values: int) -> None:
        super().__init__(self.id, self.msgname)
        self._fieldnames = self.fieldnames
        for name, value in zip(self.fieldnames, values, strict=True):
            setattr(self, name, value)

    def pack(self, mav: mavlink.MAVLink, force_mavlink1: bool = False) -> bytes:
        payload = self.LAYOUT.pack(*(getattr(self, n) for n in self.fieldnames))
        return self._pack(mav, self.crc_extra, payload, force_mavlink1=False)


class CurrentEventSequence(_Framed):
    """CURRENT_EVENT_SEQUENCE (411): the latest event sequence and flags."""

    id, msgname, crc_extra = 411, "CURRENT_EVENT_SEQUENCE", 106
    fieldnames: ClassVar[list[str]] = ["sequence", "flags"]
    LAYOUT = struct.Struct("<HB")


class ResponseEventError(_Framed):
    """RESPONSE_EVENT_ERROR (413): a requested sequence no longer (or never) held."""

    id, msgname, crc_extra = 413, "RESPONSE_EVENT_ERROR", 77
    fieldnames: ClassVar[list[str]] = [
        "sequence", "sequence_oldest_available", "target_system", "target_component", "reason"
    ]  # fmt: skip
    LAYOUT = struct.Struct("<HHBBB")


class RequestEventMessage(mavlink.MAVLink_message):
    """REQUEST_EVENT (412) as pymavlink's decoder needs it (fields in common.xml order,
    ``orders`` into the wire order ``<HHBB``)."""

    id, msgname, crc_extra = 412, "REQUEST_EVENT", 33
    fieldnames: ClassVar[list[str]] = [
        "target_system", "target_component", "first_sequence", "last_sequence"
    ]  # fmt: skip
    ordered_fieldnames: ClassVar[list[str]] = [
        "first_sequence", "last_sequence", "target_system", "target_component"
    ]  # fmt: skip
    fieldtypes: ClassVar[list[str]] = ["uint8_t", "uint8_t", "uint16_t", "uint16_t"]
    orders: ClassVar[list[int]] = [2, 3, 0, 1]
    lengths: ClassVar[list[int]] = [1, 1, 1, 1]
    array_lengths: ClassVar[list[int]] = [0, 0, 0, 0]
    unpacker = struct.Struct("<HHBB")
    instance_field = None
    instance_offset = -1

    def __init__(self, target_system: int, target_component: int, first_sequence: int,
                 last_sequence: int) -> None:  # fmt: skip
        super().__init__(self.id, self.msgname)
        self._fieldnames = self.fieldnames
        self.target_system, self.target_component = target_system, target_component
        self.first_sequence, self.last_sequence = first_sequence, last_sequence


mavlink.mavlink_map.setdefault(RequestEventMessage.id, RequestEventMessage)


class EventLog:
    """PX4's event buffer and send protocol for one link (see the module docstring)."""

    def __init__(self) -> None:
        self._held: deque[EventMessage] = deque(maxlen=BUFFER_EVENTS)
        self._next = 0
        self._current_t_s = -CURRENT_SEQUENCE_INTERVAL_S

    def record(self, name: str, args: tuple[int, ...], time_boot_ms: int) -> EventMessage:
        """The EVENT of PX4 event ``name``, numbered and kept."""
        msg = px4_event(name, args, time_boot_ms, self._next)
        self._held.append(msg)
        self._next = (self._next + 1) & 0xFFFF
        return msg

    def current_sequence(self, t_s: float) -> CurrentEventSequence | None:
        """CURRENT_EVENT_SEQUENCE when ``CURRENT_SEQUENCE_INTERVAL_S`` has passed, else None."""
        if t_s - self._current_t_s < CURRENT_SEQUENCE_INTERVAL_S:
            return None
        self._current_t_s = t_s
        flags = 0 if self._held else FLAG_RESET
        return CurrentEventSequence((self._next - 1) & 0xFFFF, flags)

    def answer(self, request: RequestEventMessage, system: int, component: int) -> list:
        """The replies to a REQUEST_EVENT from ``system``/``component``: per sequence from
        first to last inclusive (wrapping at 2^16), the EVENT still held or a
        RESPONSE_EVENT_ERROR; at most MAX_REPLIES."""
        held = {m.sequence: m for m in self._held}
        count = min(((request.last_sequence - request.first_sequence) & 0xFFFF) + 1, MAX_REPLIES)
        replies: list = []
        for k in range(count):
            seq = (request.first_sequence + k) & 0xFFFF
            if seq in held:
                replies.append(held[seq])
                continue
            oldest = self._oldest_after(seq)
            replies.append(ResponseEventError(seq, oldest, system, component, REASON_UNAVAILABLE))
        return replies

    def _oldest_after(self, seq: int) -> int:
        """``EventBuffer::get_oldest_sequence_after``: the held sequence nearest after
        ``seq`` (wrapping), else the latest."""
        best, best_diff = (self._next - 1) & 0xFFFF, 0xFFFF
        for m in self._held:
            diff = (m.sequence - seq) & 0xFFFF
            if m.sequence != seq and diff < best_diff:
                best, best_diff = m.sequence, diff
        return best
