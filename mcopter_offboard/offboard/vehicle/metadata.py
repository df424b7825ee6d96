"""PX4's event metadata fetched from the vehicle, as QGroundControl does.

PX4 sends an onboard client the reasons it refuses to arm only as ``EVENT`` messages (id
410), whose text is in the vehicle's event metadata (:mod:`.events`). This module downloads
that metadata over MAVLink, so no local ``all_events.json`` is needed. Every wait is bounded
(:data:`FETCH_TIMEOUT_S` for the whole fetch); any failure is a :class:`MetadataError`
with a one-line reason.

Sequence (QGroundControl ``src/Vehicle/ComponentInformation/ComponentInformationManager.cc``:
``RequestMetaDataTypeStateMachine::_stateRequestCompInfo``, ``_stateRequestCompInfoDeprecated``,
``_requestMessageResultHandler``, then ``CompInfoGeneral`` for the uris of the other types):

1. ``MAV_CMD_REQUEST_MESSAGE`` (512) for ``COMPONENT_METADATA`` (397): its ``uri`` names the
   general metadata file (PX4 ``src/modules/mavlink/streams/COMPONENT_METADATA.hpp``
   answers ``mftp://etc/extras/component_general.json.xz``; the message is sent before the
   COMMAND_ACK). If the vehicle refuses it (an older PX4), the deprecated
   ``COMPONENT_INFORMATION`` (395, ``general_metadata_uri``). QGroundControl also falls
   back when 397 is accepted but never arrives; here a request accepted without the message
   (none within :data:`ACCEPTED_GRACE_S` of the ACK, twice) is a failure, which keeps a
   vehicle that accepts any request from costing two more time-outs.
2. Download it over MAVLink FTP, xz-decompress it (QGC ``QGCCompression::decompressIfNeeded``;
   here by the xz magic bytes or the ``.xz`` name). It is PX4's
   ``src/lib/component_information/generate_component_general.py`` output:
   ``{"version": 1, "metadataTypes": [{"type", "uri", "fileCrc", "uriFallback", ...}]}``.
3. The entry of type ``COMP_METADATA_TYPE_EVENTS`` (4) names the event metadata, e.g.
   ``mftp://etc/extras/all_events.json.xz``; download it, check its ``fileCrc`` (MAVLink's
   CRC-32 of the file as served: reflected polynomial 0xEDB88320, initial value 0, no final
   xor, ``generate_component_general.py`` ``crc_update``), decompress it and build the
   :class:`~.events.EventCatalog`. Only ``mftp://`` uris are fetched: the ``uriFallback``
   (https) would need the internet, which a flight set-up must not wait for.

pymavlink's dialects have neither 397 nor 395: they arrive as ``UNKNOWN_397`` /
``UNKNOWN_395`` and are decoded from the raw MAVLink 2 frame, CRC checked (mavlink
common.xml: 397 ``<II100s`` time_boot_ms, file_crc, uri, CRC extra 182; 395 ``<III100s100s``
time_boot_ms, general_metadata_file_crc, peripherals_metadata_file_crc,
general_metadata_uri, peripherals_metadata_uri, CRC extra 0).

MAVLink FTP (:class:`FtpClient`; mavlink.io services/ftp, PX4
``src/modules/mavlink/mavlink_ftp.cpp``): FILE_TRANSFER_PROTOCOL (110) carries a 12-byte
header ``<HBBBBBBI`` (seq, session, opcode, size, req_opcode, burst_complete, padding,
offset) and up to 239 data bytes. PX4 answers a request of sequence ``s`` with ``s + 1``
(ACK 128 / NAK 129 with the error code in data[0]), keeps its last reply of at most 4 bytes
and resends it for a request repeating that sequence, so a retry keeps its sequence and a
new request takes the one after the last reply seen; the first sequence is random, so a
reply PX4 kept from an earlier client is not taken for ours. Read-only opcodes only:

* ``OpenFileRO`` (4), path in data -> session and the file size (uint32). PX4 has one
  session per MAVLink link: ``NoSessionsAvailable`` (5), left by an earlier client that
  died mid-transfer, is answered with ``ResetSessions`` (2) and one more open.
* ``BurstReadFile`` (15) from an offset: PX4 streams ACKs of 239 bytes until a NAK
  ``EndOfFile`` (6), or sets ``burst_complete`` after about 35 kB. The tail still missing
  after a burst is burst again; a hole inside (a lost packet) is read with
  ``ReadFile`` (5) at its offset; a vehicle whose bursts bring nothing twice is read with
  ``ReadFile`` only.
* ``TerminateSession`` (1), always, also after a failure (best effort, briefly past the
  deadline).

pymavlink's ``mavftp.py`` was not used: it reads the connection itself (``recv_match``
loops with sleeps), which would bypass :class:`~..link.mav.Link` (its peer pinning, ``.tlog``
and signing) and the set-up's bounded waits.
"""

