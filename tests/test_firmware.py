"""Real autopilot firmware in the loop: PX4 SIH and ArduCopter SITL from ../shared/firmware.

Each test starts the firmware through its launcher (a private network namespace: needs
root) with ``tests/firmware_driver.py`` as the command, which runs ``mcopter-offboard fly``
beside a passive monitor link. Asserted: exit codes and outcomes, the tracking error of the
paper square against the autopilot's estimate (the bounds are the autopilot's own position
controller on the same trajectory, docs/firmware.md), the geofence, the landing and disarm
after SIGINT and after SIGKILL under ``--failsafe-land``, a refused arm with PX4's reason.
Skipped, with the reason, where the firmware or root is missing.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mcopter_offboard.offboard.log.flightlog import load_log

ROOT = Path(__file__).resolve().parents[1]
FIRMWARE = ROOT.parent / "shared" / "firmware"
PX4_RUN = FIRMWARE / "px4-sih" / "run"
AP_RUN = FIRMWARE / "arducopter-sitl" / "run"
PX4_EVENTS = FIRMWARE / "px4-sih" / "events" / "all_events.json"
FLY = str(Path(sys.executable).with_name("mcopter-offboard"))
DRIVER = str(ROOT / "tests" / "firmware_driver.py")
MISSION = ROOT / "configs" / "missions" / "paper_square.yaml"
#: RMSE bounds against the autopilot's estimate, t >= 2 s of the trajectory: the autopilot's
#: own position controller flying the same square (bench/anchor.py, docs/firmware.md):
#: ArduCopter 44.9-45.7 mm in 4 runs; PX4 on SIH 366-648 mm in 4 runs (its noise floor)
AP_ANCHOR_RMSE_M = 0.0449
PX4_ANCHOR_RMSE_M = 0.366


def _skip_reason(run: Path) -> str | None:
    if not run.exists():
        return f"{run} absent: no firmware SITL on this machine"
    if os.geteuid() != 0:
        return "the firmware launchers need root for their network namespace"
    return None


def _realtime() -> list[str]:
    """``chrt -f 10``: the launcher, the firmware and fly in the real-time FIFO class, as an
    autopilot and a companion's control loop run on a vehicle. The firmware runs in real time
    (PX4 SIH and ArduCopter SITL step on the wall clock), so on a machine whose cores are
    busy a normal-priority flight queues for the CPU (a CI run at load 13 failed the PX4
    square). Nothing here spins: every process waits on its sockets or timers. Empty where
    chrt is missing or refused (the flight then runs at normal priority)."""
    chrt = shutil.which("chrt")
    if chrt is None or subprocess.run([chrt, "-f", "10", "true"], check=False).returncode:
        return []
    return [chrt, "-f", "10"]


REALTIME = _realtime()

px4 = pytest.mark.skipif(_skip_reason(PX4_RUN) is not None, reason=str(_skip_reason(PX4_RUN)))
ardupilot = pytest.mark.skipif(_skip_reason(AP_RUN) is not None, reason=str(_skip_reason(AP_RUN)))


def _fly(
    tmp_path: Path,
    autopilot: str,
    *,
    output: str = "attitude",
    signal: str = "none",
    params: tuple[str, ...] = (),
    extra: tuple[str, ...] = (),
    limit_s: float = 240.0,
) -> dict:
    """One flight of the paper square; the driver's JSON report plus the flight log."""
    log = tmp_path / "log"
    if autopilot == "px4":
        launcher = [str(PX4_RUN), "--workdir", str(tmp_path / "px4"), "--quiet"]
        connect, monitor = "udpin:127.0.0.1:14540", "udpin:127.0.0.1:14550"
        config = ROOT / "configs" / "px4_sih_quadx.yaml"
    else:
        launcher = [str(AP_RUN), "--workdir", str(tmp_path / "ap"), "--quiet"]
        launcher += ["--param", "GUID_OPTIONS=8"]
        connect, monitor = "tcp:127.0.0.1:5760", "tcp:127.0.0.1:5762"
        config = ROOT / "configs" / "arducopter_sitl_quad.yaml"
    for p in params:
        launcher += ["--param", p]
    fly = [FLY, "fly", "--connect", connect, "--config", str(config), "--mission", str(MISSION)]
    fly += ["--output", output, "--arm", "--log", str(log), *extra]
    driver = [sys.executable, DRIVER, "--monitor", monitor, "--signal", signal]
    driver += ["--limit", str(limit_s), "--"]
    env = dict(os.environ, MCOPTER_PX4_EVENTS=str(PX4_EVENTS))
    done = subprocess.run(
        [*REALTIME, *launcher, "--", *driver, *fly],
        capture_output=True,
        text=True,
        timeout=limit_s + 150.0,
        env=env,
        check=False,
    )
    lines = [ln for ln in done.stdout.splitlines() if ln.startswith("{")]
    assert lines, f"launcher exit {done.returncode}: {done.stderr[-2000:]}"
    report = json.loads(lines[-1])
    if (log / "meta.json").exists():  # after SIGKILL: the chunks up to the kill
        report["columns"], report["meta"] = load_log(log)
    return report


