"""The simulator over real UDP sockets on 127.0.0.1 (free ports): a pymavlink client flies
it in lockstep, telemetry rates in real time, the offboard-loss failsafe timing, garbage
datagrams, and the ``mcopter-sim`` command as a subprocess."""

from __future__ import annotations

import math
import os
import shutil
import signal
import socket
import struct
import subprocess
import sys
import time

import numpy as np
import pytest

os.environ["MAVLINK20"] = "1"

from mavclient import Q_EAST, LockstepPilot, MavClient, free_udp_port, serve

from mcopter_offboard.config import load_vehicle_file
from mcopter_sim.mavlink import VehicleCore
from mcopter_sim.mavlink.dialect import mavlink as M
from mcopter_sim.mavlink.server import CHUNK_S, MAX_LAG_S


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle_file("configs/paper_quad.yaml").vehicle


def as_int(param_value: float) -> int:
    """PX4's bytewise INT32 parameter encoding."""
    return struct.unpack("<i", struct.pack("<f", param_value))[0]


def start_lockstep_flight(client) -> LockstepPilot:
    pilot = LockstepPilot.take_off(client)
    assert pilot.acks == {176: M.MAV_RESULT_ACCEPTED, 400: M.MAV_RESULT_ACCEPTED}
    return pilot


def test_pymavlink_client_hovers_and_climbs_to_1m_in_lockstep(vehicle):
    core = VehicleCore(vehicle)
    with serve(core, lockstep=True) as (server, client):
        pilot = start_lockstep_flight(client)
        t_sim0, t_wall0 = pilot.t_ms, time.monotonic()
        pilot.fly(6.0, 1.0)
        ratio = (pilot.t_ms - t_sim0) / 1000 / (time.monotonic() - t_wall0)
        assert pilot.z == pytest.approx(1.0, abs=0.01) and abs(pilot.climb) < 0.01
        hb = client.wait("HEARTBEAT", 2.0)
        assert hb.custom_mode == 393216 and hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED
        steps = server.lockstep_steps
    # one control period (4 ms) per setpoint: 6.3 s of flight = 1575 setpoints
    assert steps >= 1575
    assert core.counters.bad_frames == 0 and core.counters.internal == 0
    # how fast lockstep runs depends on the machine's load: measured, not asserted
    # (bench/sim.py measures it)
    print(f"lockstep: {ratio:.2f} simulated s per wall s (250 Hz client, 1 kHz physics)")


def test_offboard_loss_failsafe_fires_after_1s_over_udp(vehicle):
    core = VehicleCore(vehicle)
    with serve(core, lockstep=True) as (_server, client):
        pilot = start_lockstep_flight(client)
        pilot.fly(2.5, 1.0)
        t_last = pilot.t_ms  # the last setpoint was applied at this simulated time
        pilot.c.attitude_target(Q_EAST, thrust=pilot.hover_u)
        t_apply = pilot.sample().time_boot_ms - 4  # it advanced one period
        assert t_apply == t_last
        # no more setpoints: lockstep times out, time runs on in real time
        t_detect = None
        deadline = time.monotonic() + 5.0
        while t_detect is None and time.monotonic() < deadline:
            pilot.sample()
            for t_ms, text in pilot.texts:
                if "Failsafe activated" in text:
                    t_detect = t_ms
        assert t_detect is not None
        # within one control period (4 ms) of COM_OF_LOSS_T = 1.0 s
        assert abs((t_detect - t_apply) / 1000 - 1.0) <= 0.004 + 0.001
        hb = client.wait("HEARTBEAT", 2.0)
        assert hb.custom_mode == (4 << 16) | (3 << 24)  # AUTO.LOITER
        assert hb.system_status == M.MAV_STATE_CRITICAL


PX4_RATES = {
    "ATTITUDE": 100.0,
    "ATTITUDE_QUATERNION": 50.0,
    "GLOBAL_POSITION_INT": 50.0,
    "LOCAL_POSITION_NED": 30.0,
    "ODOMETRY": 30.0,
    "ATTITUDE_TARGET": 10.0,
    "TIMESYNC": 10.0,
    "SERVO_OUTPUT_RAW": 10.0,
    "SYS_STATUS": 5.0,
    "EXTENDED_SYS_STATE": 5.0,
    "HIGHRES_IMU": 200.0,  # set below with SET_MESSAGE_INTERVAL
}


