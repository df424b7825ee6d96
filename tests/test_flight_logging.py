"""Logging never takes the flight down; the controller log survives SIGKILL; plot reads
what a crash or a full disk leaves (issue 10, items 1, 8, 9 plot part).

- a full disk (a simulated one: every log file opened through ``tlog.open_log_file``, writes
  past the capacity raise ENOSPC after writing what fits), a failing tlog file injected into
  TlogWriter, the log directory removed mid-flight: the flight against the scripted vehicle
  lands, exit 0, disarmed, one warning line, the failures counted;
- ``flight.chunks``: rows appended every 0.5 s, readable up to the last complete chunk
  whatever the truncation or corruption; SIGKILL of a real ``fly`` against ``mcopter-sim``
  leaves a log ``plot`` draws;
- ``plot`` on an empty, truncated, corrupt log and an ``--out`` naming a file: one line,
  exit 2.
"""

from __future__ import annotations

import errno
import io
import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from test_offboard_flight import Rig, mission, traj_time
from test_offboard_support import free_udp_port

from mcopter_offboard.cli import main as cli_main
from mcopter_offboard.offboard import errors
from mcopter_offboard.offboard.link import tlog
from mcopter_offboard.offboard.link.mav import mavlink, mavutil
from mcopter_offboard.offboard.link.tlog import LogHealth, TlogWriter
from mcopter_offboard.offboard.log import flightlog
from mcopter_offboard.offboard.log.flightlog import (
    ChunkSpool,
    FlightRecorder,
    LogReadError,
    encode_chunk,
    load_log,
    read_chunks,
)
from mcopter_offboard.offboard.phase import Phase

ROOT = Path(__file__).resolve().parents[1]
EXE = str(Path(sys.executable).with_name("mcopter-offboard"))
ENOSPC = errno.ENOSPC


# -- a small disk ---------------------------------------------------------------------------------
class _DiskFile(io.RawIOBase):
    """A real file whose writes stop at the disk's capacity: what fits, then ENOSPC."""

    def __init__(self, disk: SmallDisk, path: Path, mode: str) -> None:
        self.disk = disk
        self._f = open(path, mode, buffering=0)  # noqa: SIM115

    def writable(self) -> bool:
        return True

    def seekable(self) -> bool:
        return True

    def seek(self, pos, whence=0):
        return self._f.seek(pos, whence)

    def tell(self):
        return self._f.tell()

    def write(self, b) -> int:
        data = bytes(b)
        if self.disk.free <= 0:
            self.disk.refused += 1
            raise OSError(ENOSPC, "No space left on device")
        n = min(len(data), self.disk.free)
        self._f.write(data[:n])
        self.disk.free -= n
        return n

    def close(self) -> None:
        self._f.close()
        super().close()


class SmallDisk:
    """Every log file opened through it shares ``free`` bytes."""

    def __init__(self, free: int) -> None:
        self.free = free
        self.refused = 0

    def open(self, path: str | Path, mode: str = "wb") -> io.BufferedWriter:
        return io.BufferedWriter(_DiskFile(self, Path(path), mode))


class FailingFile(io.RawIOBase):
    """An unbuffered in-memory file whose write raises ENOSPC once ``limit`` bytes are in."""

    def __init__(self, limit: int) -> None:
        self.limit = limit
        self.data = bytearray()

    def writable(self) -> bool:
        return True

    def write(self, b) -> int:
        if len(self.data) + len(b) > self.limit:
            raise OSError(ENOSPC, "No space left on device")
        self.data += bytes(b)
        return len(b)


def _frame(i: int) -> bytes:
    return bytes([0xFD]) + bytes([i % 256]) * 19  # 20 bytes, content irrelevant


