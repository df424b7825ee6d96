"""Readable text for PX4's MAVLink ``EVENT`` messages (id 410, the events protocol).

PX4 tells an onboard (non-GCS) client why it refuses to arm or to switch mode only with
EVENT, never STATUSTEXT. An event carries an id and up to 40 bytes of arguments; the text is
in PX4's event metadata (``all_events.json``, made by PX4's ``Tools/px4events`` and libevents'
``scripts/combine.py``), which :class:`EventCatalog` loads.

Decoding follows mavlink/libevents ``libs/cpp/parse/parser.cpp`` (``Parser::loadDefinitions``,
``findEnumDefinition``, ``ParsedEvent::processMessage``, ``getFormattedArgument``):

* Metadata format 2: ``components`` keyed by component id (the event id's top 8 bits), each
  with a ``namespace``, ``enums`` keyed by name and ``event_groups.<group>.events`` keyed by
  sub-id (the low 24 bits). A component without a namespace, an enum of no integer type and
  an event with an argument type that resolves to nothing are skipped, as libevents does.
* Arguments are packed back to back, little-endian, in the order of the event's
  ``arguments``: ``uint8_t`` .. ``int64_t``, ``float``, or an enum, stored as the enum's
  ``type``. An unqualified enum name is looked up in the event's namespace, ``ns::name`` in
  ``ns`` (PX4's C++ ``events::px4::enums::X`` is ``px4::X`` in the json). Bytes past the 40
  of the message read as 0.
* ``{N}`` is argument N (1-based): integers in decimal, floats like C++ ``ostream`` (``%g``);
  ``{N:.D}`` prints a float with D decimals; a trailing unit (``{N:.1m/s}``, ``{Nm}``) is
  appended after a space, ``m_v`` printed as ``m``. An enum prints its entry's description,
  or ``(unknown: V)``; a bitfield enum the descriptions of its set bits, joined by the
  enum's ``separator`` (default ``|``). A placeholder with a bad index stays as it is.
* ``\\X`` is a literal X. Tags: ``<param>P</param>`` and ``<a href="U">T</a>`` print P and T;
  ``<profile name="dev">..</profile>`` keeps its content (we are the ``dev`` profile, as is
  libevents' default), ``name="!dev"`` or another profile drops it; unknown tags are dropped
  with their content. The result is on one line (whitespace runs become one space).

pymavlink's dialects (from ArduPilot's message set) have no EVENT message: a received one
arrives as ``UNKNOWN_410`` holding the raw frame, which :func:`describe_event_message`
decodes with the layout of mavlink common.xml (53-byte payload ``<IIHBBB40s``: id,
event_time_boot_ms, sequence, destination_component, destination_system, log_levels,
arguments; CRC extra 160; trailing zero bytes may be truncated, as MAVLink 2 allows).
:func:`frame_payload` checks and unpads such a frame for any message id
(:mod:`.event_replay` decodes the other messages of the events protocol with it).
"""

from __future__ import annotations

import json
import os
import re
import struct
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from pymavlink.generator.mavcrc import x25crc

#: Environment variable naming a PX4 event metadata file (``all_events.json``).
ENV_VAR = "MCOPTER_PX4_EVENTS"
#: ``get_type()`` of an EVENT message: by name where the dialect has it, else unknown id 410.
EVENT_MESSAGE_TYPES = ("EVENT", "UNKNOWN_410")
#: External log levels (``log_levels & 0x0F``), from mavlink common.xml.
LOG_LEVELS = (
    "emergency",
    "alert",
    "critical",
    "error",
    "warning",
    "notice",
    "info",
    "debug",
    "protocol",
    "disabled",
)

_ARGUMENTS_LEN = 40  # bytes of EVENT.arguments
_PROFILE = "dev"
_BASE_TYPES = {
    "uint8_t": "<B",
    "int8_t": "<b",
    "uint16_t": "<H",
    "int16_t": "<h",
    "uint32_t": "<I",
    "int32_t": "<i",
    "uint64_t": "<Q",
    "int64_t": "<q",
    "float": "<f",
}
_PAYLOAD = struct.Struct("<IIHBBB40s")
_CRC_EXTRA = 160
_V2_HEADER_LEN = 10
_PLACEHOLDER = re.compile(r"(\d+)(?::(?:\.(\d*))?)?(.*)", re.DOTALL)


