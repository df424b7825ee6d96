"""Loopback SITL: the offboard process against the real ``mcopter-sim`` subprocess on
127.0.0.1 (free ports): the paper scenario in every output mode against the in-process
result, PX4 and ArduPilot personalities, link loss, stale state, Ctrl-C landing."""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from test_offboard_support import free_udp_port

from mcopter_offboard.commands import demo
from mcopter_offboard.config import load_scenario, load_vehicle_file
from mcopter_offboard.config.mission import MissionConfig, load_mission
from mcopter_offboard.control.registry import make_controller
from mcopter_offboard.offboard import errors
from mcopter_offboard.offboard.errors import VehicleRefusedError
from mcopter_offboard.offboard.link.mav import mavlink, mavutil
from mcopter_offboard.offboard.mission.flight import FlyOptions
from mcopter_offboard.offboard.mission.session import fly_on_link, open_link
from mcopter_offboard.offboard.phase import Phase

ROOT = Path(__file__).resolve().parents[1]
VEHICLE_PATH = ROOT / "configs/paper_quad.yaml"
VEHICLE = load_vehicle_file(VEHICLE_PATH)
CONTROLLER = "motor_sta"
EXE = str(Path(sys.executable).with_name("mcopter-offboard"))


@contextlib.contextmanager
def simulator(conn: str, *extra: str, personality: str = "px4") -> Iterator[subprocess.Popen]:
    """``mcopter-sim`` (lockstep) as a subprocess on ``conn``; always stopped."""
    cmd = [
        sys.executable, "-m", "mcopter_sim.cli", "--mavlink", conn, "--config",
        str(VEHICLE_PATH), "--personality", personality, "--lockstep", "--quiet", *extra,
    ]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=ROOT)
    try:
        yield proc
    finally:
        demo.stop_simulator(proc)


def hover_mission(seconds: float = 3.0, **safety: object) -> MissionConfig:
    return MissionConfig.model_validate(
        {
            "name": "sitl_hover",
            "takeoff": {"climb_speed_m_s": 1.0, "settle_s": 0.5},
            "trajectory": {"kind": "hover", "position_m": [0.0, 0.0, 1.0]},
            "trajectory_duration_s": seconds,
            "land": {"descent_speed_m_s": 1.0},
            "safety": {
                "geofence": {"min_m": [-2, -2, -1], "max_m": [2, 2, 3]},
                # lockstep: a loaded machine may stall either process (demo's limits)
                "max_state_age_s": demo.LOCKSTEP_STATE_AGE_S,
                "max_link_latency_s": demo.LOCKSTEP_LINK_LATENCY_S,
                **safety,
            },
            "offboard": {"heartbeat_timeout_s": 15.0},
        }
    )


def options(log_dir: Path, **over: object) -> FlyOptions:
    base = {"arm": True, "log_dir": log_dir, "install_signal_handlers": False}
    base.update(over)
    return FlyOptions(**base)


# -- the paper scenario in every output mode ----------------------------------------------------
@pytest.fixture(scope="module")
def in_process() -> dict:
    from mcopter_offboard.harness import run_closed_loop
    from mcopter_offboard.metrics import compute_metrics

    scenario = load_scenario(demo.SCENARIO)
    log = run_closed_loop(VEHICLE, scenario, make_controller(CONTROLLER, VEHICLE))
    return compute_metrics(log).to_json_dict()


@pytest.mark.parametrize("output", ["attitude", "rates", "thrust_torque", "rotors"])
def test_paper_scenario_over_mavlink(output: str, in_process: dict, tmp_path: Path) -> None:
    start = 8.0  # vehicle time of the trajectory start: set-up and take-off take about 6 s
    scenario_file = demo.write_mavlink_scenario(
        load_scenario(demo.SCENARIO), start, tmp_path / "scenario.yaml"
    )
    args = argparse.Namespace(personality="px4", start=start)
    mission = demo.lockstep_mission(load_mission(demo.MISSION))  # as make demo flies it
    row = demo.fly_once(
        output, CONTROLLER, VEHICLE, mission, scenario_file, args, tmp_path, figures=False
    )
    assert row["exit_code"] == 0 and row["outcome"] == "landed", row.get("message")
    m = row["metrics"]
    # the same tracking as in-process, within a small tolerance (same law, same scenario)
    assert m["rmse_position_m"] <= 1.1 * in_process["rmse_position_m"] + 0.0005, row
    assert m["max_error_after_perturbation_m"] <= (
        1.1 * in_process["max_error_after_perturbation_m"] + 0.001
    ), row
    assert m["saturation_fraction"] <= in_process["saturation_fraction"] + 0.01
    assert row["timing"]["state_cycles"] > 0.97 * row["timing"]["cycles"]
    assert row["sim_s"] > 28.0  # 8 s + the 20 s square + landing, on the vehicle clock


