"""mcopter-sim against hostile and faulty traffic (issue 10, simulator items): it obeys
only its configured sources (first talker / --allow-sysid, MAVLink 2 signing), frames per
source, bounds the work inbound traffic causes per physics step and per source,
bounds SET_MESSAGE_INTERVAL as MAVLink defines it, advances lockstep once per fresh
setpoint (50 % duplicated datagrams fly the paper scenario like none), and finds its
default vehicle from the package. Simulated time or lockstep only: nothing here asserts
that the wall clock keeps up."""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import os
import re
import select
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

os.environ["MAVLINK20"] = "1"

from mavclient import free_udp_port
from pymavlink import mavutil

from mcopter_offboard.config import ScenarioConfig, load_vehicle_file
from mcopter_sim import cli
from mcopter_sim.mavlink import SimServer, VehicleCore
from mcopter_sim.mavlink import core as core_mod
from mcopter_sim.mavlink.dialect import mavlink as M
from mcopter_sim.mavlink.dialect import signing_timestamp

ROOT = Path(__file__).resolve().parents[1]
VEHICLE_PATH = ROOT / "configs/paper_quad.yaml"
GCS = (255, 190)
KEY = hashlib.sha256(b"mcopter test key").digest()
FORCE = 21196


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle_file(VEHICLE_PATH).vehicle


def airborne(z: float = 5.0) -> ScenarioConfig:
    return ScenarioConfig.model_validate(
        {
            "name": "t",
            "duration_s": 10.0,
            "initial": {"position_m": [0.0, 0.0, z]},
            "trajectory": {"kind": "hover", "position_m": [0.0, 0.0, z]},
        }
    )


class Peer:
    """A MAVLink 2 sender/receiver talking to a core from its own (fake) UDP address."""

    def __init__(self, core: VehicleCore, src=GCS, address=("127.0.0.1", 50000), key=None):
        self.core = core
        self.address = address
        self.tx = M.MAVLink(None, srcSystem=src[0], srcComponent=src[1])
        if key is not None:
            self.tx.signing.secret_key = key
            self.tx.signing.sign_outgoing = True
            self.tx.signing.link_id = 3
            self.tx.signing.timestamp = signing_timestamp()
        self.rx = M.MAVLink(None)
        if key is not None:
            self.rx.signing.secret_key = key
            self.rx.signing.timestamp = signing_timestamp()

    def frame(self, msg) -> bytes:
        frame = bytes(msg.pack(self.tx))
        self.tx.seq = (self.tx.seq + 1) % 256  # as MAVLink.send (pack signs, +1 timestamp)
        return frame

    def send(self, msg) -> int:
        return self.core.receive(self.frame(msg), source=self.address)

    def command(self, cmd: int, *params: float, target=(1, 1)) -> int:
        p = [float(x) for x in params] + [0.0] * (7 - len(params))
        return self.send(self.tx.command_long_encode(*target, cmd, 0, *p))

    def attitude(self, thrust=0.5, t_ms=0, q=(1.0, 0.0, 0.0, 0.0)):
        return self.tx.set_attitude_target_encode(t_ms, 1, 1, 7, list(q), 0, 0, 0, thrust)


def output(core: VehicleCore, rx=None) -> list:
    rx = rx or M.MAVLink(None)
    out = []
    for frame in core.take_output():
        msg = rx.parse_char(frame)
        assert msg is not None and msg.get_type() != "BAD_DATA", msg
        out.append(msg)
    return out


def acks(msgs, command=None) -> list:
    return [
        m
        for m in msgs
        if m.get_type() == "COMMAND_ACK" and (command is None or m.command == command)
    ]


def param(core: VehicleCore, name: str) -> int:
    return int(core.params.get(name))


