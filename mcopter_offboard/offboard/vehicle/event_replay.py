"""Catching up on the PX4 events sent before we listened (the MAVLink events protocol).

PX4 reports a failing health check as an EVENT (id 410) only when the check's result
changes: a client that connects later hears the denial ("Resolve system health failures
first") but not the failure it names. The events protocol lets it ask again. PX4
(``src/modules/mavlink/mavlink_events.h`` / ``.cpp``): every EVENT carries a uint16
``sequence``; the last ``BUFFER_EVENTS`` events are kept in a ring buffer
(``EventBuffer(int capacity = 20)``); ``SendProtocol::update`` sends CURRENT_EVENT_SEQUENCE
(411: the latest sequence, flag RESET if the buffer is empty) every 3 s
(``current_sequence_interval``); ``SendProtocol::handle_request_event`` re-sends every
sequence from ``first_sequence`` to ``last_sequence`` of a REQUEST_EVENT (412) that it still
holds and answers each other one with RESPONSE_EVENT_ERROR (413).

The client follows mavlink/libevents ``libs/cpp/protocol/receive.h`` (``ReceiveProtocol``):
the first EVENT or CURRENT_EVENT_SEQUENCE sets the sequence, a newer one than the next
expected is a gap that is requested, a RESET flag starts over, an older one is a replay or
a duplicate. libevents starts at the first sequence it hears and asks one sequence at a
time, again after 100 ms until answered; :class:`EventReplay` also asks, once, for the
events PX4 still holds from before it heard the first sequence (at most ``BUFFER_EVENTS``
back), asks for each gap once as one range (clipped to what PX4 can still hold), and never
asks again: every request is bounded and none waits.

pymavlink's ardupilotmega dialect has none of 410-413: CURRENT_EVENT_SEQUENCE and
RESPONSE_EVENT_ERROR arrive as ``UNKNOWN_411`` / ``UNKNOWN_413`` and are decoded from their
frames with the layouts and CRC extras of mavlink common.xml (411: ``<HB`` sequence, flags,
CRC extra 106, checked on PX4 SIH's frame ``fd0100000301019b010004ea7a``, sequence 4;
413: ``<HHBBB`` sequence, sequence_oldest_available, target_system, target_component,
reason, CRC extra 77); REQUEST_EVENT is :class:`RequestEvent`, a pymavlink message class
(``<HHBB`` first_sequence, last_sequence, target_system, target_component, CRC extra 33),
so pymavlink frames, numbers and signs it as any other message.
"""

from __future__ import annotations

import struct
from typing import ClassVar

from ..link.mav import mavlink
from .events import (
    EVENT_MESSAGE_TYPES,
    EventCatalog,
    describe_event_message,
    event_fields,
    frame_payload,
)

#: events PX4 keeps for re-sending (``EventBuffer`` capacity)
BUFFER_EVENTS = 20
#: a requested event not answered within this long is no longer awaited [s]
REPLY_WAIT_S = 0.5
#: events kept by sequence for the refusal reasons and the deduplication
EVENTS_KEPT = 64
CURRENT_SEQUENCE_TYPES = ("CURRENT_EVENT_SEQUENCE", "UNKNOWN_411")
ERROR_TYPES = ("RESPONSE_EVENT_ERROR", "UNKNOWN_413")
#: every message type :meth:`EventReplay.on_message` handles
PROTOCOL_TYPES = (*EVENT_MESSAGE_TYPES, *CURRENT_SEQUENCE_TYPES, *ERROR_TYPES)
#: MAV_EVENT_CURRENT_SEQUENCE_FLAGS_RESET
FLAG_RESET = 1
_CURRENT = struct.Struct("<HB")
_CURRENT_CRC_EXTRA = 106
_ERROR = struct.Struct("<HHBBB")
_ERROR_CRC_EXTRA = 77
_MOD = 1 << 16


class RequestEvent(mavlink.MAVLink_message):
    """REQUEST_EVENT (412): re-send the events ``first_sequence`` .. ``last_sequence``
    (inclusive, wrapping at 2^16) of ``target_system``/``target_component``."""

    id = 412
    msgname = "REQUEST_EVENT"
    fieldnames: ClassVar[list[str]] = [
        "first_sequence",
        "last_sequence",
        "target_system",
        "target_component",
    ]
    ordered_fieldnames: ClassVar[list[str]] = fieldnames
    fieldtypes: ClassVar[list[str]] = ["uint16_t", "uint16_t", "uint8_t", "uint8_t"]
    crc_extra = 33
    unpacker = struct.Struct("<HHBB")

    def __init__(
        self, first_sequence: int, last_sequence: int, target_system: int, target_component: int
    ) -> None:
        super().__init__(RequestEvent.id, RequestEvent.msgname)
        self._fieldnames = RequestEvent.fieldnames
        self.first_sequence = first_sequence
        self.last_sequence = last_sequence
        self.target_system = target_system
        self.target_component = target_component

    def pack(self, mav: object, force_mavlink1: bool = False) -> bytes:
        payload = self.unpacker.pack(
            self.first_sequence, self.last_sequence, self.target_system, self.target_component
        )
        return self._pack(mav, self.crc_extra, payload, force_mavlink1=force_mavlink1)


