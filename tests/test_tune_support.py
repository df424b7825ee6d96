"""Shared inputs of the tune tests: a 5 s scenario, a poorly tuned se3, its SPACE file."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
from pathlib import Path

import optuna
import yaml
from optuna.trial import TrialState

from mcopter_offboard.config import read_yaml
from mcopter_offboard.config.baseline_gains import (
    REALISTIC_SE3_BANDWIDTH,
    se3_gains_for_bandwidth,
)

ROOT = Path(__file__).resolve().parents[1]
#: The poor start: se3_realistic's gains with x/y position and velocity gains 25 x and
#: 7.5 x too low (a 5 s square leg then lags ~ 0.8 m behind its reference).
POOR_KX, POOR_KV = 3.0, 2.0
SPACE = {
    "controller": "se3",
    "parameters": {
        "controller.se3.kx[0,1]": {"low": 1.0, "high": 300.0, "log": True},
        "controller.se3.kv[0,1]": {"low": 1.0, "high": 60.0, "log": True},
    },
}


def write_inputs(directory: Path, duration_s: float = 5.0) -> dict[str, Path]:
    """paper_square_realistic cut to ``duration_s`` (legs of 2 s, no mass event), the
    vehicle with the poor se3 gains and the SPACE file, written into ``directory``."""
    directory.mkdir(parents=True, exist_ok=True)
    sc = yaml.safe_load((ROOT / "configs/scenarios/paper_square_realistic.yaml").read_text())
    sc.update(name="tune_short", duration_s=duration_s, events=[])
    sc["trajectory"]["segment_time_s"] = 2.0
    vehicle = read_yaml(ROOT / "configs/paper_quad.yaml")
    gains = se3_gains_for_bandwidth(*REALISTIC_SE3_BANDWIDTH).model_dump(mode="json")
    gains["kx"] = [POOR_KX, POOR_KX, gains["kx"][2]]
    gains["kv"] = [POOR_KV, POOR_KV, gains["kv"][2]]
    vehicle["controller"]["se3"] = gains
    paths = {
        "scenario": directory / "scenario.yaml",
        "config": directory / "poor_se3.yaml",
        "space": directory / "space.yaml",
    }
    paths["scenario"].write_text(yaml.safe_dump(sc))
    paths["config"].write_text(yaml.safe_dump(vehicle, sort_keys=False))
    paths["space"].write_text(yaml.safe_dump(SPACE, sort_keys=False))
    return paths


def tune_argv(paths: dict[str, Path], out: Path, trials: int, *extra: str) -> list[str]:
    return [
        "tune",
        "--config", str(paths["config"]),
        "--scenario", str(paths["scenario"]),
        "--space", str(paths["space"]),
        "--trials", str(trials),
        "--out", str(out),
        *extra,
    ]  # fmt: skip


def tune_process(argv: list[str], **kwargs: object) -> subprocess.Popen:
    """``mcopter-offboard`` with ``argv`` as a child process (stderr piped), in its own
    process group (:func:`kill_group` ends its workers too)."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen(
        [sys.executable, "-m", "mcopter_offboard.cli", *argv],
        cwd=ROOT,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        **kwargs,  # type: ignore[arg-type]
    )


def kill_group(proc: subprocess.Popen) -> None:
    """SIGKILL ``proc``'s process group (the tune and its --jobs workers)."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)
    proc.communicate()


def study_trials(storage: str, name: str = "space") -> list[optuna.trial.FrozenTrial]:
    return optuna.load_study(storage=storage, study_name=name).get_trials(deepcopy=False)


def assert_exact_budget(trials: list, n: int) -> list:
    """Exactly ``n`` COMPLETE trials, distinct numbers and gains, none left RUNNING; any
    other trial is a surplus or interrupted FAIL that was never told a value."""
    complete = [t for t in trials if t.state == TrialState.COMPLETE]
    assert len(complete) == n
    assert len({t.number for t in trials}) == len(trials)
    assert len({tuple(sorted(t.params.items())) for t in complete}) == n  # none flown twice
    for t in trials:
        assert t.state in (TrialState.COMPLETE, TrialState.FAIL)
        if t.state == TrialState.FAIL:
            assert t.value is None
            assert t.user_attrs.get("surplus") or t.user_attrs.get("interrupted")
    return complete
