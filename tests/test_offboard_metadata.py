"""PX4 event metadata from the vehicle (mcopter_offboard/offboard/vehicle/metadata.py).

A scripted vehicle thread (:class:`MetaServer`: HEARTBEAT as PX4, MAV_CMD_REQUEST_MESSAGE
-> COMPONENT_METADATA / COMPONENT_INFORMATION as raw frames, a MAVLink FTP server with PX4's
reply rules) over real UDP and a real :class:`~mcopter_offboard.offboard.link.mav.Link`: a small
.xz file in several packets, lost packets and replies, NAKs, left-over sessions, re-bursts,
the time bounds; the set-up hook with it and with the flight tests' FakeVehicle. Then PX4
SIH itself (skipped, with the reason, without the firmware or root).
"""

from __future__ import annotations

import json
import lzma
import os
import random
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from test_offboard_flight import VEHICLE, mission
from test_offboard_support import FakeVehicle, PDController

from mcopter_offboard.offboard.link.mav import Link, mavlink, mavutil, parse_connection
from mcopter_offboard.offboard.mission.flight import Flight, FlyOptions
from mcopter_offboard.offboard.vehicle import metadata as md
from mcopter_offboard.offboard.vehicle.events import EventCatalog
from mcopter_offboard.offboard.vehicle.metadata import FtpClient, FtpError, LinkPort, MetadataError

ROOT = Path(__file__).resolve().parents[1]
PX4_DIR = ROOT.parent / "shared" / "firmware" / "px4-sih"
PX4_RUN = PX4_DIR / "run"
GENERAL_PATH = "etc/extras/component_general.json.xz"
EVENTS_PATH = "etc/extras/all_events.json.xz"
#: px4/check_rc_dl_no_dllink, "No connection to the ground control station"
NO_GCS_EVENT = 0x0167C97B


def _events_json(n: int = 24, seed: int = 3) -> bytes:
    """A small all_events.json (format 2) whose random descriptions keep its xz over 1 kB."""
    rng = random.Random(seed)
    events = {
        str(100 + i): {
            "name": f"event_{i}",
            "message": f"Event {i} with value {{1}}",
            "description": rng.randbytes(40).hex(),
            "arguments": [{"type": "uint8_t", "name": "value"}],
        }
        for i in range(n)
    }
    events[str(NO_GCS_EVENT & 0xFFFFFF)] = {
        "name": "check_rc_dl_no_dllink",
        "message": "No connection to the ground control station",
    }
    doc = {
        "version": 2,
        "components": {"1": {"namespace": "px4", "event_groups": {"default": {"events": events}}}},
    }
    return json.dumps(doc).encode()


EVENTS_XZ = lzma.compress(_events_json())


def _general(events_uri: str = f"mftp://{EVENTS_PATH}", crc: int | None = None) -> bytes:
    entry = {"type": 4, "uri": events_uri, "fileCrc": md.mavlink_crc32(EVENTS_XZ)}
    if crc is not None:
        entry["fileCrc"] = crc
    doc = {"version": 1, "metadataTypes": [{"type": 1, "uri": "mftp://p.json.xz"}, entry]}
    return lzma.compress(json.dumps(doc).encode())


def raw_frame(msg_id: int, payload: bytes, crc_extra: int, seq: int = 0) -> bytes:
    """A MAVLink 2 frame from system 1, component 1 (trailing zeros truncated)."""
    from pymavlink.generator.mavcrc import x25crc

    body = payload.rstrip(b"\0") or b"\0"
    head = bytes([0xFD, len(body), 0, 0, seq & 0xFF, 1, 1]) + msg_id.to_bytes(3, "little")
    crc = x25crc(head[1:] + body)
    crc.accumulate([crc_extra])
    return head + body + crc.crc.to_bytes(2, "little")