def current_sequence(msg: object) -> tuple[int, int]:
    """(sequence, flags) of a received CURRENT_EVENT_SEQUENCE; ``ValueError`` if damaged."""
    if msg.get_type() == "CURRENT_EVENT_SEQUENCE":
        return msg.sequence, msg.flags
    payload = frame_payload(
        bytes(msg.get_msgbuf()), _CURRENT.size, _CURRENT_CRC_EXTRA, "CURRENT_EVENT_SEQUENCE"
    )
    sequence, flags = _CURRENT.unpack(payload)
    return sequence, flags


def _error_sequence(msg: object) -> int:
    """The sequence a RESPONSE_EVENT_ERROR says is unavailable; ``ValueError`` if damaged."""
    if msg.get_type() == "RESPONSE_EVENT_ERROR":
        return msg.sequence
    payload = frame_payload(
        bytes(msg.get_msgbuf()), _ERROR.size, _ERROR_CRC_EXTRA, "RESPONSE_EVENT_ERROR"
    )
    return _ERROR.unpack(payload)[0]


def _newer(a: int, b: int) -> bool:
    """Sequence ``a`` comes after ``b`` (wrap-around as libevents' ``compareSequence``)."""
    return a != b and (a - b) % _MOD <= _MOD // 2


class EventReplay:
    """The vehicle's event sequence as heard: events kept by sequence, requests to send.

    Times are ``time.monotonic()`` [s].
    """

    def __init__(self) -> None:
        self._newest: int | None = None
        #: event texts by sequence, in arrival order (the last ``EVENTS_KEPT``)
        self._events: dict[int, str] = {}
        #: requested sequences not answered yet -> when asked [s]
        self._asked: dict[int, float] = {}
        self._requests: list[tuple[int, int]] = []
        #: sequences requested and events received again on request, so far
        self.requested = 0
        self.replayed = 0

    def on_message(self, msg: object, catalog: EventCatalog, now: float) -> bool:
        """Fold one message of ``PROTOCOL_TYPES`` in; True for a new live EVENT (one past the
        newest sequence heard: for the view's texts), False otherwise (a replayed or
        duplicate EVENT, a damaged frame, the other messages)."""
        kind = msg.get_type()
        try:
            if kind in EVENT_MESSAGE_TYPES:
                sequence = event_fields(msg)[1]
                return self._on_event(sequence, describe_event_message(msg, catalog), now)
            if kind in CURRENT_SEQUENCE_TYPES:
                self._on_current(*current_sequence(msg), now)
            elif kind in ERROR_TYPES:
                self._asked.pop(_error_sequence(msg), None)
        except ValueError:  # a damaged frame: nothing to learn
            pass
        return False

    def take_requests(self) -> list[tuple[int, int]]:
        """The (first, last) sequence ranges to request now (each is returned once)."""
        out, self._requests = self._requests, []
        return out

    def awaiting(self, now: float) -> bool:
        """Some requested event is neither answered nor ``REPLY_WAIT_S`` overdue."""
        return any(now - t < REPLY_WAIT_S for t in self._asked.values())

    def texts(self) -> list[str]:
        """The kept events' texts, oldest sequence first."""
        if self._newest is None:
            return []
        newest = self._newest
        order = sorted(self._events, key=lambda s: (s - newest - 1) % _MOD)
        return [self._events[s] for s in order]

    def _on_event(self, sequence: int, text: str, now: float) -> bool:
        if sequence in self._events:
            return False
        self.replayed += self._asked.pop(sequence, None) is not None
        live = self._newest is None or _newer(sequence, self._newest)
        if live:
            self._catch_up(sequence, now, inclusive=False)
        self._events[sequence] = text
        if len(self._events) > EVENTS_KEPT:
            del self._events[next(iter(self._events))]
        return live

    def _on_current(self, sequence: int, flags: int, now: float) -> None:
        if flags & FLAG_RESET:  # rebooted (or nothing sent yet): the old sequences are void
            self._newest = None
            self._events.clear()
            self._asked.clear()
        if self._newest is None or _newer(sequence, self._newest):
            self._catch_up(sequence, now, inclusive=True)

    def _catch_up(self, sequence: int, now: float, *, inclusive: bool) -> None:
        """``sequence`` is the newest: request what is missing before it (and it, if
        ``inclusive``), at most what PX4 still holds."""
        last = sequence if inclusive else (sequence - 1) % _MOD
        most = BUFFER_EVENTS if inclusive else BUFFER_EVENTS - 1
        gap = most if self._newest is None else min((last - self._newest) % _MOD, most)
        self._newest = sequence
        wanted = [(last - k) % _MOD for k in range(gap - 1, -1, -1)]
        wanted = [s for s in wanted if s not in self._events]
        if not wanted:
            return
        self._requests.append((wanted[0], wanted[-1]))
        for s in wanted:
            self._asked[s] = now
        self.requested += len(wanted)