STALLED_FLIGHT = """
import argparse, json, sys
from pathlib import Path
from mcopter_offboard.commands import demo
from mcopter_offboard.config import load_scenario, load_vehicle_file
from mcopter_offboard.config.mission import load_mission
tmp = Path(sys.argv[1])
scenario = demo.write_mavlink_scenario(load_scenario(demo.SCENARIO), 8.0, tmp / "s.yaml")
mission = demo.lockstep_mission(load_mission(demo.MISSION))
# a state-age limit under the simulator's 0.5 s lockstep timeout with room for the machine's
# load on top of each 0.15 s stall
mission = mission.model_copy(update={"safety": mission.safety.model_copy(
    update={"max_state_age_s": 0.4})})
row = demo.fly_once("thrust_torque", sys.argv[2], load_vehicle_file(demo.VEHICLE), mission,
                    scenario, argparse.Namespace(personality="px4", start=8.0), tmp,
                    figures=False)
print(json.dumps({k: row.get(k) for k in ("exit_code", "outcome", "message", "metrics", "timing")}))
"""


def test_controller_stalls_do_not_move_the_lockstep_vehicle(in_process: dict, tmp_path: Path):
    """The controller process is stopped (SIGSTOP) for 0.15 s every 0.5 s through the whole
    flight, as a loaded machine may deschedule it: in lockstep the vehicle waits for it (the
    simulator's 0.5 s lockstep timeout exceeds the 0.4 s state-age limit, which leaves room
    for the machine's own load on top of each stall), so the tracking is that of the
    in-process run. With a 0.1 s timeout the vehicle flew on the stale
    setpoint in real time during each stall (39 mm instead of 9 mm after the mass event)."""
    proc = subprocess.Popen(
        [sys.executable, "-c", STALLED_FLIGHT, str(tmp_path), CONTROLLER],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, cwd=ROOT, text=True,
    )  # fmt: skip
    stalls, deadline = 0, time.monotonic() + 120.0
    try:
        time.sleep(1.0)
        while proc.poll() is None and time.monotonic() < deadline:
            os.kill(proc.pid, signal.SIGSTOP)
            time.sleep(0.15)
            os.kill(proc.pid, signal.SIGCONT)
            stalls += 1
            time.sleep(0.5)
        out, _ = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGCONT)
            proc.kill()
            proc.wait()
    row = json.loads(out.strip().splitlines()[-1])
    assert (row["exit_code"], row["outcome"]) == (0, "landed"), row
    assert stalls >= 10  # about 10 s of flight: the trajectory saw several stalls
    m = row["metrics"]
    assert m["rmse_position_m"] <= 1.1 * in_process["rmse_position_m"] + 0.0005, row
    assert m["max_error_after_perturbation_m"] <= (
        1.1 * in_process["max_error_after_perturbation_m"] + 0.001
    ), row


# -- personalities -------------------------------------------------------------------------------
def _set_param(port: int, name: str, value: float) -> None:
    """PARAM_SET through a second client of a simulator that listens on ``port``."""
    client = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=250)
    try:
        deadline = time.monotonic() + 15.0
        while time.monotonic() < deadline:
            client.mav.param_set_send(1, 1, name.encode(), value, mavlink.MAV_PARAM_TYPE_INT32)
            m = client.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.3)
            if m is not None and m.param_id == name and m.param_value == value:
                return
        raise AssertionError(f"{name} not set")
    finally:
        client.close()


def test_ardupilot_refused_until_guid_options_bit_3(tmp_path: Path) -> None:
    port = free_udp_port()
    # sysid 250 is the test's own second client (it sets GUID_OPTIONS): allowed by name,
    # as mcopter-sim obeys only its first talker otherwise
    with simulator(f"udpin:127.0.0.1:{port}", "--allow-sysid", "255,250", personality="ardupilot"):
        link = open_link(f"udpout:127.0.0.1:{port}", signing_key=None, log_dir=None)
        with pytest.raises(VehicleRefusedError, match=r"GUID_OPTIONS = 0 lacks bit 3"):
            fly_on_link(link, VEHICLE, hover_mission(), make_controller(CONTROLLER, VEHICLE),
                        options(tmp_path / "refused"))  # fmt: skip
        _set_param(port, "GUID_OPTIONS", 8)
        link = open_link(f"udpout:127.0.0.1:{port}", signing_key=None, log_dir=tmp_path / "ok")
        r = fly_on_link(link, VEHICLE, hover_mission(), make_controller(CONTROLLER, VEHICLE),
                        options(tmp_path / "ok", output="rates"))  # fmt: skip
    assert (r.exit_code, r.outcome) == (0, "landed"), r.message
    assert r.meta["autopilot"] == "ArduPilot"
    # linear thrust input: T_max = m g / MOT_THST_HOVER (the simulator's true hover thrust)
    assert r.meta["thrust_model"]["max_thrust_n"] == pytest.approx(VEHICLE.vehicle.max_thrust_n)
    modes = _tlog(tmp_path / "ok", "HEARTBEAT", lambda m: m.autopilot == 3)
    assert 20 in {m.custom_mode for m in modes}  # GUIDED_NOGPS
    assert not modes[-1].base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED


