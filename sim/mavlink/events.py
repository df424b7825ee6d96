"""PX4's EVENT message (id 410, the events protocol) as the simulated PX4 sends it.

pymavlink's ardupilotmega dialect has no EVENT, so :class:`EventMessage` packs it with the
layout of mavlink common.xml (``<IIHBBB40s``: id, event_time_boot_ms, sequence,
destination_component, destination_system, log_levels, arguments; CRC extra 160) through
pymavlink's own framing (sequence numbers and signing as any other message).

Event ids are PX4's (``events::ID(name)``: component 1 in the top 8 bits, the sub-id of
``../shared/firmware/px4-sih/events/all_events.json`` below), log levels PX4's
(external | internal << 4, src/lib/events/events.h); the arguments are packed
little-endian in the order of the event's ``arguments``.
"""

from __future__ import annotations

import struct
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