from __future__ import annotations

import contextlib
import json
import lzma
import random
import re
import struct
import time
import zlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

from pymavlink.generator.mavcrc import x25crc

from ..link.mav import Link, mavlink
from .events import EventCatalog, message_source

#: Bound of the whole fetch (request, two downloads, decompression) [s]
FETCH_TIMEOUT_S = 5.0
#: Wait for one FTP reply, or for the next packet of a burst [s]
REPLY_TIMEOUT_S = 0.3
#: Sends of one FTP request (the first and its retries)
FTP_ATTEMPTS = 5
#: Wait for the answer to one MAV_CMD_REQUEST_MESSAGE, and its sends [s]
REQUEST_TIMEOUT_S = 0.5
REQUEST_ATTEMPTS = 2
#: Wait for the message after an accepting COMMAND_ACK (PX4 sends the message first) [s]
ACCEPTED_GRACE_S = 0.2
#: Largest file downloaded, and largest decompressed json [bytes]
MAX_FILE_BYTES = 1 << 20
MAX_JSON_BYTES = 16 << 20
#: Longest single wait of :class:`LinkPort` (its ``tick`` runs at least this often) [s]
PORT_WAIT_S = 0.05
#: Grace past the deadline for the closing TerminateSession [s]
TERMINATE_GRACE_S = 0.1

MSG_COMPONENT_INFORMATION = 395
MSG_COMPONENT_METADATA = 397
COMP_METADATA_TYPE_EVENTS = 4

# MAVLink FTP opcodes and NAK error codes (mavlink.io/en/services/ftp.html)
OP_TERMINATE_SESSION = 1
OP_RESET_SESSIONS = 2
OP_OPEN_FILE_RO = 4
OP_READ_FILE = 5
OP_BURST_READ_FILE = 15
OP_ACK = 128
OP_NAK = 129
OPCODE_NAMES = {
    OP_TERMINATE_SESSION: "TerminateSession",
    OP_RESET_SESSIONS: "ResetSessions",
    OP_OPEN_FILE_RO: "OpenFileRO",
    OP_READ_FILE: "ReadFile",
    OP_BURST_READ_FILE: "BurstReadFile",
}
ERR_FAIL_ERRNO = 2
ERR_NO_SESSIONS_AVAILABLE = 5
ERR_EOF = 6
ERROR_NAMES = {
    0: "None",
    1: "Fail",
    2: "FailErrno",
    3: "InvalidDataSize",
    4: "InvalidSession",
    5: "NoSessionsAvailable",
    6: "EOF",
    7: "UnknownCommand",
    8: "FileExists",
    9: "FileProtected",
    10: "FileNotFound",
}
HEADER = struct.Struct("<HBBBBBBI")
MAX_DATA = 239
PAYLOAD_LEN = 251
#: A burst packet belongs to a request if its sequence is at most this far after it
BURST_SEQ_WINDOW = 8192
XZ_MAGIC = b"\xfd7zXZ\x00"

_V2_HEADER_LEN = 10
#: (payload layout, CRC extra, offset of the general metadata uri's field in the layout)
_URI_MESSAGES = {
    MSG_COMPONENT_METADATA: (struct.Struct("<II100s"), 182, 2),
    MSG_COMPONENT_INFORMATION: (struct.Struct("<III100s100s"), 0, 3),
}
_MESSAGE_NAMES = {
    MSG_COMPONENT_METADATA: "COMPONENT_METADATA",
    MSG_COMPONENT_INFORMATION: "COMPONENT_INFORMATION",
}
_URI_FIELDS = {MSG_COMPONENT_METADATA: "uri", MSG_COMPONENT_INFORMATION: "general_metadata_uri"}
_MFTP = re.compile(r"mftp://(?:\[;comp=(\d{1,3})\])?(.+)", re.DOTALL)