class MetaServer(threading.Thread):
    """A PX4-like vehicle on ``udpout:127.0.0.1:port`` serving component metadata over FTP.

    FTP follows PX4 ``mavlink_ftp.cpp``: reply seq = request seq + 1; replies of at most 4
    bytes kept and resent for a repeated sequence; one session; bursts stream to a NAK EOF
    (or ``burst_chunk`` packets, then burst_complete). Knobs drop packets and answers.
    """

    def __init__(self, port: int, files: dict[str, bytes] | None = None) -> None:
        super().__init__(daemon=True)
        self.conn = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{port}", source_system=1, source_component=1, dialect="ardupilotmega"
        )
        self.files = dict(files or {GENERAL_PATH: _general(), EVENTS_PATH: EVENTS_XZ})
        self.uri = f"mftp://{GENERAL_PATH}"
        self.answer_397 = True  # else DENIED
        self.answer_395 = True  # else DENIED
        self.ignore_commands = False
        self.silent_ftp = False
        #: drop these burst packets (by offset), each once
        self.drop_burst_offsets: set[int] = set()
        #: drop the first reply to a ReadFile at these offsets
        self.drop_read_offsets: set[int] = set()
        #: drop the first reply to these opcodes; never answer those
        self.drop_first_reply: set[int] = set()
        self.ignore_opcodes: set[int] = set()
        #: drop the NAK EOF ending the next burst
        self.drop_burst_eof = False
        self.burst_chunk: int | None = None
        self.session_path: str | None = None  # an open session (e.g. left over)
        self.requests: list[tuple[int, int, int]] = []  # (opcode, offset, seq)
        self._last_small: tuple[int, list[int]] | None = None
        self._halt = threading.Event()

    def stop(self) -> None:
        self._halt.set()
        self.join(timeout=2.0)
        self.conn.close()

    def run(self) -> None:
        last_hb = 0.0
        while not self._halt.is_set():
            if time.monotonic() - last_hb >= 0.1:
                last_hb = time.monotonic()
                self.conn.mav.heartbeat_send(
                    mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_PX4, 0, 0, 3
                )
            if not self.conn.select(0.01):
                continue
            while (m := self.conn.recv_msg()) is not None:
                if m.get_type() == "COMMAND_LONG" and not self.ignore_commands:
                    self._command(m)
                elif m.get_type() == "FILE_TRANSFER_PROTOCOL" and not self.silent_ftp:
                    self._ftp(bytes(m.payload), m.get_srcSystem())

    # -- MAV_CMD_REQUEST_MESSAGE ----------------------------------------------------------------
    def _command(self, m: object) -> None:
        if m.command != mavlink.MAV_CMD_REQUEST_MESSAGE:
            return
        msg_id, uri = int(m.param1), self.uri.encode()
        ok = False
        if msg_id == md.MSG_COMPONENT_METADATA and self.answer_397:
            payload = struct.pack("<II100s", 1000, 1234, uri)
            self.conn.write(raw_frame(msg_id, payload, 182))
            ok = True
        elif msg_id == md.MSG_COMPONENT_INFORMATION and self.answer_395:
            payload = struct.pack("<III100s100s", 1000, 1234, 0, uri, b"")
            self.conn.write(raw_frame(msg_id, payload, 0))
            ok = True
        result = mavlink.MAV_RESULT_ACCEPTED if ok else mavlink.MAV_RESULT_DENIED
        self.conn.mav.command_ack_send(m.command, result, 0, 0, m.get_srcSystem(), 191)

    # -- FTP --------------------------------------------------------------------------------------
    def _ftp(self, raw: bytes, client: int) -> None:
        seq, session, opcode, size, _, _, _, offset = md.HEADER.unpack_from(raw)
        data = raw[12 : 12 + size]
        self.requests.append((opcode, offset, seq))
        if opcode in self.ignore_opcodes:
            return
        if self._last_small is not None and (seq + 1) & 0xFFFF == self._last_small[0]:
            self._send(client, self._last_small[1])  # a repeated request: the kept reply
            return
        self._last_small = None
        if opcode == md.OP_BURST_READ_FILE and self.session_path is not None:
            self._burst(client, seq, offset)
            return
        ack, out = self._work(opcode, session, offset, data)
        reply_opcode = md.OP_ACK if ack else md.OP_NAK
        payload = md.HEADER.pack(
            (seq + 1) & 0xFFFF, 0, reply_opcode, len(out), opcode, 0, 0, offset
        )
        payload = list((payload + out).ljust(md.PAYLOAD_LEN, b"\0"))
        if len(out) <= 4:
            self._last_small = ((seq + 1) & 0xFFFF, payload)
        if opcode in self.drop_first_reply:
            self.drop_first_reply.discard(opcode)
            return
        if opcode == md.OP_READ_FILE and offset in self.drop_read_offsets:
            self.drop_read_offsets.discard(offset)
            return
        self._send(client, payload)

    def _work(self, opcode: int, session: int, offset: int, data: bytes) -> tuple[bool, bytes]:
        if opcode == md.OP_OPEN_FILE_RO:
            if self.session_path is not None:
                return False, bytes([md.ERR_NO_SESSIONS_AVAILABLE])
            path = data.split(b"\0")[0].decode()
            if path not in self.files:
                return False, bytes([10])  # FileNotFound
            self.session_path = path
            return True, len(self.files[path]).to_bytes(4, "little")
        if opcode == md.OP_RESET_SESSIONS:
            self.session_path = None
            return True, b""
        if opcode == md.OP_TERMINATE_SESSION:
            if self.session_path is None:
                return False, bytes([4])  # InvalidSession
            self.session_path = None
            return True, b""
        if opcode == md.OP_READ_FILE:
            if self.session_path is None:
                return False, bytes([4])  # InvalidSession
            content = self.files[self.session_path]
            if offset >= len(content):
                return False, bytes([md.ERR_EOF])
            return True, content[offset : offset + md.MAX_DATA]
        return False, bytes([7])  # UnknownCommand

    def _burst(self, client: int, seq: int, offset: int) -> None:
        content = self.files[self.session_path]
        sent = 0
        while True:
            seq = (seq + 1) & 0xFFFF
            if offset >= len(content):
                nak = md.HEADER.pack(seq, 0, md.OP_NAK, 1, md.OP_BURST_READ_FILE, 0, 0, offset)
                payload = list((nak + bytes([md.ERR_EOF])).ljust(md.PAYLOAD_LEN, b"\0"))
                self._last_small = (seq, payload)  # PX4 keeps it as its last short reply
                if self.drop_burst_eof:
                    self.drop_burst_eof = False
                else:
                    self._send(client, payload)
                return
            chunk = content[offset : offset + md.MAX_DATA]
            sent += 1
            complete = self.burst_chunk is not None and sent >= self.burst_chunk
            head = md.HEADER.pack(seq, 0, md.OP_ACK, len(chunk), 15, int(complete), 0, offset)
            if offset in self.drop_burst_offsets:
                self.drop_burst_offsets.discard(offset)
            else:
                self._send(client, list((head + chunk).ljust(md.PAYLOAD_LEN, b"\0")))
            offset += len(chunk)
            if complete:
                return

    def _send(self, client: int, payload: list[int]) -> None:
        self.conn.mav.file_transfer_protocol_send(0, client, 0, payload)