@dataclass(frozen=True, slots=True)
class _Enum:
    """One metadata enum: its storage type, whether a bitfield, its entries' descriptions."""

    fmt: str
    bitfield: bool
    separator: str
    entries: Mapping[int, str]


@dataclass(frozen=True, slots=True)
class _Event:
    """One event: ``namespace/name``, templates, and each argument's (struct format, enum)."""

    label: str
    message: str
    description: str
    args: tuple[tuple[str, _Enum | None], ...]


class EventCatalog:
    """PX4 event metadata: turns an event id and its argument bytes into text.

    Made by :meth:`load`, :meth:`from_json` or :meth:`empty`; immutable.
    """

    __slots__ = ("_events",)

    def __init__(self, events: Mapping[int, _Event]) -> None:
        self._events = dict(events)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> EventCatalog:
        """Read an ``all_events.json``; ``ValueError`` naming the file if unreadable or invalid."""
        try:
            data = Path(path).read_bytes()
        except OSError as e:
            raise ValueError(
                f"PX4 event metadata {os.fspath(path)}: cannot read: {e.strerror or e}"
            ) from e
        return cls.from_json(data, os.fspath(path))

    @classmethod
    def from_json(cls, data: bytes | str, source: str) -> EventCatalog:
        """The catalog of an ``all_events.json`` held in memory (e.g. downloaded from the
        vehicle); ``ValueError`` naming ``source`` if it is not UTF-8, not JSON or invalid."""
        where = f"PX4 event metadata {source}"
        try:
            text = data.decode("utf-8") if isinstance(data, bytes | bytearray) else data
            parsed = json.loads(text)
        except UnicodeDecodeError as e:
            raise ValueError(f"{where}: not UTF-8 text") from e
        except json.JSONDecodeError as e:
            raise ValueError(f"{where}: invalid JSON at line {e.lineno}: {e.msg}") from e
        except RecursionError as e:
            raise ValueError(f"{where}: invalid JSON: nested too deeply") from e
        try:
            return cls(_parse(parsed))
        except KeyError as e:
            raise ValueError(f"{where}: invalid: missing key {e}") from e
        except (TypeError, ValueError, AttributeError) as e:
            raise ValueError(f"{where}: invalid: {e}") from e

    @classmethod
    def empty(cls) -> EventCatalog:
        """A catalog that knows no event (every id gets the raw fallback text)."""
        return cls({})

    def __len__(self) -> int:
        """Number of events known."""
        return len(self._events)

    def describe(self, event_id: int, arguments: bytes, *, details: bool = False) -> str:
        """``[namespace/name] message``, or the raw id and arguments if the id is unknown.

        ``arguments`` are the message's argument bytes (short is zero-filled); ``details``
        appends the event's description, if it has one, after `` -- ``.
        """
        event = self._events.get(event_id)
        if event is None:
            used = bytes(arguments).rstrip(b"\0").hex() or "(all zero)"
            return (
                f"PX4 event 0x{event_id:08x} (component {event_id >> 24}, "
                f"sub-id {event_id & 0xFFFFFF}), arguments {used}"
            )
        values = _values(event, bytes(arguments))
        text = f"[{event.label}] {_render(event.message, event, values)}"
        if details and event.description:
            text += f" -- {_render(event.description, event, values)}"
        return text


def default_catalog_path() -> Path | None:
    """The metadata file named by ``$MCOPTER_PX4_EVENTS``, or None if it is unset or empty."""
    value = os.environ.get(ENV_VAR, "")
    return Path(value) if value else None


def describe_event_message(msg: object, catalog: EventCatalog, *, details: bool = False) -> str:
    """``level: [namespace/name] message`` for a received EVENT (see ``EVENT_MESSAGE_TYPES``).

    ``msg`` is a pymavlink message: EVENT (fields ``id``, ``arguments``, ``log_levels``) or
    ``UNKNOWN_410`` (its raw MAVLink 2 frame is decoded). ``ValueError`` for another
    message type or a frame of the wrong length or CRC.
    """
    event_id, _, log_levels, arguments = event_fields(msg)
    level = log_levels & 0x0F
    name = LOG_LEVELS[level] if level < len(LOG_LEVELS) else f"level {level}"
    return f"{name}: {catalog.describe(event_id, arguments, details=details)}"