class MetadataError(Exception):
    """The metadata could not be fetched; ``str()`` is a one-line reason."""


class FtpError(MetadataError):
    """A MAVLink FTP transfer failed (NAK, no reply, bad reply, time-out)."""


class Port(Protocol):
    """What the fetch needs of a link: an encoder, ``send`` and a bounded ``receive``."""

    #: pymavlink's MAVLink object (``*_encode`` methods, ``srcSystem``)
    mav: Any

    def send(self, msg: object) -> None:
        """Send one encoded message."""

    def receive(self, timeout_s: float) -> list[object]:
        """The messages received within at most ``timeout_s`` [s] (may return early)."""


class LinkPort:
    """A :class:`Port` over a :class:`~..link.mav.Link`.

    ``receive`` waits at most :data:`PORT_WAIT_S` at a time, hands every message to
    ``on_message(rx_mono_s, msg)`` (e.g. the vehicle view) and first runs ``tick()`` (e.g.
    our HEARTBEAT and an interrupt check, which may raise).
    """

    def __init__(
        self,
        link: Link,
        *,
        on_message: Callable[[float, object], None] | None = None,
        tick: Callable[[], None] | None = None,
    ) -> None:
        self.link = link
        self.mav = link.mav
        self._on_message = on_message
        self._tick = tick

    def send(self, msg: object) -> None:
        self.link.send(msg)

    def receive(self, timeout_s: float) -> list[object]:
        if self._tick is not None:
            self._tick()
        out: list[object] = []
        if not self.link.wait(min(max(0.0, timeout_s), PORT_WAIT_S)):
            return out
        for rx, msg in self.link.recv():
            if self._on_message is not None:
                self._on_message(rx, msg)
            out.append(msg)
        return out


@dataclass(frozen=True, slots=True)
class FtpReply:
    """One FILE_TRANSFER_PROTOCOL payload from the server."""

    seq: int
    session: int
    opcode: int
    size: int
    req_opcode: int
    burst_complete: int
    offset: int
    data: bytes

    @property
    def error(self) -> str:
        """A NAK's error, by name (with the errno of FailErrno)."""
        if not self.data:
            return "NAK without an error code"
        code = self.data[0]
        name = ERROR_NAMES.get(code, f"error {code}")
        if code == ERR_FAIL_ERRNO and len(self.data) > 1:
            name += f" (errno {self.data[1]})"
        return name


@dataclass(slots=True)
class FtpStats:
    """Counters of one :class:`FtpClient`."""

    requests: int = 0
    retries: int = 0
    burst_packets: int = 0
    #: bytes of file data received (repeats included)
    bytes: int = 0


