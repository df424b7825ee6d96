"""``mcopter-offboard simulate``: files, metrics.json values, figures, clear errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from mcopter_offboard.cli import main
from mcopter_offboard.commands.simulate import summary_line
from mcopter_offboard.config import load_scenario, load_vehicle_file
from mcopter_offboard.harness import COLUMNS, run_closed_loop
from mcopter_offboard.metrics import compute_metrics

VEHICLE = "configs/paper_quad.yaml"
METRIC_KEYS = {
    "rmse_position_m",
    "max_error_after_perturbation_m",
    "recovery_time_s",
    "recovered",
    "rmse_yaw_rad",
    "max_rotor_speed_rad_s",
    "saturation_fraction",
    "control_total_variation",
    "crashed",
}
FIGURES = (
    "fig3_disturbance.png",
    "fig4_position.png",
    "fig5_angles.png",
    "fig6_path3d.png",
    "fig7_rotor_speeds.png",
)


@pytest.fixture(scope="module")
def short_square(tmp_path_factory):
    """paper_square cut to 10.6 s: past the +30 % mass event at 10 s."""
    data = yaml.safe_load(Path("configs/scenarios/paper_square.yaml").read_text(encoding="utf-8"))
    data["duration_s"] = 10.6
    path = tmp_path_factory.mktemp("scenario") / "short_square.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(scope="module")
def run_dir(short_square, tmp_path_factory):
    out = tmp_path_factory.mktemp("out") / "se3"
    code = main(
        ["simulate", "--config", VEHICLE, "--scenario", str(short_square), "--controller", "se3",
         "--out", str(out), "--seed", "3"]
    )  # fmt: skip
    assert code == 0
    return out


def test_metrics_json_fields_and_values(run_dir, short_square):
    data = json.loads((run_dir / "metrics.json").read_text())
    assert set(data) >= METRIC_KEYS
    assert data["run"]["controller"] == "se3" and data["run"]["seed"] == 3
    assert data["run"]["n_samples"] == 2650
    # the file holds exactly the metrics of the same flight flown in-process
    log = run_closed_loop(load_vehicle_file(VEHICLE), load_scenario(short_square), "se3", seed=3)
    assert {k: data[k] for k in data if k != "run"} == compute_metrics(log).to_json_dict()
    # and those are the figures of record of this cut square (se3, deterministic plant)
    assert data["rmse_position_m"] == pytest.approx(3.0298e-3, rel=1e-4)
    assert data["max_error_after_perturbation_m"] == pytest.approx(9.3232e-3, rel=1e-4)
    assert data["recovery_time_s"] == 0.0 and data["recovered"] is True  # never out of 1 cm
    assert data["rmse_yaw_rad"] == pytest.approx(1.3654e-3, rel=1e-4)
    hover = np.sqrt(4.9 * 9.81 / (4 * 2.98e-5))
    assert hover < data["max_rotor_speed_rad_s"] == pytest.approx(734.13, rel=1e-5)
    assert data["saturation_fraction"] == 0.0
    assert data["control_total_variation"] == pytest.approx(1496.95, rel=1e-5)
    assert data["crashed"] is False


def test_timeseries_and_columns(run_dir):
    series = np.load(run_dir / "timeseries.npz")
    docs = json.loads((run_dir / "columns.json").read_text())
    for name in COLUMNS:
        assert name in series.files and name in docs
        assert series[name].shape[0] == 2650
    assert docs["true_p_enu"] == {"shape": "(3,)", "unit": "m", "meaning": COLUMNS["true_p_enu"][2]}
    assert "diag_e_p" in series.files
    np.testing.assert_allclose(series["t_s"][-1], 10.596)
    t = series["t_s"]
    # the paper's disturbance (sec. 5, the scenario's description) and its +30 % mass event,
    # which the plant applies in the physics step that starts at t = 10 s
    dist = np.column_stack(
        [
            0.5 * np.sin(2 * np.pi * 0.25 * t) + 0.5 * (t >= 6.0),
            0.5 * np.cos(2 * np.pi * 0.2 * t),
            0.3 * np.sin(2 * np.pi * 0.5 * t),
        ]
    )
    np.testing.assert_allclose(series["dist_accel_enu_m_s2"], dist, atol=1e-12)
    np.testing.assert_array_equal(series["mass_scale"], np.where(t > 10.0, 1.3, 1.0))
    err = np.linalg.norm(series["true_p_enu"] - series["ref_p_enu"], axis=1)
    assert err[series["t_s"] >= 10.0].max() == pytest.approx(
        json.loads((run_dir / "metrics.json").read_text())["max_error_after_perturbation_m"]
    )


def test_figures_are_png(run_dir):
    for name in FIGURES:
        data = (run_dir / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, name


def test_summary_line(short_square, tmp_path, capsys):
    code = main(
        ["simulate", "--config", VEHICLE, "--scenario", str(short_square), "--controller", "pid",
         "--out", str(tmp_path / "pid"), "--no-figures"]
    )  # fmt: skip
    assert code == 0
    line = capsys.readouterr().out.strip()
    data = json.loads((tmp_path / "pid" / "metrics.json").read_text())
    assert line == f"{summary_line(data, data['run'])} -> {tmp_path / 'pid'}"
    assert line.startswith("pid on paper_square (seed 0): rmse ") and line.count("\n") == 0
    assert not (tmp_path / "pid" / "fig4_position.png").exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--scenario", "configs/scenarios/missing.yaml"], "missing.yaml: cannot read file"),
        (["--controller", "lqr"], "unknown controller 'lqr'"),
        (["--config", "configs/scenarios/hover.yaml"], "vehicle: missing required key"),
    ],
    ids=["missing-scenario", "unknown-controller", "wrong-file"],
)
def test_bad_inputs_exit_2(short_square, tmp_path, capsys, args, message):
    base = {"--config": VEHICLE, "--scenario": str(short_square), "--controller": "se3",
            "--out": str(tmp_path / "o")}  # fmt: skip
    base.update(dict(zip(args[::2], args[1::2], strict=True)))
    argv = ["simulate", *[x for kv in base.items() for x in kv]]
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_bad_scenario_key_and_out_file(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nduration_s: -1\ntrajectory: {kind: hover, position_m: [0, 0, 1]}\n")
    argv = ["simulate", "--config", VEHICLE, "--scenario", str(bad), "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    assert "duration_s" in capsys.readouterr().err
    afile = tmp_path / "file"
    afile.write_text("")
    argv = ["simulate", "--config", VEHICLE, "--scenario", "configs/scenarios/hover.yaml",
            "--controller", "se3", "--out", str(afile)]  # fmt: skip
    assert main(argv) == 2
    assert "not a directory" in capsys.readouterr().err


FALL = """name: fall
description: hover at 1 m, then the mass triples (thrust-to-weight 0.67) and it falls
duration_s: 2.0
physics_rate_hz: 1000.0
controller_rate_hz: 250.0
initial: {position_m: [0.0, 0.0, 1.0]}
trajectory: {kind: hover, position_m: [0.0, 0.0, 1.0]}
events: [{t_s: 0.1, mass_scale: 3.0}]
ground: {crash_speed_m_s: 1.0}
"""


def test_a_crash_exits_1_and_still_writes_everything(tmp_path, capsys):
    scenario = tmp_path / "fall.yaml"
    scenario.write_text(FALL)
    out = tmp_path / "o"
    argv = ["simulate", "--config", VEHICLE, "--scenario", str(scenario), "--controller", "se3",
            "--out", str(out)]  # fmt: skip
    assert main(argv) == 1
    captured = capsys.readouterr()
    assert captured.out.rstrip().endswith(f", CRASHED -> {out}")
    err = captured.err.splitlines()
    assert len(err) == 1 and "Traceback" not in captured.err
    data = json.loads((out / "metrics.json").read_text())
    assert data["crashed"] is True and data["run"]["crashed"] is True
    series = np.load(out / "timeseries.npz")
    t, z = series["t_s"], series["true_p_enu"][:, 2]
    t_crash = t[np.flatnonzero(z > 0.0)[-1] + 1]  # first instant on the ground, for good
    assert np.all(z[t >= t_crash] == 0.0)
    # free fall from 1 m at g (1 - 2.01 / 3) = 3.2 m/s^2 after 0.1 s: about 0.9 s
    assert 0.7 < t_crash < 1.0
    assert err[0] == (
        f"mcopter-offboard simulate: the vehicle crashed at t = {t_crash:.3f} s "
        f"(metrics and figures written to {out})"
    )
    for name in FIGURES:
        assert (out / name).stat().st_size > 10_000, name
    assert (out / "columns.json").exists()


def test_help_lists_the_exit_codes(capsys):
    with pytest.raises(SystemExit) as info:
        main(["simulate", "--help"])
    assert info.value.code == 0
    text = capsys.readouterr().out
    assert "exit codes:" in text
    for line in ("0  flown", "1  the vehicle crashed", "2  bad input"):
        assert line in text


def test_negative_gain_is_bad_input(tmp_path, capsys):
    data = yaml.safe_load(Path(VEHICLE).read_text(encoding="utf-8"))
    data["controller"]["motor_sta"]["k1_rotation"] = [-1, 2, 3]
    bad = tmp_path / "bad_gains.yaml"
    bad.write_text(yaml.safe_dump(data))
    out = tmp_path / "o"
    argv = ["simulate", "--config", str(bad), "--scenario", "configs/scenarios/hover.yaml",
            "--out", str(out)]  # fmt: skip
    assert main(argv) == 2
    assert capsys.readouterr().err == (
        f"mcopter-offboard: error: {bad}: controller.motor_sta.k1_rotation[0]: "
        "Input should be greater than 0 (got -1)\n"
    )
    assert not out.exists()


def test_json_safe_turns_every_non_finite_number_into_null() -> None:
    """plot's metrics.json held a bare NaN (invalid JSON) from the flight's meta."""
    import json
    import math

    from mcopter_offboard.metrics import json_safe

    doc = json_safe({"a": math.nan, "b": [1.0, math.inf, {"c": -math.inf}], "d": "x", "e": 2})
    assert doc == {"a": None, "b": [1.0, None, {"c": None}], "d": "x", "e": 2}
    json.dumps(doc, allow_nan=False)  # raises on a NaN left anywhere


@pytest.mark.parametrize(
    ("extra", "reason"),
    [
        (["--seed", "-1"], "argument --seed: '-1': a seed is 0 .. 2^64 - 1"),
        (["--seed", str(2**64)], "a seed is 0 .. 2^64 - 1"),
        (["--seed", "x"], "argument --seed: 'x' is not an integer"),
        (["--out", ""], "argument --out: an empty path"),
        (["--config", ""], "argument --config: an empty path"),
        (["--scenario", " "], "argument --scenario: an empty path"),
    ],
)
def test_bad_arguments_are_one_line_exit_2(tmp_path, capsys, extra, reason) -> None:
    """--seed -1 was a 'controller fault' (exit 1) from numpy; --out '' wrote into '.'."""
    argv = ["simulate", "--config", VEHICLE, "--scenario", "configs/scenarios/hover.yaml",
            "--out", str(tmp_path / "o"), *extra]  # fmt: skip
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("mcopter-offboard: error: ") and reason in err, err
    assert err.count("\n") == 1 and err.endswith("(see mcopter-offboard simulate --help)\n")
    assert not (tmp_path / "o").exists()


def test_absurd_scenario_value_is_bad_input(tmp_path, capsys) -> None:
    data = yaml.safe_load(Path("configs/scenarios/hover.yaml").read_text(encoding="utf-8"))
    data["duration_s"] = 1e300
    bad = tmp_path / "long.yaml"
    bad.write_text(yaml.safe_dump(data))
    out = tmp_path / "o"
    argv = ["simulate", "--config", VEHICLE, "--scenario", str(bad), "--out", str(out)]
    assert main(argv) == 2
    assert capsys.readouterr().err == (
        f"mcopter-offboard: error: {bad}: duration_s: Input should be less than or equal to "
        "86400 (got 1e+300)\n"
    )
    assert not out.exists()
