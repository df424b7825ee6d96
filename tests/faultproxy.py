"""Fault injection on the loopback MAVLink link (issue 10): a UDP proxy between
``mcopter-sim`` and ``fly`` and a hostile sender. Used by ``tests/test_faults.py`` and
``bench/faults.py``.

    fly (udpin:127.0.0.1:P)  <-- client side --  FaultProxy  <-- vehicle side --  mcopter-sim
                                                                 (udpout:127.0.0.1:proxy.port)

:class:`FaultProxy` binds two sockets on 127.0.0.1 (free ports) and forwards both ways,
each direction with its own seeded :class:`Faults` (loss, one-way delay, jitter,
reordering, duplication, byte corruption, bursts of total loss). It parses what the vehicle
sends (before the faults) to follow the vehicle's clock (ODOMETRY ``time_usec``), its last
HEARTBEAT and its COMMAND_ACKs, so faults and forged frames can be timed in *vehicle* time
(:meth:`FaultProxy.at`), which in lockstep does not depend on the wall clock or the load.
:meth:`FaultProxy.inject` puts a frame on either side as if it came from the other end
(the vehicle's own address: only ids, signing and plausibility can tell it apart).

:class:`HostileSender` is a third party: its own socket on 127.0.0.1, frames with any
(sysid, compid), once, repeated at a rate for a bounded time, or partial frames.

Every loop is bounded in time; nothing binds or sends outside 127.0.0.1.
"""

from __future__ import annotations

import contextlib
import dataclasses
import heapq
import math
import random
import select
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from mcopter_offboard.commands import demo  # noqa: E402
from mcopter_offboard.offboard.link.mav import mavlink  # noqa: E402  (sets MAVLINK20 first)

HOST = "127.0.0.1"
#: Longest a reordered datagram is held back waiting for the next one [s].
REORDER_HOLD_S = 0.02
#: Largest datagram forwarded [bytes].
MAX_DATAGRAM = 65535
#: Longest any proxy / sender thread runs [s] (a forgotten close cannot leak a busy loop).
MAX_LIFETIME_S = 1800.0


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind((HOST, 0))
        return s.getsockname()[1]


@dataclasses.dataclass
class Faults:
    """What happens to the datagrams of one direction (probabilities per datagram)."""

    loss: float = 0.0
    delay_s: float = 0.0  # one-way, added to every datagram
    jitter_s: float = 0.0  # + uniform(0, jitter_s); the order is kept unless reorder
    reorder: float = 0.0  # held back and sent after the next datagram (<= REORDER_HOLD_S)
    duplicate: float = 0.0  # sent twice
    corrupt: float = 0.0  # one byte flipped
    burst_s: float = 0.0  # total loss for burst_s wall seconds from the burst's start ...
    burst_every_s: float = 0.0  # ... repeated every burst_every_s (0: once, from start_burst)
    spare_heartbeats: bool = False  # HEARTBEAT datagrams pass untouched


@dataclasses.dataclass
class Counters:
    received: int = 0
    forwarded: int = 0
    lost: int = 0
    burst_lost: int = 0
    duplicated: int = 0
    corrupted: int = 0
    reordered: int = 0
    injected: int = 0


class _Direction:
    def __init__(self, faults: Faults, rng: random.Random) -> None:
        self.faults = faults
        self.rng = rng
        self.counters = Counters()
        self.last_release = 0.0
        #: a reordered datagram: (data, hold deadline, socket, destination, copies)
        self.held: tuple[bytes, float, socket.socket, tuple[str, int], int] | None = None
        self.burst_from = math.inf

    def in_burst(self, now: float) -> bool:
        f = self.faults
        if f.burst_s <= 0.0 or now < self.burst_from:
            return False
        since = now - self.burst_from
        if f.burst_every_s > 0.0:
            since %= f.burst_every_s
        return since < f.burst_s