def message_source(msg: object) -> tuple[int, int]:
    """(system, component) of a received message; pymavlink leaves them 0 in the header of
    an ``UNKNOWN_*`` message, so they are read from its MAVLink 2 frame (bytes 5 and 6)."""
    system, component = msg.get_srcSystem(), msg.get_srcComponent()
    if system == 0 and msg.get_type().startswith("UNKNOWN_"):
        frame = bytes(msg.get_msgbuf())
        if len(frame) > 6 and frame[0] == 0xFD:
            return frame[5], frame[6]
    return system, component


def event_fields(msg: object) -> tuple[int, int, int, bytes]:
    """(id, sequence, log_levels, arguments) of a received EVENT (see ``EVENT_MESSAGE_TYPES``);
    ``ValueError`` for another message type or a damaged ``UNKNOWN_410`` frame."""
    kind = msg.get_type()
    if kind == "EVENT":
        return msg.id, msg.sequence, msg.log_levels, bytes(msg.arguments)
    if kind != "UNKNOWN_410":
        raise ValueError(f"not an EVENT message: {kind}")
    payload = frame_payload(bytes(msg.get_msgbuf()), _PAYLOAD.size, _CRC_EXTRA, "EVENT")
    event_id, _, sequence, _, _, log_levels, arguments = _PAYLOAD.unpack(payload)
    return event_id, sequence, log_levels, arguments


def frame_payload(frame: bytes, size: int, crc_extra: int, name: str) -> bytes:
    """The payload of a MAVLink 2 frame of a ``size``-byte message, zero-filled to ``size``
    (MAVLink 2 truncates trailing zeros), its CRC checked with ``crc_extra``; ``ValueError``
    naming the message ``name`` for a frame of the wrong length or CRC."""
    if len(frame) < _V2_HEADER_LEN + 2:
        raise ValueError(f"{name} frame too short ({len(frame)} bytes)")
    end = _V2_HEADER_LEN + frame[1]
    if len(frame) < end + 2 or frame[1] > size:
        raise ValueError(f"{name} frame of bad length ({len(frame)} bytes, payload {frame[1]})")
    crc = x25crc(frame[1:end])
    crc.accumulate([crc_extra])
    if crc.crc != int.from_bytes(frame[end : end + 2], "little"):
        raise ValueError(f"{name} frame with a bad CRC")
    return frame[_V2_HEADER_LEN:end].ljust(size, b"\0")


def _parse(data: object) -> dict[int, _Event]:
    """Events by id from the decoded json (format 2), enums resolved."""
    if not isinstance(data, dict) or not isinstance(data.get("components"), dict):
        raise ValueError("no 'components' object")
    version = data.get("version")
    if not isinstance(version, int) or version < 2:
        raise ValueError(f"format version {version!r}, need 2 or later (objects keyed by id)")
    components = {
        int(key) & 0xFF: comp
        for key, comp in data["components"].items()
        if isinstance(comp, dict) and "namespace" in comp
    }
    enums: dict[tuple[str, str], _Enum] = {}
    for comp in components.values():
        for name, spec in comp.get("enums", {}).items():
            if spec["type"] in _BASE_TYPES and spec["type"] != "float":
                enums[(comp["namespace"], name)] = _Enum(
                    fmt=_BASE_TYPES[spec["type"]],
                    bitfield=bool(spec.get("is_bitfield", False)),
                    separator=str(spec.get("separator", "|")),
                    entries={int(v): str(e["description"]) for v, e in spec["entries"].items()},
                )
    events: dict[int, _Event] = {}
    for comp_id, comp in sorted(components.items()):
        namespace = comp["namespace"]
        for group in comp.get("event_groups", {}).values():
            for sub_id, spec in group["events"].items():
                args = [_arg_type(namespace, a["type"], enums) for a in spec.get("arguments", [])]
                event_id = (comp_id << 24) | (int(sub_id) & 0xFFFFFF)
                if None in args or event_id in events:
                    continue
                events[event_id] = _Event(
                    label=f"{namespace}/{spec['name']}",
                    message=str(spec["message"]),
                    description=str(spec.get("description", "")),
                    args=tuple(args),
                )
    return events