# -- TlogWriter ----------------------------------------------------------------------------------
def test_tlog_write_failure_is_one_warning_and_a_count(tmp_path: Path) -> None:
    said: list[str] = []
    health = LogHealth(echo=said.append)
    file = FailingFile(limit=10 * 28)  # 10 records of 8 + 20 bytes
    w = TlogWriter(tmp_path / "mavlink.tlog", file=file, health=health)
    for i in range(100):
        w.write(_frame(i), t_unix_s=1.0e9 + i)
    w.flush()
    w.close()
    w.close()
    assert len(file.data) == 280 and w.failed
    assert health.lost == {"mavlink.tlog": 90}  # the 11th failed, 89 dropped after it
    assert health.errors == {"mavlink.tlog": "No space left on device"}
    assert len(said) == 1 and "cannot write mavlink.tlog (No space left on device)" in said[0]
    assert health.meta()["log_write_failures"] == 90
    assert health.summary().startswith("log: 90 write failures (mavlink.tlog: No space left")


def test_tlog_failing_at_close_is_counted_not_raised(tmp_path: Path) -> None:
    disk = SmallDisk(free=100)
    health = LogHealth(echo=lambda _t: None)
    w = TlogWriter(tmp_path / "t.tlog", file=disk.open(tmp_path / "t.tlog"), health=health)
    for i in range(5):  # 140 bytes, all in the 8 KiB buffer
        w.write(_frame(i), t_unix_s=1.0e9)
    w.close()  # the flush at close hits the full disk
    assert health.lost == {"t.tlog": 1} and (tmp_path / "t.tlog").stat().st_size == 100


def test_tlog_reaches_the_kernel_every_half_second(tmp_path: Path) -> None:
    path = tmp_path / "mavlink.tlog"
    w = TlogWriter(path)
    w.write(_frame(1), t_unix_s=1.0e9)
    assert path.stat().st_size == 0  # buffered
    w.flush_if_due(time.monotonic() + 0.25)
    assert path.stat().st_size == 0
    w.flush_if_due(time.monotonic() + tlog.FLUSH_INTERVAL_S)
    assert path.stat().st_size == 28
    w.close()


# -- flight.chunks -------------------------------------------------------------------------------
def _spooled(tmp_path: Path, n: int = 10, max_rows: int = 3) -> tuple[FlightRecorder, Path]:
    rec = FlightRecorder(capacity=4)  # grows twice on the way
    path = tmp_path / "flight.chunks"
    rec.spool_to(ChunkSpool(path, LogHealth(), interval_s=1e9, max_rows=max_rows))
    for k in range(n):
        row: dict = {"t_mono_s": float(k), "p_enu": np.array([k, 2.0 * k, 3.0])}
        if k >= 5:
            row["ref_p_enu"] = np.full(3, -k)  # a column that appears at take-off
        rec.add(row)
    return rec, path


def test_chunks_hold_the_rows_up_to_the_last_chunk(tmp_path: Path) -> None:
    rec, path = _spooled(tmp_path)
    cols, info = read_chunks(path)
    assert info == {"chunks": 3, "rows": 9, "dropped_bytes": 0, "stopped": ""}
    full = rec.arrays()
    for name in full:
        np.testing.assert_array_equal(cols[name], full[name][:9])
    assert np.isnan(cols["ref_p_enu"][:5]).all() and cols["ref_p_enu"][8, 0] == -8.0
    rec.close_spool()  # the last row goes out at close
    cols, info = read_chunks(path)
    assert info["rows"] == 10 and info["chunks"] == 4
    np.testing.assert_array_equal(cols["p_enu"], full["p_enu"])