# -- 1. sources: first talker, --allow-sysid ------------------------------------------------
def test_forced_disarm_in_the_air_from_another_system_is_ignored(vehicle):
    core = VehicleCore(vehicle, airborne())
    gcs, hostile = Peer(core), Peer(core, (42, 1), ("127.0.0.1", 50001))
    gcs.command(400, 1, FORCE)  # the first talker: obeyed
    assert acks(output(core), 400)[0].result == M.MAV_RESULT_ACCEPTED
    for _ in range(200):
        core.step()
    assert not core.plant.landed and core.autopilot.armed
    output(core)
    for _ in range(5):
        hostile.command(400, 0, FORCE)  # forced disarm in the air
        hostile.send(hostile.tx.heartbeat_encode(6, 8, 0, 0, 0))
    assert acks(output(core)) == []  # not even answered
    assert core.autopilot.armed
    assert core.counters.source == 10 and param(core, "SIM_ERR_SOURCE") == 10
    gcs.command(400, 0, FORCE)  # the obeyed system still can
    assert acks(output(core), 400)[0].result == M.MAV_RESULT_ACCEPTED
    assert not core.autopilot.armed


def test_setpoints_of_another_system_are_not_followed(vehicle):
    core = VehicleCore(vehicle, airborne(50.0))
    gcs, hostile = Peer(core), Peer(core, (42, 1), ("127.0.0.1", 50001))
    u = core.autopilot.true_hover_thrust()
    gcs.command(400, 1, FORCE)  # armed in the air (holding), stream 0.2 s, then OFFBOARD
    for k in range(50):
        assert gcs.send(gcs.attitude(u, 1 + k)) == 1
        for _ in range(4):
            core.step()
    gcs.command(176, 1, 6, 0)
    assert [a.result for a in acks(output(core))] == [0, 0]
    v0 = core.plant.state.v_enu.copy()
    hostile_steps = 0
    for k in range(500):  # 2 s at 250 Hz; the hostile one asks for no thrust, tilted
        assert gcs.send(gcs.attitude(u, 100 + k)) == 1
        hostile_steps += hostile.send(hostile.attitude(0.0, 100 + k, (0.9, 0.4, 0.0, 0.0)))
        for _ in range(4):
            core.step()
    assert hostile_steps == 0 and core.counters.source == 500
    # level at the hover thrust: no acceleration (the hostile one's would be ~ -19.6 m/s)
    np.testing.assert_allclose(core.plant.state.v_enu, v0, atol=0.05)
    assert core.autopilot.commander.setpoint.thrust_norm == pytest.approx(u)
    assert not core.plant.landed and core.counters.setpoints == 550


def test_allow_sysid_obeys_only_the_configured_systems(vehicle):
    core = VehicleCore(vehicle, allow_sysids={7, 8})
    first, seven = Peer(core), Peer(core, (7, 190), ("127.0.0.1", 50001))
    assert first.send(first.attitude(0.5, 1)) == 0  # the first talker is not in the list
    first.command(400, 1)
    assert acks(output(core)) == [] and core.counters.source == 2
    assert seven.send(seven.attitude(0.5, 1)) == 1
    seven.command(400, 1)
    assert acks(output(core), 400)[0].result == M.MAV_RESULT_ACCEPTED