class FaultProxy:
    """UDP proxy: the simulator sends to :attr:`port`, the proxy forwards to fly's
    ``client_port`` (and back to wherever the simulator sent from)."""

    def __init__(
        self,
        client_port: int,
        *,
        to_client: Faults | None = None,
        to_vehicle: Faults | None = None,
        seed: int = 0,
        is_setpoint_only: bool = False,
    ) -> None:
        rng = random.Random(seed)
        self.client_addr = (HOST, client_port)
        self.down = _Direction(to_client or Faults(), random.Random(rng.random()))
        self.up = _Direction(to_vehicle or Faults(), random.Random(rng.random()))
        self.setpoint_only = is_setpoint_only  # up-direction faults only on setpoint frames
        self.vehicle_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.vehicle_sock.bind((HOST, 0))
        self.client_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.client_sock.bind((HOST, 0))
        for s in (self.vehicle_sock, self.client_sock):
            s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
            s.setblocking(False)
        self.port = self.vehicle_sock.getsockname()[1]
        self.vehicle_addr: tuple[str, int] | None = None
        # what the vehicle said (parsed before the faults)
        self._parser = mavlink.MAVLink(None)
        self._parser.robust_parsing = True
        self.vehicle_time_s = 0.0
        self.last_odometry: object | None = None
        self.last_heartbeat: object | None = None
        self.acks: list[object] = []
        self.message_intervals: list[object] = []
        self.min_height_m = math.inf  # lowest ODOMETRY height (up) after the first 1 m climb
        self.max_height_m = -math.inf
        self._triggers: list[tuple[float, int, Callable[[], None]]] = []
        self._queue: list[tuple[float, int, socket.socket, tuple[str, int], bytes, _Direction]]
        self._queue = []
        self._seq = 0
        self._lock = threading.Lock()
        self.errors: list[str] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="faultproxy", daemon=True)
        self._thread.start()

    # -- control ---------------------------------------------------------------------------
    def at(self, vehicle_time_s: float, action: Callable[[], None]) -> None:
        """Run ``action`` (in the proxy thread) once the vehicle's clock passes the time."""
        with self._lock:
            self._seq += 1
            heapq.heappush(self._triggers, (vehicle_time_s, self._seq, action))

    def start_burst(self, direction: str = "both") -> None:
        """Start the bursts of total loss now (wall clock) in 'up', 'down' or 'both'."""
        now = time.monotonic()
        for d in self._directions(direction):
            d.burst_from = now

    def set_faults(self, direction: str, faults: Faults) -> None:
        for d in self._directions(direction):
            d.faults = faults

    def inject(self, direction: str, data: bytes) -> None:
        """Send ``data`` from the proxy: 'down' to fly (from the vehicle's address as fly
        sees it), 'up' to the simulator (from fly's address as the simulator sees it)."""
        with contextlib.suppress(OSError):
            if direction == "down":
                self.client_sock.sendto(data, self.client_addr)
                self.down.counters.injected += 1
            elif self.vehicle_addr is not None:
                self.vehicle_sock.sendto(data, self.vehicle_addr)
                self.up.counters.injected += 1

    def inject_repeat(
        self, direction: str, make: Callable[[int], bytes], rate_hz: float, duration_s: float
    ) -> threading.Thread:
        """:meth:`inject` ``make(k)`` at ``rate_hz`` for ``duration_s`` wall s (a thread)."""

        def loop() -> None:
            t0, k = time.monotonic(), 0
            while not self._stop.is_set() and (now := time.monotonic()) - t0 < duration_s:
                for _ in range(max(0, int((now - t0) * rate_hz) + 1 - k)):
                    self.inject(direction, make(k))
                    k += 1
                time.sleep(0.005)

        t = threading.Thread(target=loop, name="inject", daemon=True)
        t.start()
        return t

    def counters(self) -> dict[str, dict[str, int]]:
        return {
            "to_client": dataclasses.asdict(self.down.counters),
            "to_vehicle": dataclasses.asdict(self.up.counters),
        }

    def armed(self) -> bool | None:
        """The vehicle's last HEARTBEAT: armed (None: none seen)."""
        hb = self.last_heartbeat
        if hb is None:
            return None
        return bool(hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)

    def height_m(self) -> float:
        """Height (up) of the last ODOMETRY [m] (NaN: none)."""
        odo = self.last_odometry
        return math.nan if odo is None else -float(odo.z)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5.0)
        self.vehicle_sock.close()
        self.client_sock.close()

    def __enter__(self) -> FaultProxy:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- the loop ----------------------------------------------------------------------------
    def _directions(self, which: str) -> list[_Direction]:
        return {"up": [self.up], "down": [self.down], "both": [self.up, self.down]}[which]

    def _run(self) -> None:
        end = time.monotonic() + MAX_LIFETIME_S
        socks = [self.vehicle_sock, self.client_sock]
        while not self._stop.is_set() and time.monotonic() < end:
            now = time.monotonic()
            timeout = 0.05
            if self._queue:
                timeout = min(timeout, max(0.0, self._queue[0][0] - now))
            for d in (self.up, self.down):
                if d.held is not None:
                    timeout = min(timeout, max(0.0, d.held[1] - now))
            try:
                ready, _, _ = select.select(socks, [], [], timeout)
                for sock in ready:
                    self._drain(sock)
                self._release(time.monotonic())
            except OSError as exc:  # a closed socket at shutdown, or a full buffer
                if self._stop.is_set():
                    return
                self.errors.append(repr(exc))

    def _drain(self, sock: socket.socket) -> None:
        for _ in range(1000):  # bounded per wake-up
            try:
                data, addr = sock.recvfrom(MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                return
            if addr[0] != HOST:
                continue
            if sock is self.vehicle_sock:
                if self.vehicle_addr is None:
                    self.vehicle_addr = addr
                if addr != self.vehicle_addr:
                    continue  # only the simulator talks to the vehicle side
                self._observe(data)
                spare = self.down.faults.spare_heartbeats and _is_heartbeat(data)
                self._admit(self.down, data, self.client_sock, self.client_addr, not spare)
            elif self.vehicle_addr is not None and addr == self.client_addr:
                faulty = not self.setpoint_only or _is_setpoint(data)
                self._admit(self.up, data, self.vehicle_sock, self.vehicle_addr, faulty)

    def _admit(
        self,
        d: _Direction,
        data: bytes,
        sock: socket.socket,
        dest: tuple[str, int],
        faulty: bool = True,
    ) -> None:
        now = time.monotonic()
        d.counters.received += 1
        f, rng = d.faults, d.rng
        if not faulty:
            self._schedule(d, now, sock, dest, data)
            return
        if d.in_burst(now):
            d.counters.burst_lost += 1
            return
        if f.loss and rng.random() < f.loss:
            d.counters.lost += 1
            return
        if f.corrupt and rng.random() < f.corrupt and data:
            i = rng.randrange(len(data))
            data = data[:i] + bytes([data[i] ^ (1 + rng.randrange(255))]) + data[i + 1 :]
            d.counters.corrupted += 1
        copies = 1
        if f.duplicate and rng.random() < f.duplicate:
            copies = 2
            d.counters.duplicated += 1
        release = now + f.delay_s + (rng.uniform(0.0, f.jitter_s) if f.jitter_s else 0.0)
        release = max(release, d.last_release)  # FIFO unless reordered
        if f.reorder and d.held is None and rng.random() < f.reorder:
            d.held = (data, now + REORDER_HOLD_S, sock, dest, copies)
            d.counters.reordered += 1
            return
        for _ in range(copies):
            self._schedule(d, release, sock, dest, data)
        d.last_release = release
        if d.held is not None:  # the held one goes right after this one
            held, _, hsock, hdest, hcopies = d.held
            d.held = None
            for _ in range(hcopies):
                self._schedule(d, release + 1e-6, hsock, hdest, held)
            d.last_release = release + 1e-6

    def _schedule(
        self,
        d: _Direction,
        release: float,
        sock: socket.socket,
        dest: tuple[str, int],
        data: bytes,
    ) -> None:
        self._seq += 1
        heapq.heappush(self._queue, (release, self._seq, sock, dest, data, d))

    def _release(self, now: float) -> None:
        for d in (self.up, self.down):
            if d.held is not None and now >= d.held[1]:  # nothing came after it: send it
                held, _, hsock, hdest, hcopies = d.held
                d.held = None
                for _ in range(hcopies):
                    self._schedule(d, now, hsock, hdest, held)
        while self._queue and self._queue[0][0] <= now:
            _, _, sock, dest, data, d = heapq.heappop(self._queue)
            with contextlib.suppress(OSError):  # a full buffer, nobody listening yet
                sock.sendto(data, dest)
                d.counters.forwarded += 1

    def _observe(self, data: bytes) -> None:
        try:
            msgs = self._parser.parse_buffer(data) or []
        except mavlink.MAVError:
            return
        for m in msgs:
            kind = m.get_type()
            if m.get_srcSystem() != 1 or m.get_srcComponent() != 1:
                continue
            if kind == "ODOMETRY":
                self.last_odometry = m
                self.vehicle_time_s = m.time_usec * 1e-6
                h = -float(m.z)
                self.max_height_m = max(self.max_height_m, h)
                self.min_height_m = min(self.min_height_m, h)
            elif kind == "HEARTBEAT":
                self.last_heartbeat = m
            elif kind == "COMMAND_ACK":
                self.acks.append(m)
            elif kind == "MESSAGE_INTERVAL":
                self.message_intervals.append(m)
        while self._triggers and self._triggers[0][0] <= self.vehicle_time_s:
            _, _, action = heapq.heappop(self._triggers)
            try:
                action()
            except Exception as exc:
                self.errors.append(f"trigger: {exc!r}")


_SETPOINT_IDS = {
    mavlink.MAVLINK_MSG_ID_SET_ATTITUDE_TARGET,
    mavlink.MAVLINK_MSG_ID_SET_ACTUATOR_CONTROL_TARGET,
}


def _is_heartbeat(data: bytes) -> bool:
    return len(data) >= 10 and data[0] == 0xFD and data[7:10] == b"\x00\x00\x00"


def _is_setpoint(data: bytes) -> bool:
    """A MAVLink 2 datagram of one setpoint frame."""
    if len(data) < 10 or data[0] != 0xFD:
        return False
    return int.from_bytes(data[7:10], "little") in _SETPOINT_IDS


class Encoder:
    """Frames from one (sysid, compid), optionally signed."""

    def __init__(self, sysid: int, compid: int, *, key: bytes | None = None) -> None:
        self.mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        if key is not None:
            self.mav.signing.secret_key = key
            self.mav.signing.link_id = 7
            self.mav.signing.timestamp = int((time.time() - 1420070400) * 1e5)
            self.mav.signing.sign_outgoing = True

    def frame(self, msg: object) -> bytes:
        return msg.pack(self.mav)

    def command_long(self, command: int, *params: float, target: tuple[int, int] = (1, 1)) -> bytes:
        p = [*params, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0][:7]
        return self.frame(self.mav.command_long_encode(*target, command, 0, *p))

    def attitude_target(self, thrust: float, q: tuple[float, ...] = (1, 0, 0, 0)) -> bytes:
        msg = self.mav.set_attitude_target_encode(0, 1, 1, 0b00000111, list(q), 0, 0, 0, thrust)
        return self.frame(msg)

    def heartbeat(self, custom_mode: int, base_mode: int, autopilot: int = 12) -> bytes:
        msg = self.mav.heartbeat_encode(2, autopilot, base_mode, custom_mode, 4)
        return self.frame(msg)

    def odometry(self, like: object, **changes: object) -> bytes:
        """An ODOMETRY copied from ``like`` (a parsed one) with fields changed."""
        names = like.get_fieldnames()
        values = {n: getattr(like, n) for n in names}
        values.update(changes)
        return self.frame(mavlink.MAVLink_odometry_message(**values))


class HostileSender:
    """A third party on 127.0.0.1: its own socket, any ids."""

    def __init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((HOST, 0))
        self.sent = 0
        self._threads: list[threading.Thread] = []
        self._stop = threading.Event()

    def send(self, data: bytes, dest: tuple[str, int]) -> None:
        assert dest[0] == HOST
        with contextlib.suppress(OSError):
            self.sock.sendto(data, dest)
            self.sent += 1

    def repeat(
        self,
        make: Callable[[int], bytes],
        dest: tuple[str, int],
        rate_hz: float,
        duration_s: float,
    ) -> None:
        """Send ``make(k)`` at ``rate_hz`` for ``duration_s`` wall seconds, in a thread
        (batched per 5 ms tick)."""

        def loop() -> None:
            t0 = time.monotonic()
            k = 0
            while not self._stop.is_set():
                now = time.monotonic()
                if now - t0 >= min(duration_s, MAX_LIFETIME_S):
                    return
                due = int((now - t0) * rate_hz) + 1
                for _ in range(max(0, due - k)):
                    self.send(make(k), dest)
                    k += 1
                time.sleep(0.005)

        t = threading.Thread(target=loop, name="hostile", daemon=True)
        t.start()
        self._threads.append(t)

    def close(self) -> None:
        self._stop.set()
        for t in self._threads:
            t.join(5.0)
        self.sock.close()


def flood_process(dest: tuple[str, int], rate_hz: float, duration_s: float) -> subprocess.Popen:
    """A separate process sending COMMAND_LONG (GET_MESSAGE_INTERVAL) frames from sysid 42
    to ``dest`` at ``rate_hz`` for ``duration_s`` s (its own CPU: a flood from a thread
    would share the proxy's interpreter lock); prints how many it sent."""
    assert dest[0] == HOST
    return subprocess.Popen(
        [sys.executable, __file__, "flood", str(dest[1]), str(rate_hz), str(duration_s)],
        stdout=subprocess.PIPE,
        text=True,
    )


def _flood_main(port: int, rate_hz: float, duration_s: float) -> int:
    enc = Encoder(42, 1)
    frame = enc.command_long(mavlink.MAV_CMD_GET_MESSAGE_INTERVAL, 30)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    t0, sent = time.monotonic(), 0
    while (now := time.monotonic()) - t0 < min(duration_s, 60.0):
        due = int((now - t0) * rate_hz)
        while sent < due:
            with contextlib.suppress(OSError):
                sock.sendto(frame, (HOST, port))
            sent += 1
        time.sleep(0.001)
    print(sent, flush=True)
    return 0


VEHICLE_PATH = ROOT / "configs/paper_quad.yaml"
MISSION_PATH = ROOT / "configs/missions/paper_square.yaml"
FLY_EXE = str(Path(sys.executable).with_name("mcopter-offboard"))
#: State-age limit of the lockstep flights [s], as ``mcopter-offboard demo``'s
#: (``demo.LOCKSTEP_STATE_AGE_S``): in lockstep the vehicle waits for the controller.
LOCKSTEP_STATE_AGE_S = demo.LOCKSTEP_STATE_AGE_S
#: ``max_link_latency_s`` of the tests' lockstep missions [s], as ``make demo`` flies
#: (:data:`~mcopter_offboard.commands.demo.LOCKSTEP_LINK_LATENCY_S`: on a loaded machine the
#: proxy and both processes queue for the CPU). A test of the monitor passes
#: ``max_link_latency_s`` itself; bench/faults.py sets this to None: the mission's 30 ms.
LINK_LATENCY_S: float | None = demo.LOCKSTEP_LINK_LATENCY_S


def lockstep_mission(
    path: Path,
    source: Path = MISSION_PATH,
    *,
    trajectory_duration_s: float | None = None,
    **safety: object,
) -> Path:
    """``source`` (the paper square) with ``max_state_age_s`` raised to
    :data:`LOCKSTEP_STATE_AGE_S`, ``max_link_latency_s`` set to :data:`LINK_LATENCY_S` (if not
    None), other ``safety`` keys set and optionally a shorter trajectory, written to ``path``."""
    import yaml

    d = yaml.safe_load(source.read_text())
    if trajectory_duration_s is not None:
        d["trajectory_duration_s"] = trajectory_duration_s
    d["safety"]["max_state_age_s"] = max(d["safety"]["max_state_age_s"], LOCKSTEP_STATE_AGE_S)
    if LINK_LATENCY_S is not None:
        d["safety"]["max_link_latency_s"] = LINK_LATENCY_S
    d["safety"].update(safety)
    path.write_text(yaml.safe_dump(d, sort_keys=False))
    return path


@dataclasses.dataclass
class Flight:
    """One ``fly`` against ``mcopter-sim --lockstep`` through a :class:`FaultProxy`."""

    returncode: int | None  # None: killed at the time-out
    stderr: str
    sim_stderr: str
    meta: dict
    proxy: dict[str, dict[str, int]]
    armed_at_end: bool | None
    height_at_end_m: float
    wall_s: float
    sim_counters: dict[str, int]
    metrics: dict[str, float]
    notes: dict[str, object]


def sim_counters(summary: str) -> dict[str, int]:
    """The counters of mcopter-sim's exit summary line."""
    import re

    out: dict[str, int] = {}
    line = next((x for x in summary.splitlines() if "stopped at t" in x), "")
    if m := re.search(r"stopped at t = ([0-9.]+) s", line):
        out["t_ms"] = round(float(m.group(1)) * 1e3)
    for name, key in (
        ("frames", "frames"), ("bad", "bad"), ("setpoints", "setpoints"),
        ("duplicates", "duplicates"), ("not obeyed", "not_obeyed"),
        ("bad signature", "bad_signature"), ("over rate", "over_rate"),
        ("over work bound", "over_work_bound"), ("sent", "sent"),
    ):  # fmt: skip
        if m := re.search(rf"(?:^|[ ,(]){name} (\d+)", line):
            out[key] = int(m.group(1))
    return out


def log_metrics(log_dir: Path) -> dict[str, float]:
    """Tracking on the trajectory from the controller log (empty: no readable log)."""
    import numpy as np

    from mcopter_offboard.offboard.log.flightlog import LogReadError, load_log
    from mcopter_offboard.offboard.phase import Phase

    try:
        cols, _ = load_log(log_dir)
    except (LogReadError, OSError, ValueError):
        return {}
    out: dict[str, float] = {"rows": float(len(cols.get("t_mono_s", ())))}
    phase = cols.get("phase")
    if phase is None or "p_enu" not in cols:
        return out
    on = phase == int(Phase.TRAJECTORY)
    if on.any() and np.isfinite(cols["ref_p_enu"][on]).any():
        err = np.linalg.norm(cols["p_enu"][on] - cols["ref_p_enu"][on], axis=1)
        err = err[np.isfinite(err)]
        out["rmse_mm"] = float(np.sqrt(np.mean(err**2)) * 1e3)
        out["max_error_mm"] = float(err.max() * 1e3)
        out["min_height_traj_m"] = float(cols["p_enu"][on][:, 2].min())
    q = cols["q_enu_flu"]
    tilt = np.degrees(np.arccos(np.clip(1.0 - 2.0 * (q[:, 1] ** 2 + q[:, 2] ** 2), -1, 1)))
    out["max_tilt_deg"] = float(np.nanmax(tilt)) if tilt.size else math.nan
    out["trajectory_s"] = float(np.nanmax(cols["t_traj_s"])) if on.any() else 0.0
    return out


def run_flight(
    work: Path,
    *,
    to_client: Faults | None = None,
    to_vehicle: Faults | None = None,
    seed: int = 0,
    mission: Path | None = None,
    sim_args: tuple[str, ...] = (),
    fly_args: tuple[str, ...] = (),
    log_dir: Path | None = None,
    env: dict[str, str] | None = None,
    setup: Callable[[FaultProxy, subprocess.Popen, subprocess.Popen], None] | None = None,
    setpoint_only: bool = False,
    timeout_s: float = 400.0,
) -> Flight:
    """Fly the (lockstep) paper square: ``fly`` <-> proxy <-> ``mcopter-sim --lockstep``.

    ``setup(proxy, fly, sim)`` runs once both processes are started (schedule faults and
    forgeries with ``proxy.at``). The simulator is stopped with SIGTERM after ``fly`` ends
    (or is killed at ``timeout_s`` wall seconds)."""
    import json
    import os

    work.mkdir(parents=True, exist_ok=True)
    mission = mission or lockstep_mission(work / "mission.yaml")
    log_dir = log_dir if log_dir is not None else work / "log"
    fly_port = free_udp_port()
    proxy = FaultProxy(
        fly_port, to_client=to_client, to_vehicle=to_vehicle, seed=seed,
        is_setpoint_only=setpoint_only,
    )  # fmt: skip
    environ = dict(os.environ, **(env or {}))
    fly_err = open(work / "fly.err", "w")  # noqa: SIM115  (closed below)
    sim_err = open(work / "sim.err", "w")  # noqa: SIM115
    t0 = time.monotonic()
    fly = subprocess.Popen(
        [FLY_EXE, "fly", "--connect", f"udpin:{HOST}:{fly_port}", "--config", str(VEHICLE_PATH),
         "--mission", str(mission), "--controller", "motor_sta", "--arm",
         *(["--log", str(log_dir)] if str(log_dir) else []), *fly_args],
        stdout=subprocess.DEVNULL, stderr=fly_err, stdin=subprocess.DEVNULL, env=environ,
        cwd=ROOT,
    )  # fmt: skip
    sim = subprocess.Popen(
        [sys.executable, "-m", "mcopter_sim.cli", "--mavlink", f"udpout:{HOST}:{proxy.port}",
         "--config", str(VEHICLE_PATH), "--lockstep", *sim_args],
        stdout=subprocess.DEVNULL, stderr=sim_err, env=environ, cwd=ROOT,
    )  # fmt: skip
    notes: dict[str, object] = {}
    try:
        if setup is not None:
            setup(proxy, fly, sim)
        try:
            fly.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            notes["timeout"] = f"fly still running after {timeout_s:g} s: killed"
            fly.kill()
            fly.wait()
        time.sleep(0.3)  # the vehicle's last HEARTBEAT (1 Hz) after the disarm has no need
    finally:
        wall = time.monotonic() - t0
        if fly.poll() is None:
            fly.kill()
            fly.wait()
        armed, height = proxy.armed(), proxy.height_m()
        notes["acks"] = [(a.command, a.result) for a in proxy.acks]
        notes["intervals"] = [(m.message_id, m.interval_us) for m in proxy.message_intervals]
        notes["proxy_errors"] = list(proxy.errors)
        notes["max_height_m"] = proxy.max_height_m
        proxy.close()
        if sim.poll() is None:
            sim.terminate()
            try:
                sim.wait(timeout=10.0)
            except subprocess.TimeoutExpired:
                sim.kill()
                sim.wait()
        fly_err.close()
        sim_err.close()
    meta: dict = {}
    with contextlib.suppress(OSError, ValueError):
        meta = json.loads((log_dir / "meta.json").read_text())
    sim_text = (work / "sim.err").read_text()
    return Flight(
        returncode=fly.returncode if "timeout" not in notes else None,
        stderr=(work / "fly.err").read_text(),
        sim_stderr=sim_text,
        meta=meta,
        proxy={"to_client": {}, "to_vehicle": {}} | proxy.counters(),
        armed_at_end=armed,
        height_at_end_m=height,
        wall_s=wall,
        sim_counters=sim_counters(sim_text),
        metrics=log_metrics(log_dir) if str(log_dir) else {},
        notes=notes,
    )


if __name__ == "__main__":
    if len(sys.argv) == 5 and sys.argv[1] == "flood":
        sys.exit(_flood_main(int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])))
    sys.exit("usage: faultproxy.py flood PORT RATE_HZ DURATION_S")