def test_chunks_truncated_anywhere_or_corrupt_read_to_the_last_good_chunk(
    tmp_path: Path,
) -> None:
    rec, path = _spooled(tmp_path)
    rec.close_spool()
    data = path.read_bytes()
    bounds = [8]  # the end of the magic, then of each chunk
    for _ in range(4):
        _tag, hlen, plen, _crc = flightlog._CHUNK_HEAD.unpack_from(data, bounds[-1])
        bounds.append(bounds[-1] + flightlog._CHUNK_HEAD.size + hlen + plen)
    assert bounds[-1] == len(data)
    rows_at = [0, 3, 6, 9, 10]
    cut = tmp_path / "cut.chunks"
    for size in range(8, len(data) + 1):
        cut.write_bytes(data[:size])
        cols, info = read_chunks(cut)
        k = max(i for i, b in enumerate(bounds) if b <= size)
        assert (info["chunks"], info["rows"]) == (k, rows_at[k]), size
        assert info["dropped_bytes"] == size - bounds[k]
        if k:
            assert cols["t_mono_s"].tolist() == [float(i) for i in range(rows_at[k])]
    bad = bytearray(data)
    bad[bounds[2] + 40] ^= 0xFF  # a flipped byte in the third chunk
    cut.write_bytes(bytes(bad))
    _cols, info = read_chunks(cut)
    assert (info["chunks"], info["rows"], info["stopped"]) == (2, 6, "corrupt chunk (CRC)")
    cut.write_bytes(b"")
    with pytest.raises(LogReadError, match="empty"):
        read_chunks(cut)


def test_a_spool_on_a_full_disk_stops_and_counts(tmp_path: Path) -> None:
    said: list[str] = []
    health = LogHealth(echo=said.append)
    rec = FlightRecorder()
    disk = SmallDisk(free=600)  # 8 bytes of magic are not on it
    spool = ChunkSpool(tmp_path / "flight.chunks", health, interval_s=1e9, max_rows=2)
    spool._file = disk.open(tmp_path / "flight.chunks", "ab")  # after the magic
    rec.spool_to(spool)
    for k in range(20):
        rec.add({"t_mono_s": float(k), "p_enu": np.zeros(3)})  # never raises
    assert len(rec) == 20 and rec.arrays()["t_mono_s"][-1] == 19.0
    assert len(said) == 1 and "flight.chunks (No space left on device)" in said[0]
    # 10 chunks of 2 rows, 126 + 129 + 131 + 131 ... bytes: 4 fit in 600, the 5th fails
    # half-written, 5 dropped after it
    assert health.lost == {"flight.chunks": 6} and spool.chunks == 4
    cols, info = read_chunks(tmp_path / "flight.chunks")
    assert (info["rows"], info["dropped_bytes"]) == (8, 600 - (126 + 129 + 131 + 131))
    assert cols["t_mono_s"].tolist() == [float(k) for k in range(8)]


def test_load_log_falls_back_to_the_chunks(tmp_path: Path) -> None:
    _spooled(tmp_path)
    (tmp_path / "meta.json").write_text(json.dumps({"outcome": "in_flight"}))
    cols, meta = load_log(tmp_path)
    assert len(cols["t_mono_s"]) == 9 and meta["outcome"] == "in_flight"
    assert meta["log_partial"]["rows"] == 9 and meta["log_partial"]["chunks"] == 3
    (tmp_path / "flight.npz").write_bytes(b"")  # a final write that died: the chunks win
    cols, meta = load_log(tmp_path)
    assert len(cols["t_mono_s"]) == 9
    assert meta["log_partial"]["npz_problem"] == "flight.npz is empty (0 bytes)"


# -- flights against the scripted vehicle ---------------------------------------------------------
def _assert_landed(rig: Rig, r: object) -> None:
    assert (r.exit_code, r.outcome) == (errors.EXIT_OK, "landed"), r.message
    arms = rig.commands(mavlink.MAV_CMD_COMPONENT_ARM_DISARM)
    assert [a[0] for a in arms] == [1.0, 0.0] and not rig.fake.armed
    assert rig.fake.p[2] == 0.0