def test_cli_allow_sysid_and_signing_key_errors_are_one_line(tmp_path, capsys):
    for argv, reason in (
        (["--allow-sysid", "7,x"], "--allow-sysid '7,x': expected system ids 2-255"),
        (["--allow-sysid", "1"], "--allow-sysid '1': expected system ids 2-255"),
        (["--signing-key-env", "MCOPTER_NO_SUCH_KEY"], "MCOPTER_NO_SUCH_KEY is empty or unset"),
        (["--signing-key-file", str(tmp_path / "none")], "signing key file"),
    ):
        assert cli.main(["--quiet", "--duration", "0.01", *argv]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and reason in err, err
    assert cli.parse_sysids("7, 255") == frozenset({7, 255})


# -- 1. signing --------------------------------------------------------------------------------
def test_signed_simulator_signs_and_rejects_unsigned_and_badly_signed(vehicle):
    core = VehicleCore(vehicle, signing_key=KEY)
    good = Peer(core, key=KEY)
    unsigned = Peer(core, address=("127.0.0.1", 50001))
    wrong = Peer(core, address=("127.0.0.1", 50002), key=hashlib.sha256(b"other").digest())
    c = core.counters
    assert unsigned.send(unsigned.attitude(0.5, 1)) == 0
    unsigned.command(400, 1)
    assert wrong.send(wrong.attitude(0.5, 1)) == 0
    v1 = M.MAVLink(None, srcSystem=255, srcComponent=190)
    v1_frame = bytes(v1.heartbeat_encode(6, 8, 0, 0, 0).pack(v1, force_mavlink1=True))
    assert v1_frame[0] == 0xFE and core.receive(v1_frame, source=None) == 0
    unknown = bytearray(unsigned.frame(unsigned.attitude(0.5, 2)))
    unknown[7:10] = (0xF0, 0xFF, 0x00)  # msgid 65520: pymavlink returns it before the check
    assert core.receive(bytes(unknown), source=("127.0.0.1", 50001)) == 0
    assert c.signature == 5 and c.unknown == 0 and param(core, "SIM_ERR_SIGN") == 5
    assert core.allow_sysids is None  # nothing unauthenticated became the first talker
    assert acks(output(core)) == []
    # signed with the key: obeyed, and the answer is signed with it too
    frame = good.frame(good.tx.command_long_encode(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0))
    assert core.receive(frame, source=good.address) == 0
    out = core.take_output()
    assert out and all(f[0] == 0xFD and f[2] & M.MAVLINK_IFLAG_SIGNED for f in out)
    msgs = [good.rx.parse_char(f) for f in out]
    assert [m.get_type() for m in msgs] == ["COMMAND_ACK"] and msgs[0].result == 0
    assert good.rx.signing.goodsig_count == 1
    # a replay of the signed frame (same timestamp) is rejected
    assert core.receive(frame, source=("127.0.0.1", 50003)) == 0
    assert c.signature == 6 and acks(output(core)) == []
    assert good.send(good.attitude(0.5, 1)) == 1


def test_a_forged_future_timestamp_does_not_lock_out_the_genuine_stream(vehicle):
    """pymavlink records a frame's timestamp before it checks the hash: one forged frame
    with a far-future timestamp would make every genuine frame of the stream "old"."""
    core = VehicleCore(vehicle, signing_key=KEY)
    good = Peer(core, key=KEY)
    assert good.send(good.attitude(0.5, 1)) == 1
    forged = bytearray(good.frame(good.attitude(0.0, 2)))
    forged[-12:-6] = (2**47).to_bytes(6, "little")  # far future, same stream, bad hash
    assert core.receive(bytes(forged), source=("127.0.0.1", 50009)) == 0
    assert core.counters.signature == 1
    assert good.send(good.attitude(0.5, 3)) == 1


EXE = str(Path(sys.executable).with_name("mcopter-offboard"))
HOVER = (
    "name: signed_hover\ntakeoff: {climb_speed_m_s: 1.0, settle_s: 0.5}\n"
    "trajectory: {kind: hover, position_m: [0, 0, 1]}\ntrajectory_duration_s: 2\n"
    "land: {descent_speed_m_s: 1.0}\n"
    "safety: {geofence: {min_m: [-2, -2, -1], max_m: [2, 2, 3]}, max_state_age_s: 0.3}\n"
)


@contextlib.contextmanager
def simulator(conn: str, *extra: str, env=None) -> Iterator[subprocess.Popen]:
    """``mcopter-sim`` (lockstep, px4) as a subprocess; always stopped (its stderr kept)."""
    cmd = [sys.executable, "-m", "mcopter_sim.cli", "--mavlink", conn, "--config",
           str(VEHICLE_PATH), "--lockstep", *extra]  # fmt: skip
    proc = subprocess.Popen(
        cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, cwd=ROOT, env=env
    )
    try:
        yield proc
    finally:
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=10.0)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def test_fly_with_a_key_flies_against_a_signed_simulator(tmp_path):
    mission = tmp_path / "hover.yaml"
    mission.write_text(HOVER)
    env = dict(os.environ, MCOPTER_TEST_KEY="correct horse battery staple")
    port = free_udp_port()
    with simulator(f"udpout:127.0.0.1:{port}", "--signing-key-env", "MCOPTER_TEST_KEY",
                   env=env) as sim:  # fmt: skip
        fly = subprocess.run(
            [EXE, "fly", "--connect", f"udpin:127.0.0.1:{port}", "--config", str(VEHICLE_PATH),
             "--mission", str(mission), "--controller", "motor_sta", "--arm",
             "--log", str(tmp_path / "log"), "--signing-key-env", "MCOPTER_TEST_KEY"],
            capture_output=True, text=True, env=env, stdin=subprocess.DEVNULL, timeout=240,
        )  # fmt: skip
        sim.terminate()
        _, sim_err = sim.communicate(timeout=10)
    assert fly.returncode == 0, fly.stderr
    assert "touchdown" in fly.stderr and "Traceback" not in fly.stderr
    assert "bad signature 0" in sim_err and "not obeyed 0" in sim_err, sim_err
    reader = mavutil.mavlink_connection(str(tmp_path / "log" / "mavlink.tlog"))
    beats = []
    while (m := reader.recv_match(type="HEARTBEAT")) is not None:
        if m.get_srcSystem() == 1:
            beats.append(m)
    reader.close()
    assert beats and any(b.custom_mode == 6 << 16 for b in beats)  # OFFBOARD


