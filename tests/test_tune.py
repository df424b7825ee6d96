"""``mcopter-offboard tune``: a poor start improves (in simulate too), bad SPACE files."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from test_tune_support import POOR_KV, POOR_KX, SPACE, tune_argv, write_inputs

from mcopter_offboard.cli import main
from mcopter_offboard.config import load_vehicle_file, read_yaml
from mcopter_offboard.config.baseline_gains import (
    REALISTIC_PID_BANDWIDTH,
    REALISTIC_SE3_BANDWIDTH,
    pid_gains_for_bandwidth,
    se3_gains_for_bandwidth,
)
from mcopter_offboard.tune.cost import CostWeights, trial_cost
from mcopter_offboard.tune.space import load_space

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    return write_inputs(tmp_path_factory.mktemp("tune_inputs"))


@pytest.fixture(scope="module")
def tuned(inputs, tmp_path_factory):
    out = tmp_path_factory.mktemp("tune_out")
    argv = tune_argv(
        inputs, out, 10, "--runs-per-trial", "2", "--batch", "5", "--sampler-seed", "1"
    )
    assert main(argv) == 0
    return out


def _simulate_rmse(config, scenario, out) -> float:
    argv = ["simulate", "--config", str(config), "--scenario", str(scenario),
            "--controller", "se3", "--out", str(out), "--no-figures", "--seed", "7"]  # fmt: skip
    assert main(argv) == 0
    return json.loads((out / "metrics.json").read_text())["rmse_position_m"]


def test_poor_start_improves_and_the_yaml_flies_better(inputs, tuned, tmp_path, capsys):
    """The input's own gains are trial 0; the best of 10 trials costs less, and its YAML,
    flown by simulate on a seed no trial flew, tracks better: RMSE before / after."""
    summary = json.loads((tuned / "summary.json").read_text())
    start, best = summary["start"], summary["best"]
    assert start["number"] == 0
    assert start["params"] == {"controller.se3.kx[0,1]": POOR_KX, "controller.se3.kv[0,1]": POOR_KV}
    assert summary["trials"]["COMPLETE"] == 10
    assert best["cost_mm"] < 0.5 * start["cost_mm"]
    tuned_vf = load_vehicle_file(tuned / "best_vehicle.yaml")
    kx = best["params"]["controller.se3.kx[0,1]"]
    assert tuned_vf.controller.se3.kx[:2] == (kx, kx)  # the gains of the best trial, exactly
    assert tuned_vf.vehicle == load_vehicle_file(inputs["config"]).vehicle
    before = _simulate_rmse(inputs["config"], inputs["scenario"], tmp_path / "before")
    after = _simulate_rmse(tuned / "best_vehicle.yaml", inputs["scenario"], tmp_path / "after")
    with capsys.disabled():
        print(f"\ntune: cost {start['cost_mm']:.1f} -> {best['cost_mm']:.1f} mm; simulate "
              f"seed 7 RMSE {1000 * before:.1f} -> {1000 * after:.1f} mm")  # fmt: skip
    assert before > 0.3  # the poor start lags ~ 0.8 m
    assert after < 0.5 * before
    for png in ("history.png", "importance.png", "parallel_coordinate.png"):
        assert (tuned / png).stat().st_size > 5000


def test_cost_terms_by_hand():
    """Two draws, one crashed: p95 of (10 mm, >= 1 m), saturation 1 for the crashed one."""
    metrics = {
        "rmse_position_m": [0.010, 0.5],
        "max_error_after_perturbation_m": [0.02, 3.0],
        "saturation_fraction": [0.1, 0.2],
        "control_total_variation": [4000.0 * 12.0 * 4, 1e9],
        "crashed": [False, True],
    }
    c = trial_cost(metrics, 12.0, 4, CostWeights())
    p95_rmse = 10.0 + 0.95 * (1000.0 - 10.0)
    p95_emax = 20.0 + 0.95 * (3000.0 - 20.0)
    assert c.p95_rmse_mm == pytest.approx(p95_rmse)
    assert c.p95_max_error_mm == pytest.approx(p95_emax)
    assert c.mean_saturation == pytest.approx(0.55)
    assert c.mean_slew_rad_s2 == pytest.approx(2000.0)
    expected = p95_rmse + 0.5 * p95_emax + 20.0 * 0.55 + 2e-4 * 2000.0 + 1000.0 * 0.5
    assert c.cost_mm == pytest.approx(expected)
    short = trial_cost(metrics, 5.0, 4, CostWeights())  # no perturbation window in 5 s
    assert short.p95_max_error_mm == 0.0


def _space_error(inputs, tmp_path, capsys, space: object) -> str:
    path = tmp_path / "bad_space.yaml"
    path.write_text(space if isinstance(space, str) else yaml.safe_dump(space))
    code = main(tune_argv({**inputs, "space": path}, tmp_path / "out", 2))
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1, err
    assert str(path) in err
    return err


def _param(name: str, **rng: object) -> dict:
    return {"controller": "se3", "parameters": {name: {"low": 1.0, "high": 10.0, **rng}}}


@pytest.mark.parametrize(
    ("space", "key", "reason"),
    [
        (_param("controller.se3.nope"), "parameters.controller.se3.nope", "no such key"),
        (_param("controller.se3.kx[3]"), "parameters.controller.se3.kx[3]", "outside 0..2"),
        (_param("controller.rate_hz[0]"), "controller.rate_hz[0]", "indexes a vector"),
        (_param("vehicle.mass_kg"), "parameters.vehicle.mass_kg", "under controller"),
        (_param("controller.se3.kx", low=-1.0, log=True), "parameters", "log: true needs low > 0"),
        (_param("controller.se3.kx", low=20.0), "parameters", "must be below high"),
        (_param("controller.se3.kx", high=1e11), "controller.se3.kx", "refused by the vehicle"),
        (_param("controller.se3.kx", step=2), "step", "unknown key"),
        ({**SPACE, "controller": "nope"}, "controller", "unknown controller"),
        ({**SPACE, "parameters": {}}, "parameters", "at least 1 item"),
        ({**SPACE, "start": {"controller.se3.kx[0,1]": 5.0}}, "start", "missing"),
        (
            {**SPACE, "start": {"controller.se3.kx[0,1]": 5.0, "controller.se3.kv[0,1]": 0.5}},
            "start",
            "controller.se3.kv[0,1] = 0.5 outside 1 .. 60",
        ),
        ("controller: [se3\n", "", "invalid YAML"),
    ],
)
def test_bad_space_is_one_line_naming_file_key_reason(inputs, tmp_path, capsys, space, key, reason):
    err = _space_error(inputs, tmp_path, capsys, space)
    assert key in err
    assert reason in err
    assert not (tmp_path / "out" / "study.sqlite3").exists()  # refused before the study


@pytest.mark.parametrize(
    ("name", "start"),
    [
        ("se3", se3_gains_for_bandwidth(*REALISTIC_SE3_BANDWIDTH)),
        ("pid", pid_gains_for_bandwidth(*REALISTIC_PID_BANDWIDTH)),
        ("motor_sta", None),
    ],
)
def test_shipped_spaces_load_and_start_from_the_hand_tuned_gains(name, start):
    """configs/spaces/*.yaml against paper_quad.yaml: se3 and pid start at se3_realistic's
    and pid_realistic's gains exactly, motor_sta at the vehicle file's own."""
    vehicle = read_yaml(ROOT / "configs/paper_quad.yaml")
    space = load_space(ROOT / f"configs/spaces/{name}.yaml", vehicle)
    assert space.controller == name
    first = space.vehicle(space.start())
    expected = load_vehicle_file(ROOT / "configs/paper_quad.yaml").controller
    if start is not None:
        expected = expected.model_copy(update={name: start})
    assert first.controller == expected


def test_spread_draws_and_a_resume_with_other_settings_is_refused(inputs, tmp_path, capsys):
    """With --spread every trial flies the spread's draws (4-5 x the sensor noise here: the
    start costs more than on the nominal scenario); resuming the study with another --runs-per-trial
    or spread is one error line naming the setting, exit 2, and the study is unchanged."""
    spread = tmp_path / "spread.yaml"
    noise = {"distribution": "uniform", "low": 4.0, "high": 5.0}
    spread.write_text(yaml.safe_dump({"seed": 5, "sensor_noise_scale": noise}))
    good = tmp_path / "space.yaml"  # the start: se3_realistic's x/y gains, which fly
    start = {"controller.se3.kx[0,1]": 75.0, "controller.se3.kv[0,1]": 15.0}
    good.write_text(yaml.safe_dump({**SPACE, "start": start}))
    inputs = {**inputs, "space": good}
    out = tmp_path / "out"
    argv = tune_argv(inputs, out, 1, "--runs-per-trial", "2")
    assert main([*argv, "--spread", str(spread)]) == 0
    spread_cost = json.loads((out / "summary.json").read_text())["start"]["cost_mm"]
    assert main(tune_argv(inputs, tmp_path / "nominal", 1, "--runs-per-trial", "2")) == 0
    nominal_cost = json.loads((tmp_path / "nominal" / "summary.json").read_text())["start"][
        "cost_mm"
    ]
    assert spread_cost > nominal_cost + 2.0  # mm
    capsys.readouterr()
    with_spread = [*argv, "--spread", str(spread)]
    for again, key in (
        ([*with_spread, "--runs-per-trial", "3"], "runs_per_trial"),
        (argv, "spread"),
    ):
        assert main(again) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and f"--study space: {key}: the study was made with" in err
    assert json.loads((out / "summary.json").read_text())["trials"]["COMPLETE"] == 1


def test_an_unusable_storage_is_one_line_exit_2(inputs, tmp_path, capsys):
    code = main([*tune_argv(inputs, tmp_path / "out", 2), "--storage", "nope://x"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and "--storage nope://x: cannot open" in err