def test_telemetry_rates_per_simulated_second_within_10_percent(vehicle):
    """Telemetry is scheduled on the vehicle clock: rates per simulated second are the
    personality's, however many turns a loaded machine leaves the server. That the clock
    itself follows the wall is a matter of load (bench/sim.py); here only that it never
    runs ahead of the wall."""
    core = VehicleCore(vehicle)
    with serve(core) as (server, client):
        client.wait("HEARTBEAT", 5.0)
        assert client.command(511, M.MAVLINK_MSG_ID_HIGHRES_IMU, 5000).result == 0
        time.sleep(0.3)
        while client.recv(0.0) is not None:
            pass
        counts: dict[str, int] = {}
        first_ms = last_ms = None
        t0, sim0 = time.monotonic(), core.t_s
        while last_ms is None or first_ms is None or last_ms - first_ms < 3000:
            assert time.monotonic() - t0 < 60.0, "3 simulated seconds took a minute of wall"
            msg = client.recv(0.05)
            if msg is None:
                continue
            kind = msg.get_type()
            if kind == "ATTITUDE":
                first_ms = msg.time_boot_ms if first_ms is None else first_ms
                last_ms = msg.time_boot_ms
            if first_ms is not None:
                counts[kind] = counts.get(kind, 0) + 1
        wall, sim = time.monotonic() - t0, core.t_s - sim0
        overruns = server.overruns
    span_s = (last_ms - first_ms) / 1000
    for name, rate in PX4_RATES.items():
        measured = counts.get(name, 0) / span_s
        assert measured == pytest.approx(rate, rel=0.10), (name, measured)
    assert 2 <= counts.get("HEARTBEAT", 0) <= 4
    assert sim <= wall + MAX_LAG_S  # never ahead of the wall clock at speed 1 (lag only)
    print(f"rates per simulated s over {span_s:.2f} s ({wall:.2f} s of wall): "
          + ", ".join(f"{k} {counts.get(k, 0) / span_s:.1f}" for k in PX4_RATES)
          + f"; overruns {overruns}")  # fmt: skip


@pytest.mark.parametrize("spin", [False, True])
def test_real_time_pacing_follows_speed(vehicle, spin):
    """At speed 2 the clock runs at twice the wall, never ahead of it; it may fall behind
    only as the pacing contract allows: within MAX_LAG_S, or else an overrun is counted
    (the excess dropped). Load decides which; both are checked without asking the machine
    to keep up."""
    core = VehicleCore(vehicle)
    with serve(core, speed=2.0, spin=spin) as (server, client):
        client.wait("ATTITUDE", 5.0)
        t0, sim0, over0 = time.monotonic(), core.t_s, server.overruns
        time.sleep(1.5)
        wall, sim, overruns = time.monotonic() - t0, core.t_s - sim0, server.overruns - over0
    # the lag behind 2 x wall is between 0 and MAX_LAG_S (+ one chunk) at either end
    assert sim <= 2.0 * wall + MAX_LAG_S
    if overruns == 0:
        assert sim >= 2.0 * wall - MAX_LAG_S - CHUNK_S
    print(f"speed 2: {sim:.2f} simulated s in {wall:.2f} wall s, {overruns} overruns")


@pytest.mark.parametrize("speed", [200.0, 1e9])
def test_real_time_pacing_beyond_the_cpu_still_advances(vehicle, speed):
    """Both speeds are beyond what one core steps (~20x real time): turns are overruns,
    which drop the lag beyond MAX_LAG_S and still step CHUNK_S. Re-anchoring with no step
    froze the vehicle at t = 0 whenever a turn took more than MAX_LAG_S / speed of wall
    time (2.5 us at 1e5: mostly; 0.25 ns at 1e9: always). ``mcopter-sim`` refuses
    ``--speed`` above 1000; SimServer takes any finite speed."""
    core = VehicleCore(vehicle)
    with serve(core, speed=speed) as (server, _client):
        # reads in this order: an overrun counted after over0 stepped after t0, and every
        # one counted before the final read of overruns but the last has stepped by the
        # time the clock is read; the wall is read around the clock
        wall0 = time.monotonic()
        t0 = core.t_s
        over0 = server.overruns
        deadline = wall0 + 30.0  # a loaded machine gives the server fewer turns: wait for them
        while server.overruns - over0 <= 10 and time.monotonic() < deadline:
            time.sleep(0.05)
        overruns = server.overruns - over0
        sim = core.t_s - t0
        wall = time.monotonic() - wall0
    print(f"speed {speed:g}: {sim:.2f} simulated s in {wall:.2f} wall s, {overruns} overruns")
    assert overruns > 10
    # every overrun turn still stepped a CHUNK_S (the frozen vehicle stepped none), however
    # few turns the machine's load left the server; and never faster than the wall allows
    assert (overruns - 1) * CHUNK_S - 1e-9 <= sim <= speed * wall + 0.25  # 1e-9: sums of dt


