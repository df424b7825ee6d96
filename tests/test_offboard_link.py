"""The link layer: connection strings, MAVLink 2, signing, non-blocking receive, .tlog."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from test_offboard_support import FakeVehicle

from mcopter_offboard.offboard.errors import ConnectionStringError, LinkError
from mcopter_offboard.offboard.link.mav import (
    Link,
    is_signed_frame,
    load_signing_key,
    mavlink,
    mavutil,
    parse_connection,
)
from mcopter_offboard.offboard.link.tlog import TlogWriter
from mcopter_offboard.offboard.mission.session import open_link

KEY = bytes(range(32))


@pytest.mark.parametrize(
    ("text", "kind", "url"),
    [
        ("udpin:127.0.0.1:14540", "udpin", "udpin:127.0.0.1:14540"),
        ("udp:0.0.0.0:14550", "udpin", "udpin:0.0.0.0:14550"),
        ("udpout:localhost:14580", "udpout", "udpout:localhost:14580"),
        ("tcp:127.0.0.1:5760", "tcp", "tcp:127.0.0.1:5760"),
        ("tcpin:0.0.0.0:5760", "tcpin", "tcpin:0.0.0.0:5760"),
        ("/dev/ttyUSB0,921600", "serial", "/dev/ttyUSB0"),
        ("serial:/dev/ttyACM0:57600", "serial", "/dev/ttyACM0"),
    ],
)
def test_connection_strings_accepted(text: str, kind: str, url: str) -> None:
    spec = parse_connection(text)
    assert spec.kind == kind and spec.url == url
    if kind == "serial":
        assert spec.baud == (921600 if "921600" in text else 57600)


@pytest.mark.parametrize(
    "text", ["udpin:14540", "udp:127.0.0.1:99999", "tcp:host", "foo", "udpout:1.2.3.4:0", ""]
)
def test_bad_connection_strings_are_named(text: str) -> None:
    with pytest.raises(ConnectionStringError, match="bad connection string"):
        parse_connection(text)


def test_mavlink_2_is_in_use() -> None:
    assert mavlink.WIRE_PROTOCOL_VERSION == "2.0" and os.environ["MAVLINK20"] == "1"


def test_signing_key_sources(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    hex_file = tmp_path / "key.hex"
    hex_file.write_text(KEY.hex() + "\n")
    assert load_signing_key(key_file=str(hex_file)) == KEY
    raw = tmp_path / "key.bin"
    raw.write_bytes(KEY)
    assert load_signing_key(key_file=str(raw)) == KEY
    monkeypatch.setenv("MCOPTER_KEY", "correct horse battery staple")
    assert (
        load_signing_key(key_env="MCOPTER_KEY")
        == hashlib.sha256(b"correct horse battery staple").digest()
    )
    assert load_signing_key() is None
    with pytest.raises(LinkError, match="unset"):
        load_signing_key(key_env="MCOPTER_NO_SUCH_VARIABLE")
    with pytest.raises(LinkError, match="signing key file"):
        load_signing_key(key_file=str(tmp_path / "missing"))


def _pump_until(link: Link, fake: FakeVehicle, predicate, timeout_s: float = 3.0) -> list:
    got: list = []
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and not predicate(got):
        link.send(link.mav.heartbeat_encode(18, 8, 0, 0, 4))
        link.wait(0.05)
        got.extend(m for _, m in link.recv())
    return got


def test_signed_link_both_ways(tmp_path: Path) -> None:
    link = open_link("udpin:127.0.0.1:0", signing_key=KEY, log_dir=tmp_path)
    fake = FakeVehicle(link.local_address[1], signing_key=KEY)
    fake.start()
    try:
        got = _pump_until(link, fake, lambda g: any(m.get_type() == "HEARTBEAT" for m in g))
        assert any(m.get_type() == "HEARTBEAT" and m.get_signed() for m in got)
        deadline = time.monotonic() + 2.0
        while fake.rec.signed_frames == 0 and time.monotonic() < deadline:
            link.send(link.mav.heartbeat_encode(18, 8, 0, 0, 4))
            time.sleep(0.05)
        assert fake.rec.signed_frames > 0 and fake.rec.unsigned_frames == 0
    finally:
        fake.stop()
        link.close()
    frames = _tlog_frames(tmp_path / "mavlink.tlog")
    assert frames and all(is_signed_frame(f) for f in frames)


def test_unsigned_vehicle_is_rejected_when_signing() -> None:
    link = open_link("udpin:127.0.0.1:0", signing_key=KEY, log_dir=None)
    fake = FakeVehicle(link.local_address[1])  # does not sign
    fake.start()
    try:
        deadline = time.monotonic() + 1.5
        accepted = []
        while time.monotonic() < deadline and link.stats.rejected_signatures < 3:
            link.send(link.mav.heartbeat_encode(18, 8, 0, 0, 4))
            link.wait(0.05)
            accepted.extend(link.recv())
        assert link.stats.rejected_signatures >= 3
        assert accepted == []
    finally:
        fake.stop()
        link.close()


def test_recv_never_blocks() -> None:
    link = open_link("udpin:127.0.0.1:0", signing_key=None, log_dir=None)
    try:
        t0 = time.perf_counter()
        for _ in range(100):
            assert link.recv() == []
        assert time.perf_counter() - t0 < 0.5  # 100 empty drains, no waiting
        t0 = time.perf_counter()
        assert link.wait(0.02) is False
        assert 0.015 < time.perf_counter() - t0 < 0.5
    finally:
        link.close()


def test_tlog_is_readable_by_mavlogdump(tmp_path: Path) -> None:
    link = open_link("udpin:127.0.0.1:0", signing_key=None, log_dir=tmp_path)
    fake = FakeVehicle(link.local_address[1])
    fake.start()
    try:
        _pump_until(link, fake, lambda g: sum(m.get_type() == "HEARTBEAT" for m in g) >= 3)
    finally:
        fake.stop()
        link.close()
    tlog = tmp_path / "mavlink.tlog"
    dump = Path(sys.executable).with_name("mavlogdump.py")
    out = subprocess.run(
        [sys.executable, str(dump), "--types", "HEARTBEAT", str(tlog)],
        capture_output=True, text=True, timeout=60, check=True,
    ).stdout  # fmt: skip
    ours = out.count("type : 18, autopilot : 8")  # our companion heartbeat
    theirs = out.count("type : 2, autopilot : 12")  # the vehicle's
    assert ours >= 3 and theirs >= 3
    reader = mavutil.mavlink_connection(str(tlog))
    stamps = []
    while (m := reader.recv_match()) is not None:
        stamps.append(m._timestamp)
    assert len(stamps) >= 6 and stamps == sorted(stamps)
    assert abs(stamps[-1] - time.time()) < 120


def test_tlog_record_format(tmp_path: Path) -> None:
    w = TlogWriter(tmp_path / "x.tlog")
    w.write(b"\xfd\x01", t_unix_s=1_700_000_000.123456)
    w.close()
    data = (tmp_path / "x.tlog").read_bytes()
    assert int.from_bytes(data[:8], "big") == 1_700_000_000_123_456 & ~3 and data[8:] == b"\xfd\x01"


def test_unopenable_links_are_clear_errors() -> None:
    with pytest.raises(LinkError, match=r"cannot open tcp:127\.0\.0\.1:1"):
        open_link("tcp:127.0.0.1:1", signing_key=None, log_dir=None)
    with pytest.raises(LinkError, match=r"cannot open udpin:203\.0\.113\.7"):
        open_link("udpin:203.0.113.7:14540", signing_key=None, log_dir=None)
    with pytest.raises(LinkError, match=r"pyserial|cannot open /dev/ttyNOPE"):
        open_link("/dev/ttyNOPE,57600", signing_key=None, log_dir=None)


def _tlog_frames(path: Path) -> list[bytes]:
    """The raw frames of a .tlog (8-byte stamp, then a MAVLink 2 frame each)."""
    data = path.read_bytes()
    out, i = [], 0
    while i + 10 < len(data):
        start = i + 8
        length = data[start + 1]
        signed = data[start + 2] & 1
        end = start + 10 + length + 2 + (13 if signed else 0)
        out.append(data[start:end])
        i = end
    return out


def test_arrival_time_is_the_kernel_receive_time() -> None:
    """A datagram that waited 80 ms in the socket is stamped when it arrived, not when read."""
    link = open_link("udpin:127.0.0.1:0", signing_key=None, log_dir=None)
    peer = mavutil.mavlink_connection(f"udpout:127.0.0.1:{link.local_address[1]}", source_system=1)
    try:
        assert link.kernel_timestamps
        # Linux turns receive timestamping on through deferred work (netstamp static key):
        # a datagram arriving in the first moments after setsockopt is stamped when read.
        peer.mav.heartbeat_send(2, 12, 0, 0, 3)
        time.sleep(0.05)
        assert len(link.recv()) == 1
        sent = time.monotonic()
        peer.mav.heartbeat_send(2, 12, 0, 0, 3)
        sent_after = time.monotonic()  # a preempted send widens the window, not the test
        time.sleep(0.08)
        got = link.recv()
        picked = time.monotonic()
        assert len(got) == 1
        rx, msg = got[0]
        assert msg.get_type() == "HEARTBEAT"
        assert sent - 0.005 < rx < sent_after + 0.02  # arrival, within scheduling noise
        assert picked - rx > 0.07
    finally:
        peer.close()
        link.close()