def test_px4_offboard_hover_tracks_and_lands(tmp_path: Path) -> None:
    link = open_link("udpin:127.0.0.1:0", signing_key=None, log_dir=tmp_path)
    with simulator(f"udpout:127.0.0.1:{link.local_address[1]}"):
        r = fly_on_link(link, VEHICLE, hover_mission(), make_controller(CONTROLLER, VEHICLE),
                        options(tmp_path))  # fmt: skip
    assert (r.exit_code, r.outcome) == (0, "landed"), r.message
    c = r.columns
    hold = (c["phase"] == Phase.TRAJECTORY) & (c["trigger"] == 0)
    assert abs(c["p_enu"][hold][:, 2] - 1.0).max() < 0.01
    beats = _tlog(tmp_path, "HEARTBEAT", lambda m: m.autopilot == 12)
    assert 6 << 16 in {m.custom_mode for m in beats}  # OFFBOARD
    assert not beats[-1].base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    first_sp = _tlog(tmp_path, "SET_ATTITUDE_TARGET")[0]._timestamp
    mode_cmd = _tlog(tmp_path, "COMMAND_LONG", lambda m: m.command == 176)[0]._timestamp
    assert mode_cmd - first_sp > 0.1  # streamed before asking (>= 1 s of vehicle time)


# -- failsafes -------------------------------------------------------------------------------------
def _during_trajectory(flight_columns_getter, action, t_traj: float = 1.0) -> threading.Thread:
    def watch() -> None:
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline:
            if flight_columns_getter() >= t_traj:
                action()
                return
            time.sleep(0.005)

    th = threading.Thread(target=watch, daemon=True)
    th.start()
    return th


class _Progress:
    """Trajectory time seen through FlyOptions.progress (a fraction of the plan)."""

    def __init__(self) -> None:
        self.phase = ""
        self.fraction = 0.0

    def __call__(self, fraction: float, phase: str) -> None:
        self.fraction, self.phase = fraction, phase

    def in_trajectory(self) -> float:
        return 1.0 if self.phase == "TRAJECTORY" else 0.0


def test_link_loss_stops_streaming_and_exits_3(tmp_path: Path) -> None:
    link = open_link("udpin:127.0.0.1:0", signing_key=None, log_dir=tmp_path)
    progress = _Progress()
    with simulator(f"udpout:127.0.0.1:{link.local_address[1]}") as sim:
        killed: dict[str, float] = {}

        def kill() -> None:
            killed["t"], killed["wall"] = time.monotonic(), time.time()
            sim.kill()

        _during_trajectory(progress.in_trajectory, kill)
        r = fly_on_link(link, VEHICLE, hover_mission(10.0, link_timeout_s=1.0),
                        make_controller(CONTROLLER, VEHICLE),
                        options(tmp_path, progress=progress))  # fmt: skip
        returned = time.monotonic()
    assert r.exit_code == errors.EXIT_LINK_LOST and "link lost" in r.message
    # not before link_timeout_s (1 s); the upper bound leaves room for a loaded machine
    assert 0.9 < returned - killed["t"] < 5.0
    sent = _tlog(tmp_path, "SET_ATTITUDE_TARGET")
    # streaming stopped when fly gave up (it returned at once after)
    assert sent[-1]._timestamp <= killed["wall"] + (returned - killed["t"])