def _arg_type(
    namespace: str, type_name: str, enums: Mapping[tuple[str, str], _Enum]
) -> tuple[str, _Enum | None] | None:
    """(struct format, enum or None) of an argument type, or None if it names nothing."""
    if type_name in _BASE_TYPES:
        return _BASE_TYPES[type_name], None
    ns, sep, name = type_name.partition("::")
    enum = enums.get((ns, name) if sep else (namespace, type_name))
    return None if enum is None else (enum.fmt, enum)


def _values(event: _Event, arguments: bytes) -> list[int | float]:
    """Each argument of ``event`` unpacked from the 40 argument bytes (zero past them)."""
    buf = arguments[:_ARGUMENTS_LEN].ljust(_ARGUMENTS_LEN, b"\0")
    out: list[int | float] = []
    offset = 0
    for fmt, _ in event.args:
        size = struct.calcsize(fmt)
        chunk = buf[offset : offset + size] if offset + size <= _ARGUMENTS_LEN else bytes(size)
        out.append(struct.unpack(fmt, chunk)[0])
        offset += size
    return out


def _format_arg(value: int | float, enum: _Enum | None, digits: str | None, unit: str) -> str:
    """One argument as libevents prints it: number (and unit), or enum text."""
    if enum is not None:
        return _enum_text(enum, int(value))
    if isinstance(value, float):
        shown = f"{value:.{int(digits or 0)}f}" if digits is not None else f"{value:g}"
    else:
        shown = str(value)
    if unit:
        shown += " " + ("m" if unit == "m_v" else unit)
    return shown


def _enum_text(enum: _Enum, value: int) -> str:
    """An enum value's entry description, or the descriptions of its set bits (bitfield)."""
    if not enum.bitfield:
        return enum.entries.get(value, f"(unknown: {value})")
    bits = struct.calcsize(enum.fmt) * 8
    value &= (1 << bits) - 1
    parts = [enum.entries.get(1 << i, f"(unknown: {value})") for i in range(bits) if value >> i & 1]
    return enum.separator.join(parts)


def _find(s: str, chars: str, start: int) -> int:
    """Index of the first unescaped character of ``chars`` in ``s[start:]``, or -1."""
    i = start
    while i < len(s):
        if s[i] == "\\":
            i += 2
            continue
        if s[i] in chars:
            return i
        i += 1
    return -1


def _tag(s: str, i: int) -> tuple[str, int, int] | None:
    """The tag opening at ``s[i] == '<'``: (replacement, end index, characters to skip)."""
    name_end, content_start = _find(s, "> ", i), _find(s, ">", i)
    if name_end < 0 or content_start < 0:
        return None
    tag = s[i + 1 : name_end]
    closing = s.find(f"</{tag}>", name_end)
    if closing < 0:
        return None
    content = s[content_start + 1 : closing]
    attr_name = attr = ""
    if s[name_end] == " ":
        attrs = s[name_end + 1 : content_start]
        eq = attrs.find('="')
        quote = _find(attrs, '"', eq + 2) if eq >= 0 else -1
        if quote >= 0:
            attr_name, attr = attrs[:eq], attrs[eq + 2 : quote]
    end = closing + len(tag) + 3
    if tag in ("param", "a"):
        return content, end, len(content)  # printed as is, not parsed further
    if tag == "profile":
        if attr_name == "name" and attr:
            drop = attr[1:] == _PROFILE if attr.startswith("!") else attr != _PROFILE
            content = "" if drop else content
        return content, end, 0  # kept content is parsed on
    return "", end, 0  # unknown tag: dropped with its content


def _render(template: str, event: _Event, values: list[int | float]) -> str:
    """``template`` with escapes, tags and ``{N...}`` placeholders processed, on one line."""
    s, i = template, 0
    while i < len(s):
        c = s[i]
        if c == "\\":
            s = s[:i] + s[i + 1 :]  # the next character is literal
            i += 1
            continue
        if c == "<" and (tag := _tag(s, i)) is not None:
            text, end, skip = tag
            s = s[:i] + text + s[end:]
            i += skip
            continue
        if c == "{":
            close = s.find("}", i)
            m = _PLACEHOLDER.fullmatch(s, i + 1, close) if close >= 0 else None
            index = int(m.group(1)) - 1 if m else -1
            if m and 0 <= index < len(values):
                text = _format_arg(values[index], event.args[index][1], m.group(2), m.group(3))
                s = s[:i] + text + s[close + 1 :]
                i += len(text)
                continue
        i += 1
    return " ".join(s.split())