class FtpClient:
    """A bounded MAVLink FTP client for reading files (module docstring).

    Every call takes a ``deadline`` (``time.monotonic()`` [s]) and returns or raises
    :class:`FtpError` by then (the closing TerminateSession may take
    :data:`TERMINATE_GRACE_S` more).
    """

    def __init__(
        self,
        port: Port,
        target_system: int,
        target_component: int,
        *,
        reply_timeout_s: float = REPLY_TIMEOUT_S,
        attempts: int = FTP_ATTEMPTS,
    ) -> None:
        self.port = port
        self.target = (target_system, target_component)
        self.reply_timeout_s = reply_timeout_s
        self.attempts = attempts
        self.stats = FtpStats()
        self._seq = random.randrange(1 << 16)

    # -- public ----------------------------------------------------------------------------------
    def read_file(self, path: str, deadline: float, *, max_bytes: int = MAX_FILE_BYTES) -> bytes:
        """The whole file at ``path`` (as the server names it, e.g. ``etc/extras/x.xz``)."""
        session, size = self._open(path, deadline)
        try:
            if size > max_bytes:
                raise FtpError(f"{path}: {size} bytes, more than the {max_bytes} accepted")
            return self._download(path, session, size, deadline)
        finally:
            with contextlib.suppress(FtpError):
                self._transact(
                    OP_TERMINATE_SESSION,
                    session=session,
                    deadline=max(deadline, time.monotonic() + TERMINATE_GRACE_S),
                    attempts=1,
                )

    # -- transfers -------------------------------------------------------------------------------
    def _open(self, path: str, deadline: float) -> tuple[int, int]:
        name = path.encode("utf-8")
        if not name or len(name) > MAX_DATA:
            raise FtpError(f"bad path {path!r} (1 to {MAX_DATA} bytes)")
        for reset in (False, True):
            r = self._transact(OP_OPEN_FILE_RO, data=name, deadline=deadline)
            if r.opcode == OP_ACK:
                if len(r.data) < 4:
                    raise FtpError(f"{path}: OpenFileRO ACK without the file size")
                return r.session, int.from_bytes(r.data[:4], "little")
            if not reset and r.data[:1] == bytes([ERR_NO_SESSIONS_AVAILABLE]):
                self._transact(OP_RESET_SESSIONS, deadline=deadline)  # an ACK or a NAK: on
                continue
            raise FtpError(f"{path}: cannot open: {r.error}")
        raise AssertionError("unreachable")

    def _download(self, path: str, session: int, size: int, deadline: float) -> bytes:
        buf = bytearray(size)
        have = bytearray(size)  # 1 where a byte has arrived
        fruitless_bursts = 0
        while (gap := have.find(0)) >= 0:
            if time.monotonic() >= deadline:
                done = size - have.count(0)
                raise FtpError(f"{path}: timed out with {done} of {size} bytes")
            if fruitless_bursts < 2 and have.find(1, gap) < 0:  # the whole tail is missing
                got = self._burst(path, session, gap, buf, have, deadline)
                fruitless_bursts = 0 if got else fruitless_bursts + 1
            else:
                r = self._transact(
                    OP_READ_FILE, session=session, offset=gap, size=MAX_DATA, deadline=deadline
                )
                if r.opcode != OP_ACK:
                    raise FtpError(f"{path}: ReadFile at {gap} of {size}: {r.error}")
                if r.offset != gap or not r.data:
                    raise FtpError(f"{path}: ReadFile at {gap}: reply for {r.offset}, {r.size} B")
                self._store(path, r, buf, have)
        return bytes(buf)

    def _burst(
        self, path: str, session: int, offset: int, buf: bytearray, have: bytearray, deadline: float
    ) -> int:
        """One BurstReadFile from ``offset``; the number of new bytes it brought."""
        seq = self._send(OP_BURST_READ_FILE, session=session, offset=offset, size=MAX_DATA)
        self._advance(seq)
        new = 0
        idle_until = time.monotonic() + self.reply_timeout_s
        while (now := time.monotonic()) < min(idle_until, deadline):
            for r in self._replies(min(idle_until, deadline) - now):
                if r.req_opcode != OP_BURST_READ_FILE or not (
                    1 <= (r.seq - seq) & 0xFFFF <= BURST_SEQ_WINDOW
                ):
                    continue  # a reply to an earlier request
                self._advance(r.seq)
                if r.opcode == OP_NAK:  # EOF ends a burst; another error: nothing more comes
                    return new
                if r.session != session:
                    continue
                self.stats.burst_packets += 1
                new += self._store(path, r, buf, have)
                idle_until = time.monotonic() + self.reply_timeout_s
                if r.burst_complete:
                    return new
        # Ended without its end: PX4 may keep its NAK EOF (sequence: one per packet after the
        # request's, then one), which a next request of the sequence before would get back.
        self._advance((seq + -(-(len(buf) - offset) // MAX_DATA) + 1) & 0xFFFF)
        return new

    def _store(self, path: str, r: FtpReply, buf: bytearray, have: bytearray) -> int:
        """Put a data reply into ``buf``; the number of bytes new to ``have``."""
        end = r.offset + len(r.data)
        if end > len(buf):
            raise FtpError(f"{path}: data up to {end} in a file of {len(buf)} bytes (changed?)")
        self.stats.bytes += len(r.data)
        new = have[r.offset : end].count(0)
        buf[r.offset : end] = r.data
        have[r.offset : end] = b"\x01" * len(r.data)
        return new

    # -- requests and replies --------------------------------------------------------------------
    def _transact(
        self,
        opcode: int,
        *,
        session: int = 0,
        offset: int = 0,
        size: int | None = None,
        data: bytes = b"",
        deadline: float,
        attempts: int | None = None,
    ) -> FtpReply:
        """Send a request until its reply (ACK or NAK) comes; FtpError if none by the deadline.

        A retry repeats the sequence (PX4 then resends a lost short reply); a reply of that
        sequence to another opcode is one PX4 kept from before: the next try takes a new one.
        """
        name = OPCODE_NAMES.get(opcode, f"opcode {opcode}")
        for attempt in range(attempts or self.attempts):
            if time.monotonic() >= deadline:
                raise FtpError(f"no reply to {name} in time ({attempt} sent)")
            if attempt:
                self.stats.retries += 1
            seq = self._send(opcode, session=session, offset=offset, size=size, data=data)
            wait_until = min(deadline, time.monotonic() + self.reply_timeout_s)
            stale = False
            while not stale and (now := time.monotonic()) < wait_until:
                for r in self._replies(wait_until - now):
                    if r.seq != (seq + 1) & 0xFFFF or r.opcode not in (OP_ACK, OP_NAK):
                        continue
                    if r.req_opcode != opcode:
                        stale = True
                        continue
                    self._advance(r.seq)
                    return r
            if stale:
                self._seq = (seq + 2) & 0xFFFF
        raise FtpError(f"no reply to {name} after {attempts or self.attempts} sends")

    def _send(
        self,
        opcode: int,
        *,
        session: int = 0,
        offset: int = 0,
        size: int | None = None,
        data: bytes = b"",
    ) -> int:
        seq = self._seq
        count = len(data) if size is None else size
        payload = HEADER.pack(seq, session, opcode, count, 0, 0, 0, offset) + data
        msg = self.port.mav.file_transfer_protocol_encode(
            0, self.target[0], self.target[1], list(payload.ljust(PAYLOAD_LEN, b"\0"))
        )
        self.port.send(msg)
        self.stats.requests += 1
        return seq

    def _advance(self, seen: int) -> None:
        """The next request takes the sequence after ``seen`` if that is ahead of ours."""
        after = (seen + 1) & 0xFFFF
        if (after - self._seq) & 0xFFFF < 0x8000:
            self._seq = after

    def _replies(self, timeout_s: float) -> list[FtpReply]:
        out = []
        me = self.port.mav.srcSystem
        for msg in self.port.receive(timeout_s):
            if msg.get_type() != "FILE_TRANSFER_PROTOCOL":
                continue
            if message_source(msg)[0] != self.target[0] or msg.target_system not in (0, me):
                continue
            raw = bytes(int(b) & 0xFF for b in msg.payload).ljust(PAYLOAD_LEN, b"\0")
            seq, session, opcode, size, req, burst_complete, _, offset = HEADER.unpack_from(raw)
            data = raw[HEADER.size : HEADER.size + min(size, MAX_DATA)]
            out.append(FtpReply(seq, session, opcode, size, req, burst_complete, offset, data))
        return out


# -- the component information protocol ----------------------------------------------------------
@dataclass(frozen=True, slots=True)
class FetchedEvents:
    """The event metadata of a vehicle and how it was fetched."""

    catalog: EventCatalog
    #: the event metadata's uri, e.g. mftp://etc/extras/all_events.json.xz
    uri: str
    elapsed_s: float
    #: file bytes received over FTP, both files (repeats included)
    ftp_bytes: int
    ftp_requests: int
    ftp_retries: int


def fetch_event_catalog(
    port: Port,
    target_system: int,
    target_component: int,
    *,
    timeout_s: float = FETCH_TIMEOUT_S,
    reply_timeout_s: float = REPLY_TIMEOUT_S,
) -> FetchedEvents:
    """The vehicle's event metadata (module docstring), within ``timeout_s``.

    :class:`MetadataError` with the reason if it cannot be had; whatever ``port`` raises
    (e.g. an interrupt) goes through.
    """
    t0 = time.monotonic()
    deadline = t0 + timeout_s
    clients: dict[int, FtpClient] = {}

    def download(uri: str) -> bytes:
        component, path = parse_mftp_uri(uri, target_component)
        client = clients.get(component)
        if client is None:
            client = FtpClient(port, target_system, component, reply_timeout_s=reply_timeout_s)
            clients[component] = client
        return client.read_file(path, deadline)

    general_uri = request_general_metadata_uri(port, target_system, target_component, deadline)
    general = decompress(download(general_uri), general_uri)
    events_uri, events_crc = events_entry(general, general_uri)
    raw = download(events_uri)
    if events_crc is not None and mavlink_crc32(raw) != events_crc:
        raise MetadataError(
            f"{events_uri}: CRC {mavlink_crc32(raw)} differs from the listed {events_crc}"
        )
    text = decompress(raw, events_uri)
    try:
        catalog = EventCatalog.from_json(text, f"from vehicle {target_system} ({events_uri})")
    except ValueError as e:
        raise MetadataError(str(e)) from None
    if len(catalog) == 0:
        raise MetadataError(f"{events_uri} holds no event")
    stats = [c.stats for c in clients.values()]
    return FetchedEvents(
        catalog=catalog,
        uri=events_uri,
        elapsed_s=time.monotonic() - t0,
        ftp_bytes=sum(s.bytes for s in stats),
        ftp_requests=sum(s.requests for s in stats),
        ftp_retries=sum(s.retries for s in stats),
    )


def request_general_metadata_uri(
    port: Port, target_system: int, target_component: int, deadline: float
) -> str:
    """The general metadata uri from COMPONENT_METADATA, else COMPONENT_INFORMATION."""
    uri, result = _request_uri(port, target_system, target_component, MSG_COMPONENT_METADATA,
                               deadline)  # fmt: skip
    if uri is not None:
        return uri
    accepted = (mavlink.MAV_RESULT_ACCEPTED, mavlink.MAV_RESULT_IN_PROGRESS)
    if result is None:
        raise MetadataError("no answer to MAV_CMD_REQUEST_MESSAGE COMPONENT_METADATA")
    if result in accepted:
        raise MetadataError("COMPONENT_METADATA requested and accepted, but not sent")
    uri, old = _request_uri(port, target_system, target_component, MSG_COMPONENT_INFORMATION,
                            deadline)  # fmt: skip
    if uri is not None:
        return uri
    if old is None:
        fallback = "not answered"
    elif old in accepted:
        fallback = "accepted but not sent"
    else:
        fallback = f"refused ({_result_name(old)})"
    raise MetadataError(
        f"COMPONENT_METADATA refused ({_result_name(result)}), COMPONENT_INFORMATION {fallback}"
    )


def _request_uri(
    port: Port, target_system: int, target_component: int, msg_id: int, deadline: float
) -> tuple[str | None, int | None]:
    """(uri, ACCEPTED), or (None, the COMMAND_ACK result; None if never acknowledged)."""
    target = (target_system, target_component)
    me = port.mav.srcSystem
    result = None
    for attempt in range(REQUEST_ATTEMPTS):
        if time.monotonic() >= deadline:
            break
        port.send(
            port.mav.command_long_encode(
                target_system, target_component, mavlink.MAV_CMD_REQUEST_MESSAGE,
                attempt, msg_id, 0, 0, 0, 0, 0, 0,
            )
        )  # fmt: skip
        wait_until = min(deadline, time.monotonic() + REQUEST_TIMEOUT_S)
        while (now := time.monotonic()) < wait_until:
            for msg in port.receive(wait_until - now):
                if message_source(msg) != target:
                    continue
                uri = general_metadata_uri(msg, msg_id)
                if uri is not None:
                    return uri, mavlink.MAV_RESULT_ACCEPTED
                if (
                    msg.get_type() == "COMMAND_ACK"
                    and msg.command == mavlink.MAV_CMD_REQUEST_MESSAGE
                    and getattr(msg, "target_system", 0) in (0, me)
                ):
                    result = msg.result
                    if result not in (mavlink.MAV_RESULT_ACCEPTED, mavlink.MAV_RESULT_IN_PROGRESS):
                        return None, result
                    wait_until = min(wait_until, time.monotonic() + ACCEPTED_GRACE_S)
    return None, result


def general_metadata_uri(msg: object, msg_id: int) -> str | None:
    """The general metadata uri of a received COMPONENT_METADATA (397) or
    COMPONENT_INFORMATION (395) message ``msg_id``; None for another message or a frame
    of the wrong length or CRC."""
    kind = msg.get_type()
    if kind == _MESSAGE_NAMES[msg_id]:  # a dialect that knows it
        return _c_string(getattr(msg, _URI_FIELDS[msg_id]))
    if kind != f"UNKNOWN_{msg_id}":
        return None
    layout, crc_extra, field = _URI_MESSAGES[msg_id]
    frame = bytes(msg.get_msgbuf())
    if len(frame) < _V2_HEADER_LEN + 2 or frame[0] != 0xFD:
        return None
    end = _V2_HEADER_LEN + frame[1]
    if frame[1] > layout.size or len(frame) < end + 2:
        return None
    if int.from_bytes(frame[7:10], "little") != msg_id:
        return None
    crc = x25crc(frame[1:end])
    crc.accumulate([crc_extra])
    if crc.crc != int.from_bytes(frame[end : end + 2], "little"):
        return None
    fields = layout.unpack(frame[_V2_HEADER_LEN:end].ljust(layout.size, b"\0"))
    return _c_string(fields[field]) or None


def parse_mftp_uri(uri: str, default_component: int) -> tuple[int, str]:
    """(component, path) of ``mftp://[;comp=N]path`` (QGC ``FTPManager::_parseURI``)."""
    match = _MFTP.fullmatch(uri)
    if match is None:
        raise MetadataError(f"{uri!r} is not on the vehicle (not an mftp:// uri)")
    component = int(match[1]) if match[1] else default_component
    if not 0 < component < 256:
        raise MetadataError(f"{uri!r}: bad component {component}")
    return component, match[2]


def events_entry(general: bytes, source: str) -> tuple[str, int | None]:
    """(uri, fileCrc or None) of the COMP_METADATA_TYPE_EVENTS entry of the general metadata."""
    try:
        doc = json.loads(general)
        entries = doc["metadataTypes"]
        if not isinstance(entries, list):
            raise TypeError("metadataTypes is not a list")
    except (ValueError, RecursionError, KeyError, TypeError) as e:
        raise MetadataError(f"{source}: not general metadata ({e})") from None
    for entry in entries:
        if isinstance(entry, dict) and entry.get("type") == COMP_METADATA_TYPE_EVENTS:
            uri = entry.get("uri")
            if not isinstance(uri, str) or not uri:
                raise MetadataError(f"{source}: the events entry has no uri")
            crc = entry.get("fileCrc")
            return uri, crc if isinstance(crc, int) and not isinstance(crc, bool) else None
    raise MetadataError(f"{source} lists no event metadata (COMP_METADATA_TYPE_EVENTS)")


def decompress(data: bytes, source: str, limit: int = MAX_JSON_BYTES) -> bytes:
    """``data`` xz-decompressed if it is xz (magic bytes or a ``.xz`` name), else as is."""
    if not (data.startswith(XZ_MAGIC) or source.endswith(".xz")):
        return data
    unxz = lzma.LZMADecompressor(format=lzma.FORMAT_XZ)
    try:
        out = unxz.decompress(data, max_length=limit)
    except lzma.LZMAError as e:
        raise MetadataError(f"{source}: not valid xz ({e})") from None
    if not unxz.eof:
        what = "truncated" if unxz.needs_input else f"larger than {limit} bytes decompressed"
        raise MetadataError(f"{source}: xz data {what}")
    return out


def mavlink_crc32(data: bytes) -> int:
    """MAVLink's CRC-32 (PX4 ``generate_component_general.py``: reflected 0xEDB88320,
    initial value 0, no final xor), the ``fileCrc`` of the general metadata."""
    return zlib.crc32(data, 0xFFFFFFFF) ^ 0xFFFFFFFF


def _c_string(raw: object) -> str:
    if isinstance(raw, bytes | bytearray):
        raw = bytes(raw).split(b"\0", 1)[0].decode("utf-8", errors="replace")
    return str(raw).split("\0", 1)[0]


def _result_name(result: int) -> str:
    entry = mavlink.enums["MAV_RESULT"].get(result)
    return entry.name if entry is not None else str(result)