def test_stale_state_hands_the_landing_to_px4(tmp_path: Path) -> None:
    """The vehicle stops ODOMETRY (SET_MESSAGE_INTERVAL -1 from a second client) but keeps
    its HEARTBEAT: level hold on the hover-thrust estimate, then NAV_LAND, then disarm."""
    port = free_udp_port()
    progress = _Progress()
    with simulator(f"udpin:127.0.0.1:{port}", "--allow-sysid", "255,250"):  # 250: the test
        link = open_link(f"udpout:127.0.0.1:{port}", signing_key=None, log_dir=tmp_path)
        client = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=250)

        def stop_odometry() -> None:
            odometry = mavlink.MAVLINK_MSG_ID_ODOMETRY
            client.mav.command_long_send(
                1, 1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0, odometry, -1, 0, 0, 0, 0, 0
            )

        _during_trajectory(progress.in_trajectory, stop_odometry)
        try:
            r = fly_on_link(link, VEHICLE, hover_mission(10.0, max_state_age_s=0.1),
                            make_controller(CONTROLLER, VEHICLE),
                            options(tmp_path, progress=progress))  # fmt: skip
        finally:
            client.close()
    assert r.exit_code == errors.EXIT_AUTOPILOT_LAND and "stale" in r.message, r.message
    c = r.columns
    blind = c["phase"] == Phase.BLIND_HOLD
    assert blind.any() and c["phase"][-1] == Phase.DONE
    first = int(np.argmax(blind))
    assert c["state_age_s"][first] > 0.1 and c["state_age_s"][first - 1] <= 0.1
    # the open-loop hold: level attitude, the hover-thrust estimate (sim: MPC_THR_HOVER 0.4976)
    np.testing.assert_allclose(c["out_q_enu_flu"][blind][:, 1:3], 0.0, atol=1e-12)
    assert np.nanmedian(c["out_thrust_norm"][blind]) == pytest.approx(0.4976, abs=0.01)
    assert _tlog(tmp_path, "COMMAND_LONG", lambda m: m.command == mavlink.MAV_CMD_NAV_LAND)
    beats = _tlog(tmp_path, "HEARTBEAT", lambda m: m.autopilot == 12)
    assert (4 << 16) | (6 << 24) in {m.custom_mode for m in beats}  # AUTO.LAND
    assert not beats[-1].base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED


def test_ctrl_c_lands_and_disarms(tmp_path: Path) -> None:
    mission = tmp_path / "hover.yaml"
    mission.write_text(
        "name: sitl_hover\ntakeoff: {climb_speed_m_s: 1.0, settle_s: 0.5}\n"
        "trajectory: {kind: hover, position_m: [0, 0, 1]}\ntrajectory_duration_s: 30\n"
        "land: {descent_speed_m_s: 1.0}\n"
        "safety: {geofence: {min_m: [-2, -2, -1], max_m: [2, 2, 3]}, "
        f"max_state_age_s: {demo.LOCKSTEP_STATE_AGE_S}, "
        f"max_link_latency_s: {demo.LOCKSTEP_LINK_LATENCY_S}}}\n"
    )
    port = free_udp_port()
    log = tmp_path / "log"
    with simulator(f"udpout:127.0.0.1:{port}"):
        proc = subprocess.Popen(
            [EXE, "fly", "--connect", f"udpin:127.0.0.1:{port}", "--config", str(VEHICLE_PATH),
             "--mission", str(mission), "--controller", CONTROLLER, "--arm", "--log", str(log)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL,
        )  # fmt: skip
        try:
            deadline = time.monotonic() + 60.0
            while time.monotonic() < deadline and "taking off" not in _peek(proc):
                time.sleep(0.05)
            time.sleep(4.0)  # airborne, in the 30 s hover
            proc.send_signal(signal.SIGINT)
            _, rest = proc.communicate(timeout=60.0)
            err = _stderr_seen.pop(proc.pid, "") + rest
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    assert proc.returncode == errors.EXIT_SIGINT, err
    assert "SIGINT: landing here" in err and "landed and disarmed" in err
    assert "Traceback" not in err
    beats = _tlog(log, "HEARTBEAT", lambda m: m.autopilot == 12)
    assert not beats[-1].base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    disarm = _tlog(log, "COMMAND_LONG", lambda m: m.command == 400 and m.param1 == 0.0)
    assert disarm
    z = [m.z for m in _tlog(log, "ODOMETRY")]
    assert min(z) < -0.9 and abs(z[-1]) < 0.02  # flew at 1 m (NED z up is negative), landed


_stderr_seen: dict[int, str] = {}


def _peek(proc: subprocess.Popen) -> str:
    """Read what the fly process has written to stderr so far (non-blocking)."""
    import fcntl

    fd = proc.stderr.fileno()
    flags = fcntl.fcntl(fd, fcntl.F_GETFL)
    fcntl.fcntl(fd, fcntl.F_SETFL, flags | os.O_NONBLOCK)
    try:
        chunk = proc.stderr.read() or ""
    except (BlockingIOError, TypeError):
        chunk = ""
    finally:
        fcntl.fcntl(fd, fcntl.F_SETFL, flags)
    _stderr_seen[proc.pid] = _stderr_seen.get(proc.pid, "") + chunk
    return _stderr_seen[proc.pid]


def _tlog(log_dir: Path, kind: str, keep=lambda m: True) -> list:
    reader = mavutil.mavlink_connection(str(log_dir / "mavlink.tlog"))
    out = []
    while (m := reader.recv_match(type=kind)) is not None:
        if keep(m):
            out.append(m)
    reader.close()
    return out