# -- 2. per-source framing ------------------------------------------------------------------------
def test_partial_frames_of_a_second_sender_do_not_touch_the_vehicles_frames(vehicle):
    core = VehicleCore(vehicle)
    gcs, other = Peer(core), Peer(core, (255, 190), ("127.0.0.1", 50001))
    rng = np.random.default_rng(3)
    steps = 0
    for k in range(400):
        half = other.frame(other.attitude(0.1, k + 1))
        core.receive(half[: int(rng.integers(1, len(half)))], source=other.address)
        steps += gcs.send(gcs.attitude(0.5, k + 1))
        core.step()
    assert steps == 400 and core.counters.truncated == 400 and core.counters.crc == 0
    assert len(core._parsers) == 3  # one per address, and the default one


def test_udpin_simulator_answers_only_the_obeyed_source(vehicle):
    """pymavlink's udpin sends the whole stream to every address that ever sent a
    datagram; the simulator answers only addresses that sent a frame it obeyed."""
    port = free_udp_port()
    server = SimServer(VehicleCore(vehicle), f"udpin:127.0.0.1:{port}", speed=5.0)
    gcs = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255)
    hostile = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    hostile.bind(("127.0.0.1", 0))
    tx = M.MAVLink(None, srcSystem=42, srcComponent=1)
    try:
        server.start()
        deadline = time.monotonic() + 10.0
        got = None
        while got is None and time.monotonic() < deadline:
            gcs.mav.heartbeat_send(6, 8, 0, 0, 0)
            got = gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
        assert got is not None and got.get_srcSystem() == 1
        for _ in range(20):
            hostile.sendto(b"\xfd\x09garbage", ("127.0.0.1", port))
            hostile.sendto(bytes(tx.heartbeat_encode(6, 8, 0, 0, 0).pack(tx)), ("127.0.0.1", port))
        assert gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=5.0) is not None
        hostile.setblocking(False)
        assert select.select([hostile], [], [], 1.5)[0] == []  # nothing sent to it
        assert server.core.counters.source == 20
    finally:
        server.stop()
        gcs.close()
        hostile.close()
    assert server.error is None