def test_sim_ctrl_hz_param_set_must_divide_the_physics_rate(vehicle):
    core = VehicleCore(vehicle)  # 1 kHz physics
    with serve(core, lockstep=True) as (_server, client):
        client.wait("HEARTBEAT", 5.0)
        values = []
        for hz in (333.0, 500.0):
            client.mav.param_set_send(1, 1, b"SIM_CTRL_HZ", hz, M.MAV_PARAM_TYPE_REAL32)
            values.append(client.wait("PARAM_VALUE", 3.0, lambda m: m.param_id == "SIM_CTRL_HZ"))
    assert [m.param_value for m in values] == [250.0, 500.0]  # 333 refused: 3.003 steps
    assert core.counters.range == 1 and core.control_period_s == 0.002


def test_garbage_datagrams_do_not_stop_the_vehicle(vehicle):
    core = VehicleCore(vehicle)
    with serve(core) as (server, client):
        client.wait("HEARTBEAT", 5.0)
        sim_addr = next(iter(client.conn.clients))
        tx = M.MAVLink(None, srcSystem=255, srcComponent=190)
        good = bytes(tx.set_attitude_target_encode(0, 1, 1, 7, [1, 0, 0, 0], 0, 0, 0, 0.5).pack(tx))
        bad_crc = bytearray(good)
        bad_crc[-2] ^= 0x5A
        unknown = bytearray(good)
        unknown[7:10] = (0xF0, 0xFF, 0x00)
        nan = bytes(
            tx.set_attitude_target_encode(0, 1, 1, 7, [math.nan] * 4, 0, 0, 0, 0.5).pack(tx)
        )
        rng = np.random.default_rng(7)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as raw:
            for k in range(300):
                size = int(rng.integers(1, 300))
                raw.sendto(rng.integers(0, 256, size, dtype=np.uint8).tobytes(), sim_addr)
                if k % 50 == 0:
                    for frame in (bytes(bad_crc), good[:20], bytes(unknown), nan, b"\xfd" * 7):
                        raw.sendto(frame, sim_addr)
                if k % 10 == 9:
                    time.sleep(0.002)  # UDP: do not overflow the receive buffer
        client.wait("HEARTBEAT", 2.5)  # the flood has been read by now
        assert server.running, server.error
        a = client.command(400, 1, target=(3, 1), timeout_s=5.0)
        assert a.result == M.MAV_RESULT_FAILED, core.counters  # for another system: NACKed
        assert client.command(511, M.MAVLINK_MSG_ID_ATTITUDE, 20000).result == 0
        assert client.wait("HEARTBEAT", 2.5).get_srcSystem() == 1
        errs = {n: as_int(client.param(n).param_value) for n in
                ("SIM_ERR_CRC", "SIM_ERR_PREFIX", "SIM_ERR_TRUNC", "SIM_ERR_UNKNOWN",
                 "SIM_ERR_NONFIN", "SIM_ERR_TARGET", "SIM_ERR_INTERNAL")}  # fmt: skip
        status = client.wait("SYS_STATUS", 1.0)
    # (UDP may drop a datagram under load; in-process counting is exact, see the core tests)
    assert errs["SIM_ERR_CRC"] >= 5 and errs["SIM_ERR_TRUNC"] >= 5
    assert errs["SIM_ERR_UNKNOWN"] >= 5 and 5 <= errs["SIM_ERR_NONFIN"] <= 6
    assert errs["SIM_ERR_PREFIX"] >= 100 and errs["SIM_ERR_TARGET"] == 1
    assert errs["SIM_ERR_INTERNAL"] == 0 and status.errors_comm > 100
    assert server.error is None


def _mcopter_sim() -> list[str]:
    exe = shutil.which("mcopter-sim", path=os.path.dirname(sys.executable))
    return [exe] if exe else [sys.executable, "-m", "mcopter_sim.cli"]


def test_mcopter_sim_command_as_a_subprocess():
    port = free_udp_port()
    client = MavClient(port)
    cmd = [*_mcopter_sim(), "--mavlink", f"udpout:127.0.0.1:{port}", "--config",
           "configs/paper_quad.yaml", "--personality", "ardupilot", "--lockstep",
           "--param", "GUID_OPTIONS=8"]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        hb = client.wait("HEARTBEAT", 20.0)
        assert (hb.autopilot, hb.custom_mode, hb.type) == (3, 0, M.MAV_TYPE_QUADROTOR)
        assert hb.get_srcSystem() == 1 and hb.get_srcComponent() == 1
        assert client.param("SIM_LOCKSTEP").param_value == 1.0  # ArduPilot: c-cast int
        assert client.param("GUID_TIMEOUT").param_value == 3.0
        assert client.param("GUID_OPTIONS").param_value == 8.0  # --param at boot
        assert client.command(400, 1).result == M.MAV_RESULT_ACCEPTED
        client.wait("HEARTBEAT", 2.5, lambda m: m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)
        client.close()
    assert proc.returncode == 0
    assert "ardupilot vehicle paper_quad" in err and "stopped at t =" in err


