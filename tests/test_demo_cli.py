"""``mcopter-offboard demo``'s own checks: bad arguments are one-line exit-2 errors before
anything starts, and a trajectory that began after ``--start`` is reported (its
disturbances were shifted), not passed off as the paper scenario."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mcopter_offboard.commands import demo
from mcopter_offboard.config.mission import load_mission
from mcopter_offboard.offboard.phase import Phase

EXE = str(Path(sys.executable).with_name("mcopter-offboard"))


@pytest.mark.parametrize(
    ("args", "reason"),
    [
        (["--controller", "nope"], "--controller: unknown controller 'nope' (known: motor_sta"),
        (["--start", "nan"], "argument --start: 'nan' is not a finite time >= 0 s"),
        (["--start", "-5"], "argument --start: '-5' is not a finite time >= 0 s"),
        (["--outputs", "rotor"], "--outputs: unknown ['rotor']"),
    ],
)
def test_bad_arguments_exit_2_before_flying(tmp_path: Path, args: list[str], reason: str):
    p = subprocess.run([EXE, "demo", "--out", str(tmp_path), *args], capture_output=True,
                       text=True, timeout=60)  # fmt: skip
    assert p.returncode == 2 and reason in p.stderr, p.stderr
    assert "Traceback" not in p.stderr and not any(tmp_path.iterdir())


def test_late_trajectory_start_is_an_error() -> None:
    t = np.arange(0.0, 20.0, 0.004)
    phase = np.where(t < 9.0, int(Phase.TAKEOFF), int(Phase.TRAJECTORY))
    columns = {"t_vehicle_s": t, "phase": phase}
    assert demo._late_start(columns, 9.0) is None
    assert demo._late_start(columns, 8.96) is None  # within 50 ms
    msg = demo._late_start(columns, 8.0)
    assert msg is not None and "began at vehicle time 9.00 s, after --start 8 s" in msg
    assert "use --start 9 or later" in msg


def test_lockstep_mission_raises_only_the_state_age_and_link_latency() -> None:
    mission = load_mission(demo.MISSION)
    relaxed = demo.lockstep_mission(mission)
    assert mission.safety.max_state_age_s == pytest.approx(0.1)
    assert mission.safety.max_link_latency_s == pytest.approx(0.03)
    assert relaxed.safety.max_state_age_s == pytest.approx(demo.LOCKSTEP_STATE_AGE_S)
    assert relaxed.safety.max_link_latency_s == pytest.approx(demo.LOCKSTEP_LINK_LATENCY_S)
    same = relaxed.model_dump()
    same["safety"]["max_state_age_s"] = mission.safety.max_state_age_s
    same["safety"]["max_link_latency_s"] = mission.safety.max_link_latency_s
    assert same == mission.model_dump()


@pytest.mark.parametrize(
    ("args", "reason"),
    [
        (["--start", "1e300"], "argument --start: '1e300': at most 3600 s"),
        (["--start", "soon"], "argument --start: 'soon' is not a time in seconds"),
        (["--out", ""], "argument --out: an empty path"),
    ],
)
def test_bad_arguments_are_one_line(tmp_path: Path, args: list[str], reason: str) -> None:
    p = subprocess.run([EXE, "demo", *args], capture_output=True, text=True, timeout=60,
                       cwd=tmp_path)  # fmt: skip
    assert p.returncode == 2 and reason in p.stderr, p.stderr
    assert p.stderr.count("\n") == 1 and p.stderr.startswith("mcopter-offboard: error: ")
    assert "usage:" not in p.stderr and not any(tmp_path.iterdir())


def test_mavlink_scenario_keeps_phases_within_a_turn(tmp_path: Path) -> None:
    """The --start shift of the sinusoids is wrapped (the schema bounds a phase at 2 pi)
    and leaves a(t + start) of the shifted scenario equal to a(t) of the original."""
    from mcopter_offboard.config import load_scenario

    original = load_scenario(demo.SCENARIO)
    path = demo.write_mavlink_scenario(original, demo.MAX_START_S, tmp_path / "s.yaml")
    shifted = load_scenario(path)
    for term in shifted.disturbances.acceleration_enu.sinusoids:
        assert abs(term.phase_rad) <= np.pi + 1e-12
    for t in (0.0, 3.3, 7.0, 12.5):
        a0 = original.disturbances.acceleration_enu.at(t)
        a1 = shifted.disturbances.acceleration_enu.at(t + demo.MAX_START_S)
        assert np.allclose(a0, a1, atol=1e-9)