def test_a_full_disk_mid_flight_lands(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The disk fills 2.5 s into the trajectory: tlog, chunks, meta.json and flight.npz all
    fail from there; the flight lands, exit 0, one warning line, failures counted."""
    disk = SmallDisk(free=10**9)
    monkeypatch.setattr(tlog, "open_log_file", disk.open)
    rig = Rig(tmp_path)
    rig.when("disk full", traj_time(rig, 2.5), lambda: setattr(disk, "free", 0))
    said: list[str] = []
    r = rig.fly(mission(trajectory_duration_s=4.0), echo=said.append)
    _assert_landed(rig, r)
    assert "disk full" in rig.fired and disk.refused > 0
    warnings = [s for s in said if "warning" in s or "could not write" in s]
    assert len(warnings) == 1 and "No space left on device" in warnings[0], said
    n = r.meta["log_write_failures"]
    assert n > 100  # tlog frames of the seconds after, at 250 Hz both ways
    assert {"mavlink.tlog", "flight.npz"} <= set(r.meta["log_write_errors"])
    assert r.message.startswith(f"log: {n} write failures (")
    # what reached the disk before it filled is readable: the chunks, the in-flight meta
    cols, meta = load_log(rig.log_dir)
    assert meta["outcome"] == "in_flight" and meta["log_partial"]["rows"] > 100
    assert (cols["phase"] == Phase.TRAJECTORY).any() and not (cols["phase"] == Phase.DISARM).any()
    assert not (rig.log_dir / "flight.npz").exists()  # no half-written npz left behind
    assert not (rig.log_dir / "flight.npz.tmp").exists()


def test_a_failing_tlog_file_is_counted_in_meta_json(tmp_path: Path) -> None:
    rig = Rig(tmp_path)
    health = rig.link._tlog.health
    rig.link._tlog.close()
    rig.link._tlog = TlogWriter(
        rig.log_dir / "mavlink.tlog", file=FailingFile(limit=50_000), health=health
    )
    said: list[str] = []
    r = rig.fly(echo=said.append)
    _assert_landed(rig, r)
    assert sum("warning: cannot write mavlink.tlog (No space left" in s for s in said) == 1
    cols, meta = load_log(rig.log_dir)  # flight.npz and meta.json written in full
    assert "log_partial" not in meta and not (rig.log_dir / "flight.chunks").exists()
    assert meta["outcome"] == "landed" and meta["exit_code"] == 0
    assert meta["log_write_failures"] == r.meta["log_write_failures"] > 100
    assert meta["log_write_errors"]["mavlink.tlog"]["error"] == "No space left on device"
    assert list(meta["log_write_errors"]) == ["mavlink.tlog"]
    assert (cols["phase"] == Phase.DISARM).any() and len(cols["t_mono_s"]) > 500


def test_the_log_directory_removed_mid_flight(tmp_path: Path) -> None:
    rig = Rig(tmp_path)
    rig.when("rm -r", traj_time(rig, 0.3), lambda: shutil.rmtree(rig.log_dir))
    said: list[str] = []
    r = rig.fly(echo=said.append)
    _assert_landed(rig, r)
    assert "rm -r" in rig.fired
    assert sum("warning: cannot write meta.json" in s for s in said) == 1, said
    # meta.json rewrites at LAND and DISARM failed; the final save recreates the directory
    cols, meta = load_log(rig.log_dir)
    assert meta["outcome"] == "landed" and meta["log_write_failures"] >= 2
    assert meta["log_write_errors"]["meta.json"]["error"] == "No such file or directory"
    assert (cols["phase"] == Phase.DISARM).any()


def test_a_nominal_flight_leaves_the_format_readers_know(tmp_path: Path) -> None:
    rig = Rig(tmp_path)
    r = rig.fly()
    _assert_landed(rig, r)
    names = sorted(p.name for p in rig.log_dir.iterdir())
    assert names == ["flight.npz", "mavlink.tlog", "meta.json"]
    cols, meta = load_log(rig.log_dir)
    assert meta["log_write_failures"] == 0 and meta["outcome"] == "landed"
    assert len(cols["t_mono_s"]) == len(r.columns["t_mono_s"]) and r.message == ""


# -- plot on what a crash or a bad disk leaves ----------------------------------------------------
@pytest.fixture(scope="module")
def flown(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A complete log of a short flight against the scripted vehicle."""
    rig = Rig(tmp_path_factory.mktemp("flown"))
    r = rig.fly(mission(trajectory_duration_s=4.0))
    assert r.exit_code == 0, r.message
    return rig.log_dir


def _copy(flown: Path, dst: Path) -> Path:
    shutil.copytree(flown, dst)
    return dst


def _plot(capsys: pytest.CaptureFixture, *args: str) -> tuple[int, str, str]:
    code = cli_main(["plot", *args])
    out, err = capsys.readouterr()
    return code, out, err


def _one_line_exit_2(code: int, out: str, err: str, pattern: str) -> None:
    assert code == 2 and out == "", (code, out, err)
    assert err.count("\n") == 1 and "Traceback" not in err and pattern in err, err


@pytest.mark.parametrize(
    ("damage", "pattern"),
    [
        ("empty", "flight.npz is empty (0 bytes)"),
        ("truncated", "is truncated or corrupt"),
        ("corrupt", "is truncated or corrupt"),
        ("missing", "no flight.npz (nor flight.chunks) in it"),
        ("meta", "meta.json is not valid JSON"),
        ("columns", "corrupt flight log: column p_enu has 7 rows"),
    ],
)
def test_plot_a_damaged_log_is_one_line_exit_2(
    flown: Path, tmp_path: Path, capsys: pytest.CaptureFixture, damage: str, pattern: str
) -> None:
    log = _copy(flown, tmp_path / "log")
    npz = log / "flight.npz"
    data = npz.read_bytes()
    if damage == "empty":
        npz.write_bytes(b"")
    elif damage == "truncated":
        npz.write_bytes(data[: len(data) // 2])
    elif damage == "corrupt":
        npz.write_bytes(data[:100] + bytes(255 - b for b in data[100:]))
    elif damage == "missing":
        npz.unlink()
    elif damage == "meta":
        (log / "meta.json").write_text('{"outcome": "lan')
    elif damage == "columns":
        with np.load(flown / "flight.npz") as c:
            cols = {k: c[k] for k in c.files}
        cols["p_enu"] = cols["p_enu"][:7]
        np.savez(npz, **cols)
    _one_line_exit_2(*_plot(capsys, str(log)), pattern)
    assert not list(log.glob("*.png"))


def test_plot_out_naming_a_file_is_one_line_exit_2(
    flown: Path, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    afile = tmp_path / "afile"
    afile.write_text("keep")
    _one_line_exit_2(*_plot(capsys, str(flown), "--out", str(afile)), "is not a directory")
    assert afile.read_text() == "keep"
    _one_line_exit_2(*_plot(capsys, str(afile)), "not a directory")
    _one_line_exit_2(*_plot(capsys, str(tmp_path / "nowhere")), "no such directory")


def test_plot_a_truncated_chunked_log_draws_what_is_there(
    flown: Path, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    """What SIGKILL leaves: flight.chunks cut inside a chunk, the in-flight meta.json."""
    log = tmp_path / "log"
    log.mkdir()
    with np.load(flown / "flight.npz") as c:
        cols = {k: c[k] for k in c.files}
    meta = json.loads((flown / "meta.json").read_text())
    meta.update(outcome="in_flight", exit_code=None)
    (log / "meta.json").write_text(json.dumps(meta))
    n = len(cols["t_mono_s"])
    traj = np.flatnonzero(cols["phase"] == Phase.TRAJECTORY)
    keep = int(traj[len(traj) * 3 // 4])  # the rows up to 3 s into the 4 s trajectory
    blob = flightlog._CHUNKS_MAGIC
    for r0 in range(0, keep, 100):
        blob += encode_chunk(cols, r0, min(r0 + 100, keep))
    tail = encode_chunk(cols, keep, n)
    (log / "flight.chunks").write_bytes(blob + tail[: len(tail) // 3])
    code, out, err = _plot(capsys, str(log))
    assert code == 0, err
    assert "Traceback" not in err
    lines = out.splitlines()
    assert len(lines) == 2 and "partial log" in lines[0], out
    assert f"figures of the {keep} cycles" in lines[0] and f"{len(tail) // 3} bytes" in lines[0]
    assert lines[1].startswith("rmse ")
    assert len(list(log.glob("*.png"))) == 6
    metrics = json.loads((log / "metrics.json").read_text())
    assert 0.0 < metrics["rmse_position_m"] < 0.02  # over t >= 2 s: the kept second


# -- SIGKILL of a real fly against mcopter-sim ---------------------------------------------------
KILL_MISSION = """name: sitl_hover
takeoff: {climb_speed_m_s: 1.0, settle_s: 0.5}
trajectory: {kind: hover, position_m: [0, 0, 1]}
trajectory_duration_s: 30
land: {descent_speed_m_s: 1.0}
safety:
  geofence: {min_m: [-2, -2, -1], max_m: [2, 2, 3]}
  max_state_age_s: 1.0  # about logging, not timing: a loaded machine stalls 300 ms
offboard: {heartbeat_timeout_s: 15.0}
"""


def _trajectory_seconds(log: Path) -> float:
    """Vehicle seconds of trajectory in the log so far (0 while there is none)."""
    try:
        cols, _ = load_log(log)
    except (LogReadError, OSError):
        return 0.0
    t = cols.get("t_traj_s", np.zeros(0))
    t = t[np.isfinite(t)]
    return float(t.max()) if t.size else 0.0


def test_sigkill_mid_flight_leaves_a_log_plot_reads(tmp_path: Path) -> None:
    from test_offboard_sitl import VEHICLE_PATH, simulator

    mission_file = tmp_path / "hover.yaml"
    mission_file.write_text(KILL_MISSION)
    port = free_udp_port()
    log = tmp_path / "log"
    err_file = (tmp_path / "fly.err").open("w")
    with simulator(f"udpout:127.0.0.1:{port}"), err_file:
        proc = subprocess.Popen(
            [EXE, "fly", "--connect", f"udpin:127.0.0.1:{port}", "--config", str(VEHICLE_PATH),
             "--mission", str(mission_file), "--controller", "motor_sta", "--arm", "--log",
             str(log)],
            stdout=subprocess.DEVNULL, stderr=err_file, stdin=subprocess.DEVNULL,
        )  # fmt: skip
        try:
            deadline = time.monotonic() + 90.0
            while time.monotonic() < deadline and _trajectory_seconds(log) < 2.0:
                assert proc.poll() is None, "fly ended before the kill"
                time.sleep(0.25)
            assert _trajectory_seconds(log) >= 2.0
            meta = json.loads((log / "meta.json").read_text())
            said = (tmp_path / "fly.err").read_text()
            assert meta["outcome"] == "in_flight", said
            assert meta["phase"] in ("TRAJECTORY", "HOLD", "FAULT_LAND"), said
            time.sleep(0.7)
            t_kill = time.monotonic()
            proc.send_signal(signal.SIGKILL)
            proc.wait(timeout=10.0)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    assert proc.returncode == -signal.SIGKILL
    assert not (log / "flight.npz").exists()
    cols, meta = load_log(log)
    assert meta["outcome"] == "in_flight" and meta["trajectory_duration_s"] == 30.0
    lag = t_kill - float(cols["t_mono_s"][-1])  # one monotonic clock for both processes
    assert 0.0 < lag < 1.0, lag
    plot = subprocess.run([EXE, "plot", str(log)], capture_output=True, text=True, timeout=120)
    assert plot.returncode == 0 and "Traceback" not in plot.stderr, plot.stderr
    assert "partial log" in plot.stdout and plot.stdout.count("\n") == 2, plot.stdout
    assert len(list(log.glob("*.png"))) == 6
    # the tlog was flushed every 0.5 s: it holds the traffic up to about the kill
    reader = mavutil.mavlink_connection(str(log / "mavlink.tlog"))
    last = None
    while (m := reader.recv_match(type="ODOMETRY")) is not None:
        last = m._timestamp
    reader.close()
    assert last is not None and time.time() - last < (time.monotonic() - t_kill) + 1.0