@pytest.fixture
def rig():
    """(server, port over a real Link): the server's HEARTBEAT already heard."""
    link = Link(parse_connection("udpin:127.0.0.1:0"))
    server = MetaServer(link.local_address[1])
    server.start()
    deadline = time.monotonic() + 3.0
    heard = False
    while not heard and time.monotonic() < deadline:
        link.wait(0.05)
        heard = any(m.get_type() == "HEARTBEAT" for _, m in link.recv())
    assert heard and link.pin_peer(1, 1)
    yield server, LinkPort(link)
    server.stop()
    link.close()


def _ops(server: MetaServer, opcode: int) -> list[int]:
    return [off for op, off, _ in server.requests if op == opcode]


# -- the FTP client -------------------------------------------------------------------------------
def test_reads_a_small_xz_file_in_several_burst_packets(rig) -> None:
    server, port = rig
    ftp = FtpClient(port, 1, 1)
    data = ftp.read_file(EVENTS_PATH, time.monotonic() + 2.0)
    assert data == EVENTS_XZ and len(EVENTS_XZ) > 4 * md.MAX_DATA  # several packets
    assert ftp.stats.burst_packets == -(-len(EVENTS_XZ) // md.MAX_DATA) and ftp.stats.retries == 0
    assert _ops(server, md.OP_READ_FILE) == []  # all of it in one burst
    assert [op for op, _, _ in server.requests][-1] == md.OP_TERMINATE_SESSION
    assert server.session_path is None


def test_lost_burst_packets_and_a_lost_read_reply_are_read_again(rig) -> None:
    server, port = rig
    holes = {2 * md.MAX_DATA, 4 * md.MAX_DATA}
    server.drop_burst_offsets = set(holes)
    server.drop_read_offsets = {2 * md.MAX_DATA}  # and the first ReadFile of the first hole
    ftp = FtpClient(port, 1, 1, reply_timeout_s=0.1)
    assert ftp.read_file(EVENTS_PATH, time.monotonic() + 2.0) == EVENTS_XZ
    assert sorted(_ops(server, md.OP_READ_FILE)) == sorted([*holes, 2 * md.MAX_DATA])
    assert ftp.stats.retries == 1


def test_a_burst_complete_is_followed_by_the_next_burst(rig) -> None:
    server, port = rig
    server.burst_chunk = 2  # like PX4's 35 kB bursts, much shorter
    ftp = FtpClient(port, 1, 1, reply_timeout_s=0.1)
    assert ftp.read_file(EVENTS_PATH, time.monotonic() + 2.0) == EVENTS_XZ
    packets = -(-len(EVENTS_XZ) // md.MAX_DATA)
    want = list(range(0, len(EVENTS_XZ), 2 * md.MAX_DATA))
    assert _ops(server, md.OP_BURST_READ_FILE) == want and ftp.stats.burst_packets == packets


def test_a_lost_tail_and_end_of_file_are_burst_again(rig) -> None:
    server, port = rig
    last = (len(EVENTS_XZ) - 1) // md.MAX_DATA * md.MAX_DATA
    server.drop_burst_offsets, server.drop_burst_eof = {last}, True
    ftp = FtpClient(port, 1, 1, reply_timeout_s=0.1)
    assert ftp.read_file(EVENTS_PATH, time.monotonic() + 2.0) == EVENTS_XZ
    assert _ops(server, md.OP_BURST_READ_FILE) == [0, last]
    assert server.session_path is None


def test_a_lost_open_reply_is_resent_from_the_kept_reply(rig) -> None:
    server, port = rig
    server.drop_first_reply = {md.OP_OPEN_FILE_RO}
    ftp = FtpClient(port, 1, 1, reply_timeout_s=0.1)
    assert ftp.read_file(EVENTS_PATH, time.monotonic() + 2.0) == EVENTS_XZ
    opens = [seq for op, _, seq in server.requests if op == md.OP_OPEN_FILE_RO]
    assert len(opens) == 2 and opens[0] == opens[1]  # the retry repeats the sequence
    assert ftp.stats.retries == 1


def test_a_left_over_session_is_reset_then_opened(rig) -> None:
    server, port = rig
    server.session_path = GENERAL_PATH  # an earlier client died mid-transfer
    ftp = FtpClient(port, 1, 1)
    assert ftp.read_file(EVENTS_PATH, time.monotonic() + 2.0) == EVENTS_XZ
    ops = [op for op, _, _ in server.requests]
    assert ops[:3] == [md.OP_OPEN_FILE_RO, md.OP_RESET_SESSIONS, md.OP_OPEN_FILE_RO]


def test_a_nak_names_the_error_and_a_server_without_bursts_is_read_packet_by_packet(rig) -> None:
    server, port = rig
    ftp = FtpClient(port, 1, 1, reply_timeout_s=0.1)
    with pytest.raises(FtpError, match=r"etc/nothing: cannot open: FileNotFound"):
        ftp.read_file("etc/nothing", time.monotonic() + 1.0)
    server.ignore_opcodes = {md.OP_BURST_READ_FILE}  # unanswered: ReadFile after two tries
    assert ftp.read_file(EVENTS_PATH, time.monotonic() + 3.0) == EVENTS_XZ
    assert len(_ops(server, md.OP_BURST_READ_FILE)) == 2
    assert len(_ops(server, md.OP_READ_FILE)) == -(-len(EVENTS_XZ) // md.MAX_DATA)


def test_a_silent_ftp_server_fails_within_the_deadline(rig) -> None:
    server, port = rig
    server.silent_ftp = True
    ftp = FtpClient(port, 1, 1, reply_timeout_s=0.2)
    t0 = time.monotonic()
    with pytest.raises(FtpError, match="no reply to OpenFileRO"):
        ftp.read_file(EVENTS_PATH, t0 + 0.5)
    assert time.monotonic() - t0 < 0.5 + 0.15
    with pytest.raises(FtpError, match="after 5 sends"):  # attempts bound it too
        ftp.read_file(EVENTS_PATH, time.monotonic() + 30.0)


def test_a_file_stalled_mid_transfer_fails_within_the_deadline(rig) -> None:
    server, port = rig
    server.drop_burst_offsets = {3 * md.MAX_DATA}  # a hole, and its ReadFile never answered
    server.ignore_opcodes = {md.OP_READ_FILE}
    ftp = FtpClient(port, 1, 1, reply_timeout_s=0.1)
    t0 = time.monotonic()
    with pytest.raises(FtpError, match=r"no reply to ReadFile|timed out"):
        ftp.read_file(EVENTS_PATH, t0 + 0.8)
    assert time.monotonic() - t0 < 0.8 + md.TERMINATE_GRACE_S + 1.0  # 1 s: a loaded machine
    assert server.session_path is None  # terminated all the same


# -- the whole fetch -------------------------------------------------------------------------------
def test_fetch_builds_the_catalog_from_the_vehicle(rig) -> None:
    server, port = rig
    got = md.fetch_event_catalog(port, 1, 1)
    assert len(got.catalog) == 25 and got.uri == f"mftp://{EVENTS_PATH}"
    no_gcs = "[px4/check_rc_dl_no_dllink] No connection to the ground control station"
    assert got.catalog.describe(NO_GCS_EVENT, b"") == no_gcs
    assert got.catalog.describe((1 << 24) | 103, b"\x07") == "[px4/event_3] Event 3 with value 7"
    assert got.ftp_bytes == len(EVENTS_XZ) + len(server.files[GENERAL_PATH])
    assert got.elapsed_s < md.FETCH_TIMEOUT_S  # bounded (how fast: the machine's load)


def test_fetch_falls_back_to_component_information(rig) -> None:
    server, port = rig
    server.answer_397 = False
    assert len(md.fetch_event_catalog(port, 1, 1).catalog) == 25
    server.answer_395 = False
    with pytest.raises(MetadataError, match=r"COMPONENT_METADATA refused \(MAV_RESULT_DENIED\), "
                       r"COMPONENT_INFORMATION refused"):  # fmt: skip
        md.fetch_event_catalog(port, 1, 1)


def test_fetch_refuses_a_bad_crc_an_http_uri_and_bad_xz(rig) -> None:
    server, port = rig
    server.files[GENERAL_PATH] = _general(crc=12345)
    with pytest.raises(MetadataError, match=r"CRC \d+ differs from the listed 12345"):
        md.fetch_event_catalog(port, 1, 1)
    server.files[GENERAL_PATH] = _general(events_uri="https://example.com/all_events.json.xz")
    with pytest.raises(MetadataError, match="not on the vehicle"):
        md.fetch_event_catalog(port, 1, 1)
    server.files[GENERAL_PATH] = _general()
    server.files[EVENTS_PATH] = EVENTS_XZ[:-40]
    with pytest.raises(MetadataError, match="CRC"):
        md.fetch_event_catalog(port, 1, 1)
    server.files[GENERAL_PATH] = lzma.compress(json.dumps({"metadataTypes": []}).encode())
    with pytest.raises(MetadataError, match="lists no event metadata"):
        md.fetch_event_catalog(port, 1, 1)


def test_fetch_is_bounded_when_the_vehicle_is_silent(rig) -> None:
    server, port = rig
    server.ignore_commands = True
    t0 = time.monotonic()
    with pytest.raises(MetadataError, match="no answer to MAV_CMD_REQUEST_MESSAGE"):
        md.fetch_event_catalog(port, 1, 1)
    assert time.monotonic() - t0 < md.REQUEST_ATTEMPTS * md.REQUEST_TIMEOUT_S + 0.2
    server.ignore_commands, server.silent_ftp = False, True
    t0 = time.monotonic()
    with pytest.raises(MetadataError, match="no reply to OpenFileRO"):
        md.fetch_event_catalog(port, 1, 1, timeout_s=1.0)
    assert time.monotonic() - t0 < 1.0 + 0.15


def _px4_crc32(data: bytes) -> int:
    """PX4 generate_component_general.py: its table and crc_update, from 0."""
    table = []
    for i in range(256):
        k = i
        for _ in range(8):
            k = (k ^ 0x1DB710640) >> 1 if k & 1 else k >> 1
        table.append(k)
    crc = 0
    for b in data:
        crc = (crc >> 8) ^ table[(crc & 0xFF) ^ b]
    return crc


# -- pieces ---------------------------------------------------------------------------------------
def test_uris_decompression_and_the_catalog_from_json() -> None:
    assert md.parse_mftp_uri("mftp://etc/extras/a.json.xz", 1) == (1, "etc/extras/a.json.xz")
    assert md.parse_mftp_uri("mftp://[;comp=100]fs/x.json", 1) == (100, "fs/x.json")
    for bad in ("https://x/y.json", "mftp://", "mftp://[;comp=0]x"):
        with pytest.raises(MetadataError):
            md.parse_mftp_uri(bad, 1)
    assert md.decompress(EVENTS_XZ, "a.json.xz") == _events_json()
    assert md.decompress(b"{}", "a.json") == b"{}"
    with pytest.raises(MetadataError, match="truncated"):
        md.decompress(EVENTS_XZ[:200], "a.json.xz")
    with pytest.raises(MetadataError, match="larger than 100 bytes"):
        md.decompress(EVENTS_XZ, "a.json.xz", limit=100)
    with pytest.raises(MetadataError, match="not valid xz"):
        md.decompress(b"not xz at all " * 8, "a.json.xz")
    assert md.mavlink_crc32(EVENTS_XZ) == _px4_crc32(EVENTS_XZ)
    assert len(EventCatalog.from_json(_events_json(), "test")) == 25
    assert len(EventCatalog.from_json(_events_json().decode(), "test")) == 25
    with pytest.raises(ValueError, match="PX4 event metadata src: invalid JSON at line 1"):
        EventCatalog.from_json(b"{", "src")
    with pytest.raises(ValueError, match="PX4 event metadata src: not UTF-8"):
        EventCatalog.from_json(b"\xff\xfe", "src")
    with pytest.raises(ValueError, match="format version"):
        EventCatalog.from_json('{"version": 1, "components": {}}', "src")


def test_uri_frames_with_a_bad_crc_are_ignored() -> None:
    mav = mavlink.MAVLink(None)
    good = raw_frame(397, struct.pack("<II100s", 1, 2, b"mftp://x.json"), 182)
    bad = good[:-1] + bytes([good[-1] ^ 1])
    for frame, want in ((good, "mftp://x.json"), (bad, None)):
        msg = mav.parse_char(frame)
        assert msg.get_type() == "UNKNOWN_397" and md.general_metadata_uri(msg, 397) == want


# -- the set-up hook -------------------------------------------------------------------------------
def _flight(link: Link, echo: list[str], **options: object) -> Flight:
    opts = FlyOptions(echo=echo.append, install_signal_handlers=False, **options)
    return Flight(link, VEHICLE, mission(), PDController(), opts)


def test_setup_fetches_the_catalog_of_a_px4_vehicle() -> None:
    link = Link(parse_connection("udpin:127.0.0.1:0"))
    server = MetaServer(link.local_address[1])
    server.start()
    try:
        echo: list[str] = []
        flight = _flight(link, echo)
        flight.handshake.connect()
        assert len(flight.view.events) == 25
        assert echo[-1] == f"PX4 event metadata: 25 events from the vehicle (mftp://{EVENTS_PATH})"
        given = EventCatalog.from_json(_events_json(3), "given")  # --px4-events: not fetched
        server.requests.clear()
        flight = _flight(link, echo, events=given)
        flight.handshake.connect()
        assert flight.view.events is given and server.requests == []
    finally:
        server.stop()
        link.close()


def test_setup_goes_on_with_one_line_when_the_vehicle_has_no_metadata() -> None:
    link = Link(parse_connection("udpin:127.0.0.1:0"))
    fake = FakeVehicle(link.local_address[1])  # accepts REQUEST_MESSAGE, sends AUTOPILOT_VERSION
    fake.start()
    try:
        echo: list[str] = []
        flight = _flight(link, echo)
        t0 = time.monotonic()
        flight.handshake.connect()
        assert time.monotonic() - t0 < 1.0
        assert echo[-1] == (
            "PX4 event metadata not available (COMPONENT_METADATA requested and accepted, but "
            "not sent): refusal reasons will show as event ids"
        )
        assert len(flight.view.events) == 0
    finally:
        fake.stop()
        link.close()


# -- PX4 SIH ---------------------------------------------------------------------------------------
def _px4_skip_reason() -> str | None:
    if not PX4_RUN.exists():
        return f"{PX4_RUN} absent: no PX4 SIH on this machine"
    if os.geteuid() != 0:
        return "the PX4 SIH launcher needs root for its network namespace"
    return None


PROBE = """
import json, sys, time
from mcopter_offboard.offboard.vehicle.autopilot import is_vehicle_heartbeat
from mcopter_offboard.offboard.link.mav import Link, parse_connection
from mcopter_offboard.offboard.vehicle.metadata import LinkPort, fetch_event_catalog
link = Link(parse_connection("udpin:127.0.0.1:14540"))
deadline, target = time.monotonic() + 10.0, None
while target is None and time.monotonic() < deadline:
    link.wait(0.05)
    for _, m in link.recv():
        if target is None and is_vehicle_heartbeat(m):
            target = (m.get_srcSystem(), m.get_srcComponent())
link.pin_peer(*target)
got = fetch_event_catalog(LinkPort(link), *target)
print(json.dumps({"events": len(got.catalog), "uri": got.uri, "elapsed_s": got.elapsed_s,
                  "ftp_bytes": got.ftp_bytes, "retries": got.ftp_retries,
                  "no_gcs": got.catalog.describe(int(sys.argv[1]), b"")}))
"""


@pytest.mark.skipif(_px4_skip_reason() is not None, reason=str(_px4_skip_reason()))
def test_px4_sih_serves_its_event_metadata(tmp_path: Path) -> None:
    cmd = [str(PX4_RUN), "--workdir", str(tmp_path / "px4"), "--quiet", "--"]
    cmd += [sys.executable, "-c", PROBE, str(NO_GCS_EVENT)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=90, cwd=ROOT)
    assert done.returncode == 0, done.stderr[-2000:]
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert report["events"] > 300, report
    assert report["uri"] == f"mftp://{EVENTS_PATH}"
    assert report["no_gcs"].endswith("] No connection to the ground control station")
    assert report["elapsed_s"] < md.FETCH_TIMEOUT_S
    served = (PX4_DIR / EVENTS_PATH).read_bytes()
    assert report["ftp_bytes"] >= len(served)