def _tracking_rmse_m(c: dict) -> float:
    """RMSE of the position against the reference over t >= 2 s of the trajectory [m]."""
    rows = (c["phase"] == 5) & (c["trigger"] == 0) & (c["t_traj_s"] >= 2.0)
    err = c["p_enu"][rows] - c["ref_p_enu"][rows]
    return float(np.sqrt(np.mean(np.sum(err**2, axis=1))))


def _inside_fence(c: dict, lo: tuple, hi: tuple) -> bool:
    p = c["p_enu"][np.isfinite(c["p_enu"]).all(axis=1)]
    return bool(np.all(p >= np.asarray(lo)) and np.all(p <= np.asarray(hi)))


FENCE = ((-2.0, -2.0, -1.0), (3.0, 3.0, 3.0))  # configs/missions/paper_square.yaml


def _assert_square_flown(r: dict, anchor_m: float, slack: float) -> float:
    assert r["fly_exit"] == 0, r["fly_stderr"][-2000:]
    assert r["meta"]["outcome"] == "landed" and r["armed_at_end"] is False
    c = r["columns"]
    assert _inside_fence(c, *FENCE)
    rmse = _tracking_rmse_m(c)
    assert rmse <= slack * anchor_m, f"RMSE {rmse * 1e3:.0f} mm"
    return rmse


@px4
@pytest.mark.parametrize("output", ["attitude", "rates"])
def test_px4_sih_flies_the_paper_square(tmp_path: Path, output: str) -> None:
    """Landed, disarmed, inside the fence, RMSE within PX4's own controller's range."""
    r = _fly(tmp_path, "px4", output=output)
    # PX4's own controller: 366 mm at best of 4 runs; its worst 648 mm. The SIH estimate
    # noise makes single runs scatter: at most the anchor's best run x 1.25.
    _assert_square_flown(r, PX4_ANCHOR_RMSE_M, 1.25)
    assert "Disarming denied" not in r["fly_stderr"]


@px4
def test_px4_refused_arm_says_why(tmp_path: Path) -> None:
    """NAV_DLL_ACT = 2 without a GCS: PX4 refuses to arm; fly exits 2 with PX4's reason,
    from its EVENT message (an onboard link gets no STATUSTEXT)."""
    r = _fly(tmp_path, "px4", params=("NAV_DLL_ACT=2",), limit_s=60.0)
    assert r["fly_exit"] == 2
    assert "refused to arm" in r["fly_stderr"]
    assert "No connection to the ground control station" in r["fly_stderr"]


@ardupilot
@pytest.mark.parametrize("output", ["attitude", "rates"])
def test_arducopter_flies_the_paper_square(tmp_path: Path, output: str) -> None:
    """Landed, disarmed, inside the fence, RMSE at most ArduCopter's own controller's."""
    r = _fly(tmp_path, "ardupilot", output=output)
    _assert_square_flown(r, AP_ANCHOR_RMSE_M, 1.0)


BOTH = [pytest.param("px4", marks=px4), pytest.param("ardupilot", marks=ardupilot)]


@pytest.mark.parametrize("autopilot", BOTH)
def test_sigint_mid_flight_lands_and_disarms(tmp_path: Path, autopilot: str) -> None:
    r = _fly(tmp_path, autopilot, signal="SIGINT")
    assert r["signalled"] and r["fly_exit"] == 130, r["fly_stderr"][-2000:]
    assert "landed and disarmed" in r["fly_stderr"] and r["armed_at_end"] is False


