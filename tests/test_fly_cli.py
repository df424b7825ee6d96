"""``mcopter-offboard fly`` as a user runs it (a subprocess): clear errors, exit codes, no
traceback; a flight against the scripted vehicle; Ctrl-C lands."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from test_offboard_support import FakeVehicle, free_udp_port

from mcopter_offboard.offboard.log.flightlog import RENAMED

ROOT = Path(__file__).resolve().parents[1]
EXE = str(Path(sys.executable).with_name("mcopter-offboard"))
VEHICLE = str(ROOT / "configs/paper_quad.yaml")
SHORT = """name: short
takeoff: {climb_speed_m_s: 1.0, settle_s: 0.3}
trajectory: {kind: hover, position_m: [0, 0, 1]}
trajectory_duration_s: DURATION
land: {descent_speed_m_s: 1.0}
safety:
  geofence: {min_m: [-2, -2, -1], max_m: [2, 2, 3]}
  max_state_age_s: 0.3
offboard: {heartbeat_timeout_s: 1.0}
"""


def _mission(tmp_path: Path, duration: float = 1.5) -> str:
    path = tmp_path / "short.yaml"
    path.write_text(SHORT.replace("DURATION", str(duration)))
    return str(path)


def _fly(*args: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        [EXE, "fly", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        stdin=subprocess.DEVNULL,
    )


def _assert_clean_error(p: subprocess.CompletedProcess, code: int, pattern: str) -> None:
    assert p.returncode == code, p.stderr
    assert "Traceback" not in p.stderr and "Traceback" not in p.stdout
    assert pattern in p.stderr


def test_bad_connection_string(tmp_path: Path) -> None:
    p = _fly("--connect", "udpin:nowhere", "--config", VEHICLE, "--mission", _mission(tmp_path))
    _assert_clean_error(p, 2, "bad connection string 'udpin:nowhere'")


def test_bad_yaml_names_file_and_key(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(SHORT.replace("DURATION", "-1"))
    p = _fly("--connect", "udpin:127.0.0.1:0", "--config", VEHICLE, "--mission", str(bad))
    _assert_clean_error(p, 2, "bad.yaml: trajectory_duration_s:")
    broken = tmp_path / "broken.yaml"
    broken.write_text("name: [unclosed\n")
    p = _fly("--connect", "udpin:127.0.0.1:0", "--config", VEHICLE, "--mission", str(broken))
    _assert_clean_error(p, 2, "broken.yaml: invalid YAML at line")


def test_vehicle_that_never_answers(tmp_path: Path) -> None:
    port = free_udp_port()
    t0 = time.monotonic()
    p = _fly("--connect", f"udpin:127.0.0.1:{port}", "--config", VEHICLE, "--mission",
             _mission(tmp_path), "--arm", "--controller", "se3")  # fmt: skip
    _assert_clean_error(p, 2, f"no HEARTBEAT from a vehicle on udpin:127.0.0.1:{port} within 1 s")
    assert time.monotonic() - t0 < 20.0


def test_unknown_controller_and_bad_rate(tmp_path: Path) -> None:
    m = _mission(tmp_path)
    p = _fly("--connect", "udpin:127.0.0.1:0", "--config", VEHICLE, "--mission", m,
             "--controller", "nope")  # fmt: skip
    _assert_clean_error(p, 2, "unknown controller 'nope'")
    p = _fly("--connect", "udpin:127.0.0.1:0", "--config", VEHICLE, "--mission", m,
             "--controller", "se3", "--rate", "0")  # fmt: skip
    _assert_clean_error(p, 2, "--rate 0: must be within")


def test_without_arm_and_without_a_terminal_nothing_is_armed(tmp_path: Path) -> None:
    port = free_udp_port()
    fake = FakeVehicle(port)
    fake.start()
    try:
        p = _fly("--connect", f"udpin:127.0.0.1:{port}", "--config", VEHICLE, "--mission",
                 _mission(tmp_path), "--controller", "se3")  # fmt: skip
    finally:
        fake.stop()
    _assert_clean_error(p, 2, "arming not confirmed: pass --arm")
    assert fake.rec.setpoints == [] and not fake.armed


#: today's setpoint columns -> their names before the shared log schema
RENAMED_BACK = {new: old for old, new in RENAMED.items()}


def test_fly_against_the_scripted_vehicle_then_plot(tmp_path: Path) -> None:
    port = free_udp_port()
    fake = FakeVehicle(port)
    fake.start()
    log = tmp_path / "log"
    try:
        p = _fly("--connect", f"udpin:127.0.0.1:{port}", "--config", VEHICLE, "--mission",
                 _mission(tmp_path, duration=3.0), "--controller", "se3", "--arm", "--log",
                 str(log))  # fmt: skip
    finally:
        fake.stop()
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("landed (exit 0)")
    assert (log / "mavlink.tlog").stat().st_size > 10_000
    assert (log / "flight.npz").exists() and (log / "meta.json").exists()
    assert not fake.armed and fake.p[2] == 0.0
    plot = subprocess.run([EXE, "plot", str(log)], capture_output=True, text=True, timeout=120)
    assert plot.returncode == 0, plot.stderr
    pngs = sorted(f.name for f in log.glob("*.png"))
    assert len(pngs) == 6 and "fig4_position.png" in pngs and "fig8_loop_timing.png" in pngs
    metrics = json.loads((log / "metrics.json").read_text())
    with np.load(log / "flight.npz") as c:
        # the plot window of commands/plot.py (_window): t_traj in [0, duration + 1e-9]
        rows = (c["trigger"] == 0) & (c["t_traj_s"] >= 2.0) & (c["t_traj_s"] <= 3.0 + 1e-9)
        err = np.linalg.norm(c["p_enu"][rows] - c["ref_p_enu"][rows], axis=1)
    assert metrics["rmse_position_m"] == pytest.approx(float(np.sqrt(np.mean(err**2))), rel=1e-9)
    assert metrics["rmse_position_m"] < 0.01
    with np.load(log / "flight.npz") as c:  # the shared schema's setpoint and diagnostics
        assert {"cmd_thrust_n", "cmd_rotor_speeds_rad_s", "saturated"} <= set(c.files)
        assert not any(name.startswith("sp_") for name in c.files)
        assert any(name.startswith("diag_") for name in c.files)
        old = {RENAMED_BACK.get(name, name): c[name] for name in c.files}
    legacy = tmp_path / "legacy"  # a log written before the shared schema: sp_* columns
    legacy.mkdir()
    np.savez_compressed(legacy / "flight.npz", **old)
    (legacy / "meta.json").write_text((log / "meta.json").read_text())
    plot = subprocess.run([EXE, "plot", str(legacy)], capture_output=True, text=True, timeout=120)
    assert plot.returncode == 0, plot.stderr
    assert json.loads((legacy / "metrics.json").read_text()) == metrics
    bad = tmp_path / "bad_scenario.yaml"
    bad.write_text("name: x\nduration_s: -1\n")
    p = subprocess.run([EXE, "plot", str(log), "--scenario", str(bad)], capture_output=True,
                       text=True, timeout=120)  # fmt: skip
    _assert_clean_error(p, 2, "bad_scenario.yaml: duration_s:")


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGTERM, 143)])  # SIGINT: test_offboard_sitl
def test_signal_lands_and_disarms(tmp_path: Path, sig: int, code: int) -> None:
    port = free_udp_port()
    fake = FakeVehicle(port)
    fake.start()
    proc = subprocess.Popen(
        [EXE, "fly", "--connect", f"udpin:127.0.0.1:{port}", "--config", VEHICLE, "--mission",
         _mission(tmp_path, duration=30.0), "--controller", "se3", "--arm"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline and not (fake.armed and fake.p[2] > 0.95):
            time.sleep(0.01)
        assert fake.armed and fake.p[2] > 0.95
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=30.0)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        fake.stop()
    assert proc.returncode == code, err
    assert "landed and disarmed" in err and "Traceback" not in err
    assert not fake.armed and fake.p[2] == 0.0


def test_log_dir_that_cannot_be_created(tmp_path: Path) -> None:
    """--log under a regular file fails on every OS and user (root included), before any
    connection is opened: one line, exit 2, nothing created."""
    afile = tmp_path / "file"
    afile.write_text("")
    bad = afile / "sub"
    port = free_udp_port()
    p = _fly("--connect", f"udpin:127.0.0.1:{port}", "--config", VEHICLE, "--mission",
             _mission(tmp_path), "--controller", "se3", "--arm", "--log", str(bad))  # fmt: skip
    _assert_clean_error(p, 2, f"mcopter-offboard: error: --log {bad}: cannot create (")
    assert p.stderr.count("\n") == 1 and "no HEARTBEAT" not in p.stderr
    p = _fly("--connect", f"udpin:127.0.0.1:{port}", "--config", VEHICLE, "--mission",
             _mission(tmp_path), "--controller", "se3", "--log", str(afile))  # fmt: skip
    _assert_clean_error(p, 2, f"--log {afile}: cannot create (exists and is not a directory)")
    assert afile.is_file() and afile.read_text() == ""


def test_open_link_with_an_unwritable_log_dir_raises_link_error(tmp_path: Path) -> None:
    from mcopter_offboard.offboard.errors import EXIT_SETUP, LinkError
    from mcopter_offboard.offboard.mission.session import open_link

    afile = tmp_path / "file"
    afile.write_text("")
    with pytest.raises(LinkError, match=r"cannot write mavlink\.tlog \(") as info:
        open_link("udpin:127.0.0.1:0", signing_key=None, log_dir=afile / "sub")
    assert str(info.value).startswith(f"log directory {afile / 'sub'}: ")
    assert info.value.exit_code == EXIT_SETUP


@pytest.mark.parametrize("sysid", ["300", "0", "-1", "256"])
def test_target_system_out_of_range(tmp_path: Path, sysid: str) -> None:
    p = _fly("--connect", f"udpin:127.0.0.1:{free_udp_port()}", "--config", VEHICLE,
             "--mission", _mission(tmp_path), "--target-system", sysid)  # fmt: skip
    _assert_clean_error(
        p, 2, f"mcopter-offboard: error: --target-system {sysid}: must be a MAVLink system id, "
        "1 .. 255\n",
    )  # fmt: skip


@pytest.mark.parametrize("option", ["--log", "--config", "--mission", "--px4-events"])
def test_empty_path_is_refused_in_one_line(tmp_path: Path, option: str) -> None:
    """``--log ''`` wrote into the current directory; an empty path is now a usage error."""
    args = {"--connect": "udpin:127.0.0.1:0", "--config": VEHICLE,
            "--mission": _mission(tmp_path), option: ""}  # fmt: skip
    p = _fly(*[x for kv in args.items() for x in kv])
    _assert_clean_error(
        p, 2, f"mcopter-offboard: error: argument {option}: an empty path (give a file or "
        "directory name) (see mcopter-offboard fly --help)\n",
    )  # fmt: skip
    assert p.stderr.count("\n") == 1 and p.stdout == ""


@pytest.mark.parametrize(
    ("args", "reason"),
    [
        ([], "the following arguments are required: --connect, --config, --mission"),
        (["--connect", "udpin:127.0.0.1:0", "--config", VEHICLE, "--mission", "m.yaml",
          "--output", "nope"], "argument --output: invalid choice: 'nope'"),
        (["--connect", "udpin:127.0.0.1:0", "--config", VEHICLE, "--mission", "m.yaml",
          "--rate", "fast"], "argument --rate: invalid float value: 'fast'"),
        (["--connect", "udpin:127.0.0.1:0", "--config", VEHICLE, "--mission", "m.yaml",
          "--bogus"], "unrecognized arguments: --bogus"),
    ],
)  # fmt: skip
def test_argparse_errors_are_one_line(args: list[str], reason: str) -> None:
    p = _fly(*args)
    assert p.returncode == 2 and p.stdout == ""
    assert p.stderr.count("\n") == 1 and "usage:" not in p.stderr, p.stderr
    assert p.stderr.startswith("mcopter-offboard: error: ") and reason in p.stderr, p.stderr
    assert p.stderr.endswith("--help)\n")


def test_argparse_errors_are_one_line_for_every_sub_command(capsys: pytest.CaptureFixture) -> None:
    from mcopter_offboard.cli import COMMANDS, main

    for argv in (["nope"], *([name, "--no-such-option"] for name in COMMANDS)):
        with pytest.raises(SystemExit) as info:
            main(argv)
        assert info.value.code == 2, argv
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("mcopter-offboard: error: "), (argv, err)
        assert "usage:" not in err