@pytest.mark.parametrize(
    ("bad_arg", "reason"),
    [
        ("config", "mass_kg"),
        ("param", "COM_OF_LOSS_T"),
        ("lockstep_timeout", "lockstep timeout must be a positive number, got -1.0"),
        ("speed", "--speed must be > 0 (got nan)"),
        ("port", "--mavlink 'udpout:127.0.0.1:99999': port 99999 out of range 0-65535"),
        ("scheme", "--mavlink 'bogus:foo': expected udpin:HOST:PORT, udpout:HOST:PORT, tcp:"),
        ("no_host", "--mavlink 'udpin:14540': expected udpin:HOST:PORT"),
        ("baud", "--mavlink '/dev/ttyUSB0,fast': expected "),
        ("rate_zero", "--rate must be within 1-5000 Hz like SIM_CTRL_HZ (got 0)"),
        ("rate_negative", "--rate must be within 1-5000 Hz like SIM_CTRL_HZ (got -3)"),
        ("rate_nan", "--rate must be within 1-5000 Hz like SIM_CTRL_HZ (got nan)"),
        ("rate_inf", "--rate must be within 1-5000 Hz like SIM_CTRL_HZ (got inf)"),
        ("speed_large", "--speed must be at most 1000 (got 100000)"),
        ("physics_rate", "--physics-rate must be within 100-20000 Hz (got 1e+09)"),
        ("duration", "--duration must be a finite number of seconds > 0 (got -1)"),
        ("physics_multiple", "physics rate (333 Hz) must be a whole multiple of the lockstep "
         "control rate (250 Hz"),
        ("ctrl_hz_multiple", "physics rate (1000 Hz) must be a whole multiple of the lockstep "
         "control rate (300 Hz"),
    ],
)  # fmt: skip
def test_mcopter_sim_bad_input_is_one_line_exit_2(tmp_path, bad_arg, reason):
    bad = tmp_path / "bad.yaml"
    bad.write_text("vehicle: {mass_kg: -1}\n")
    cfg = ["--config", "configs/paper_quad.yaml"]
    good = [*cfg, "--mavlink", "udpin:127.0.0.1:0"]
    args = {
        "config": ["--config", str(bad)],
        "param": [*good, "--param", "COM_OF_LOSS_T=-5"],
        "lockstep_timeout": [*good, "--lockstep", "--lockstep-timeout", "-1"],
        "speed": [*good, "--speed", "nan"],
        "port": [*cfg, "--mavlink", "udpout:127.0.0.1:99999", "--duration", "0.1"],
        "scheme": [*cfg, "--mavlink", "bogus:foo"],
        "no_host": [*cfg, "--mavlink", "udpin:14540"],
        "baud": [*cfg, "--mavlink", "/dev/ttyUSB0,fast"],
        "rate_zero": [*good, "--lockstep", "--rate", "0"],
        "rate_negative": [*good, "--lockstep", "--rate", "-3"],
        "rate_nan": [*good, "--lockstep", "--rate", "nan"],
        "rate_inf": [*good, "--lockstep", "--rate", "inf"],
        "speed_large": [*good, "--speed", "1e5", "--duration", "2"],
        "physics_rate": [*good, "--physics-rate", "1e9"],
        "duration": [*good, "--duration", "-1"],
        "physics_multiple": [*good, "--lockstep", "--physics-rate", "333"],
        "ctrl_hz_multiple": [*good, "--lockstep", "--param", "SIM_CTRL_HZ=300"],
    }[bad_arg]
    res = subprocess.run([*_mcopter_sim(), *args], capture_output=True, text=True, timeout=60)
    assert res.returncode == 2
    assert res.stderr.startswith("mcopter-sim: error: ") and "Traceback" not in res.stderr
    assert reason in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "conn",
    ["udpin:127.0.0.1:0", "udp:0.0.0.0:14540", "udpout:127.0.0.1:14540", "tcp:localhost:5760",
     "tcpin:0.0.0.0:5760", "/dev/ttyUSB0", "/dev/serial/by-id/usb-Hex_ProfiCNC,921600"],
)  # fmt: skip
def test_mcopter_sim_accepts_the_connection_forms(conn):
    from mcopter_sim.cli import check_connection

    assert check_connection(conn) is None