@pytest.mark.parametrize("autopilot", BOTH)
def test_sigkill_mid_flight_the_failsafe_lands(tmp_path: Path, autopilot: str) -> None:
    """fly --failsafe-land killed: PX4's offboard loss (COM_OBL_RC_ACT = 4) or ArduPilot's
    GCS failsafe (FS_GCS_ENABLE = 5) lands it."""
    r = _fly(tmp_path, autopilot, signal="SIGKILL", extra=("--failsafe-land",))
    assert r["signalled"]
    assert r["disarmed_after_signal_s"] is not None, "still armed 60 s after the kill"
    assert r["disarmed_after_signal_s"] <= 60.0 and r["armed_at_end"] is False


def _probe_firmware(tmp_path: Path, autopilot: str) -> dict:
    """``firmware_driver.py --probe`` inside the firmware's launcher."""
    if autopilot == "px4":
        launcher = [str(PX4_RUN), "--workdir", str(tmp_path / "px4"), "--quiet"]
        connect = "udpin:127.0.0.1:14540"
    else:
        launcher = [str(AP_RUN), "--workdir", str(tmp_path / "ap"), "--quiet"]
        connect = "tcp:127.0.0.1:5760"
    done = subprocess.run(
        [*REALTIME, *launcher, "--", sys.executable, DRIVER, "--probe", connect],
        capture_output=True, text=True, timeout=240.0, check=False,
    )  # fmt: skip
    lines = [ln for ln in done.stdout.splitlines() if ln.startswith("{")]
    assert lines, f"launcher exit {done.returncode}: {done.stderr[-2000:]}"
    return json.loads(lines[-1])


def _probe_sim(autopilot: str) -> dict:
    """The same probe against ``mcopter-sim --firmware`` with the autopilot's vehicle file."""
    from mavclient import free_udp_port

    port = free_udp_port()
    config = "px4_sih_quadx" if autopilot == "px4" else "arducopter_sitl_quad"
    sim = [str(Path(sys.executable).with_name("mcopter-sim")), "--firmware", "--quiet"]
    sim += ["--mavlink", f"udpout:127.0.0.1:{port}", "--personality", autopilot]
    sim += ["--config", str(ROOT / "configs" / f"{config}.yaml"), "--duration", "60"]
    proc = subprocess.Popen([*REALTIME, *sim], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        done = subprocess.run(
            [*REALTIME, sys.executable, DRIVER, "--probe", f"udpin:127.0.0.1:{port}"],
            capture_output=True, text=True, timeout=60.0, check=False,
        )  # fmt: skip
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    return json.loads(done.stdout.splitlines()[-1])


@px4
def test_px4_and_mcopter_sim_firmware_answer_the_probe_alike(tmp_path: Path) -> None:
    """An onboard client asks for ODOMETRY every 4 ms: ACCEPTED, 125 Hz (EKF2's rate) from
    SIH and from mcopter-sim --firmware; OFFBOARD without setpoints: ACCEPTED (disarmed),
    then the arm TEMPORARILY_REJECTED with the EVENT commander_arm_denied_resolve_failures
    (1 << 24 | 133277) and no STATUSTEXT."""
    fw, sim = _probe_firmware(tmp_path, "px4"), _probe_sim("px4")
    for r in (fw, sim):
        assert r["odometry_interval_result"] == 0, r
        assert r["odometry_hz"] == pytest.approx(125.0, abs=4.0), r
        assert r["offboard_result"] == 0, r
        assert r["arm_result"] == 1, r
        assert r["arm_events"] == [(1 << 24) | 133277], r
        assert r["offboard_statustexts"] == r["arm_statustexts"] == [], r


@ardupilot
def test_arducopter_and_mcopter_sim_firmware_refuse_odometry_alike(tmp_path: Path) -> None:
    """ArduCopter has no ODOMETRY stream: the request is refused and none comes, from the
    SITL and from mcopter-sim --firmware alike."""
    fw, sim = _probe_firmware(tmp_path, "ardupilot"), _probe_sim("ardupilot")
    assert fw["odometry_hz"] == sim["odometry_hz"] == 0.0, (fw, sim)
    assert fw["odometry_interval_result"] == sim["odometry_interval_result"] != 0, (fw, sim)