# -- 3. bounded work per tick and per source ------------------------------------------------
def test_a_flood_is_bounded_per_step_and_per_source(vehicle):
    core = VehicleCore(vehicle)
    gcs = Peer(core)
    c = core.counters
    req = gcs.tx.command_long_encode(1, 1, M.MAV_CMD_GET_MESSAGE_INTERVAL, 0, 30, 0, 0, 0, 0, 0, 0)
    size = len(gcs.frame(req))
    for _ in range(5000):  # 5000 commands without a physics step in between
        gcs.send(req)
    # the first datagram from the then unknown address, then the source's own budget
    passed = 1 + int(core_mod.SOURCE_BURST_BYTES // size)
    handled = len(acks(output(core)))
    assert handled == core_mod.MESSAGE_BURST  # the work bound (saved-up burst)
    assert c.flood == passed - handled and c.rate == 5000 - passed
    assert param(core, "SIM_ERR_FLOOD") == c.flood and param(core, "SIM_ERR_RATE") == c.rate
    # then MESSAGES_PER_STEP per physics step (a second address of the system, whose
    # byte budget is full) and the byte rate in simulated time (96 B per 1 ms step)
    core.step()
    second = Peer(core, GCS, ("127.0.0.1", 50007))
    for _ in range(100):
        second.send(req)
    assert len(acks(output(core))) == core_mod.MESSAGES_PER_STEP
    for _ in range(100):
        gcs.send(req)
    assert 100 - int(140 // size) <= c.rate - (5000 - passed) <= 100 - int(96 // size)
    # one simulated second: the source's byte rate refills (96 kB/s), the work bound too
    for _ in range(1000):
        core.step()
    output(core)
    flood, rate = c.flood, c.rate
    for _ in range(5000):
        gcs.send(req)
    got = len(acks(output(core)))
    assert got == core_mod.MESSAGE_BURST  # refilled to the burst, no more
    assert c.rate - rate == 5000 - int(core_mod.SOURCE_BURST_BYTES // size)
    assert c.flood - flood + got + (c.rate - rate) == 5000


def test_a_hostile_flood_does_not_starve_the_obeyed_source_or_stall_lockstep(vehicle):
    core = VehicleCore(vehicle, airborne())
    core.lockstep = True
    gcs = Peer(core)
    u = core.autopilot.true_hover_thrust()
    assert gcs.send(gcs.attitude(u, 1)) == 1  # obeyed from here on
    hostile = [Peer(core, (42, 1), ("127.0.0.1", 51000 + i)) for i in range(20)]
    junk = [
        h.frame(h.tx.command_long_encode(1, 1, 400, 0, 1, FORCE, 0, 0, 0, 0, 0)) for h in hostile
    ]
    steps = 0
    for k in range(250):  # 1 s of lockstep at 250 Hz; 40 hostile datagrams per setpoint
        for i in range(40):
            core.receive(junk[i % 20] * 20, source=hostile[i % 20].address)
        n = gcs.send(gcs.attitude(u, 2 + k))
        steps += n
        core.advance(n * core.control_period_s)
    assert steps == 250 and core.t_s == pytest.approx(1.0)
    c = core.counters
    assert c.rate + c.source // 20 == 250 * 40  # every hostile datagram: unparsed or ignored
    assert c.rate > 9000  # mostly unparsed: all hostile addresses share one byte budget
    assert core.autopilot.armed is False and acks(output(core)) == []


def _frames_in(core: VehicleCore, seconds: float) -> int:
    core.take_output()
    for _ in range(round(seconds / core.dt_s)):
        core.step()
    return len(core.take_output())


STREAMS = [
    "ATTITUDE", "ATTITUDE_QUATERNION", "HIGHRES_IMU", "GLOBAL_POSITION_INT",
    "LOCAL_POSITION_NED", "ODOMETRY", "GPS_RAW_INT", "ATTITUDE_TARGET",
    "POSITION_TARGET_LOCAL_NED", "SERVO_OUTPUT_RAW", "TIMESYNC", "VFR_HUD", "SYS_STATUS",
    "EXTENDED_SYS_STATE", "SYSTEM_TIME",
]  # fmt: skip


def test_set_message_interval_bounded_as_mavlink_defines_it(vehicle):
    core = VehicleCore(vehicle)
    gcs = Peer(core)
    baseline = _frames_in(VehicleCore(vehicle), 1.0)
    for name in STREAMS:  # 15 streams at 1 us: shorter than the physics step -> DENIED
        gcs.command(511, getattr(M, f"MAVLINK_MSG_ID_{name}"), 1)
    assert [a.result for a in acks(output(core))] == [M.MAV_RESULT_DENIED] * 15
    assert _frames_in(core, 1.0) <= 1.02 * baseline  # not 20x
    att = M.MAVLINK_MSG_ID_ATTITUDE
    for interval, result in (
        (2**31, M.MAV_RESULT_DENIED),  # beyond int32
        (1e12, M.MAV_RESULT_DENIED),
        (-2, M.MAV_RESULT_DENIED),  # only -1 means stop
        (999, M.MAV_RESULT_DENIED),  # shorter than the 1 ms physics step
        (1000, M.MAV_RESULT_ACCEPTED),  # one per physics step
        (2**31 - 128, M.MAV_RESULT_ACCEPTED),  # the largest float32 (param2) within int32
    ):
        gcs.command(511, att, interval)
        assert acks(output(core), 511)[0].result == result, interval
    gcs.command(510, att)  # GET_MESSAGE_INTERVAL keeps answering
    out = output(core)
    assert [m.interval_us for m in out if m.get_type() == "MESSAGE_INTERVAL"] == [2**31 - 128]
    assert acks(out, 510)[0].result == M.MAV_RESULT_ACCEPTED
    gcs.command(511, att, -1)
    gcs.command(510, att)
    out = output(core)
    assert [m.interval_us for m in out if m.get_type() == "MESSAGE_INTERVAL"] == [-1]
    assert core.counters.internal == 0


# -- 4. lockstep: once per fresh setpoint -------------------------------------------------------
def test_duplicates_and_resends_do_not_step(vehicle):
    core = VehicleCore(vehicle, airborne())
    gcs = Peer(core)
    c = core.counters
    a = gcs.frame(gcs.attitude(0.5, 10))
    assert core.receive(a, source=gcs.address) == 1
    assert core.receive(a, source=gcs.address) == 0  # a duplicated datagram
    resend = gcs.frame(gcs.attitude(0.5, 10))  # a re-send: new sequence, same stamp
    assert core.receive(resend, source=gcs.address) == 0
    assert core.receive(resend, source=gcs.address) == 0  # ...duplicated
    assert gcs.send(gcs.attitude(0.5, 10)) == 0  # re-sends never step (fly stamps fresh
    assert gcs.send(gcs.attitude(0.5, 10)) == 0  # setpoints at least 1 ms apart)
    assert gcs.send(gcs.attitude(0.5, 11)) == 1  # a fresh one
    b = gcs.frame(gcs.attitude(0.6, 12))
    assert core.receive(b, source=gcs.address) == 1
    assert core.receive(a, source=gcs.address) == 0  # an old duplicate, reordered
    assert core.autopilot.commander.setpoint.thrust_norm == pytest.approx(0.6)  # ...and not applied
    # unstamped (time_boot_ms 0) equal setpoints are fresh unless the sequence repeats
    assert gcs.send(gcs.attitude(0.5, 0)) == 1 and gcs.send(gcs.attitude(0.5, 0)) == 1
    assert c.duplicate == 6 and param(core, "SIM_ERR_DUP") == 6 and c.setpoints == 5


class DuplicatingProxy:
    """A UDP relay between fly (udpin) and mcopter-sim (udpout to the proxy): every
    datagram from fly holding a setpoint is sent twice with probability ``p``."""

    SETPOINT_IDS = frozenset({82, 84, 139})

    def __init__(self, fly_port: int, p: float = 0.5, seed: int = 1) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]
        self.fly = ("127.0.0.1", fly_port)
        self.sim = None
        self.p = p
        self.rng = np.random.default_rng(seed)
        self.setpoints = self.duplicated = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            if not select.select([self.sock], [], [], 0.05)[0]:
                continue
            data, addr = self.sock.recvfrom(65535)
            if addr == self.fly:
                if self.sim is None:
                    continue
                self.sock.sendto(data, self.sim)
                if len(data) > 10 and data[0] == 0xFD:
                    msgid = data[7] | data[8] << 8 | data[9] << 16
                    if msgid in self.SETPOINT_IDS:
                        self.setpoints += 1
                        if self.rng.random() < self.p:
                            self.sock.sendto(data, self.sim)
                            self.duplicated += 1
            else:
                self.sim = addr
                self.sock.sendto(data, self.fly)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5.0)
        self.sock.close()


def test_lockstep_paper_scenario_with_half_the_setpoints_duplicated(tmp_path, monkeypatch):
    """The lockstep harness of the SITL tests (demo.fly_once) with a proxy duplicating
    50 % of fly's setpoint datagrams: the same flight as in-process, and the simulator
    counts at least every duplicate (re-sends add to them)."""
    from mcopter_offboard.commands import demo
    from mcopter_offboard.config import load_scenario
    from mcopter_offboard.config.mission import load_mission
    from mcopter_offboard.control.registry import make_controller
    from mcopter_offboard.harness import run_closed_loop
    from mcopter_offboard.metrics import compute_metrics

    vehicle_file = load_vehicle_file(VEHICLE_PATH)
    ref = compute_metrics(
        run_closed_loop(
            vehicle_file,
            load_scenario(demo.SCENARIO),
            make_controller("motor_sta", vehicle_file),
        )
    ).to_json_dict()
    proxies: list[DuplicatingProxy] = []
    start = demo.start_simulator

    def through_proxy(port, scenario_file, personality, log, extra=()):
        proxies.append(DuplicatingProxy(port))
        return start(proxies[-1].port, scenario_file, personality, log, extra)

    monkeypatch.setattr(demo, "start_simulator", through_proxy)
    scenario_file = demo.write_mavlink_scenario(
        load_scenario(demo.SCENARIO), 8.0, tmp_path / "scenario.yaml"
    )
    mission = demo.lockstep_mission(load_mission(demo.MISSION))
    args = argparse.Namespace(personality="px4", start=8.0)
    try:
        row = demo.fly_once(
            "thrust_torque", "motor_sta", vehicle_file, mission, scenario_file, args,
            tmp_path, figures=False,
        )  # fmt: skip
    finally:
        for proxy in proxies:
            proxy.close()
    proxy = proxies[0]
    assert proxy.duplicated > 0.45 * proxy.setpoints > 2000
    assert row["exit_code"] == 0 and row["outcome"] == "landed", row.get("message")
    m = row["metrics"]
    assert m["rmse_position_m"] <= 1.1 * ref["rmse_position_m"] + 0.0005, row
    assert m["max_error_after_perturbation_m"] <= (
        1.1 * ref["max_error_after_perturbation_m"] + 0.001
    ), row
    assert row["sim_s"] > 28.0
    summary = (tmp_path / "sim.log").read_text()
    dups = int(re.search(r"duplicates (\d+)\)", summary).group(1))
    assert dups >= proxy.duplicated, summary


# -- 5. the default vehicle from the package --------------------------------------------------
def test_mcopter_sim_outside_the_repo_finds_its_default_vehicle(tmp_path):
    port = free_udp_port()
    run = subprocess.run(
        [sys.executable, "-m", "mcopter_sim.cli", "--mavlink", f"udpout:127.0.0.1:{port}",
         "--duration", "0.2", "--speed", "20"],
        cwd=tmp_path, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert "vehicle paper_quad" in run.stderr


def test_a_missing_default_vehicle_is_one_line_exit_2(monkeypatch, capsys):
    monkeypatch.setattr(cli, "DEFAULT_VEHICLE", "configs/no_such_vehicle.yaml")
    assert cli.main(["--duration", "0.01"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "give one with --config FILE" in err, err
