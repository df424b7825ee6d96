"""mcopter-offboard montecarlo: rows, percentiles by hand, reproducibility, bad SPREAD files."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from mcopter_offboard.cli import main
from mcopter_offboard.fleet.summary import percentile

ROOT = Path(__file__).resolve().parents[1]
SHORT = """\
name: short_square
duration_s: 2.4
initial: {position_m: [0.0, 0.0, 1.0], on_ground: false}
trajectory:
  kind: waypoints
  points_m: [[0.0, 0.0, 1.0], [0.5, 0.0, 1.0]]
  segment_time_s: 2.0
  mode: smooth
motor_time_constant_s: 0.02
sensors:
  position: {rate_hz: 50.0, latency_s: 0.005, position_sigma_m: 0.003, velocity_sigma_m_s: 0.01}
  attitude: {rate_hz: 100.0, latency_s: 0.005, attitude_sigma_deg: 0.1, rate_sigma_rad_s: 0.01}
"""


def _argv(tmp_path: Path, spread: Path, out: str, runs: int, *controllers: str) -> list[str]:
    scenario = tmp_path / "short.yaml"
    scenario.write_text(SHORT)
    argv = ["montecarlo", "--config", str(ROOT / "configs/paper_quad.yaml")]
    argv += ["--scenario", str(scenario), "--spread", str(spread), "--runs", str(runs)]
    for c in controllers:
        argv += ["--controller", c]
    return [*argv, "--out", str(tmp_path / out)]


def _montecarlo(tmp_path: Path, out: str, *extra: str) -> tuple[int, Path]:
    spread = ROOT / "configs/spreads/model_error.yaml"
    argv = _argv(tmp_path, spread, out, 5, "pid_realistic", "se3_realistic")
    return main([*argv, *extra]), tmp_path / out


def _rows(path: Path) -> list[dict[str, str]]:
    with (path / "runs.csv").open() as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def fleet(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("mc")
    code, out = _montecarlo(tmp, "a", "--no-figures")
    assert code == 0
    return tmp, out


def test_percentiles_equal_a_hand_computation(fleet):
    _, out = fleet
    rows = _rows(out)
    summary = json.loads((out / "summary.json").read_text())
    assert "--runs 5" in summary["command"]
    assert len(rows) == 10
    for name in ("pid_realistic", "se3_realistic"):
        mine = [r for r in rows if r["controller"] == name]
        assert [int(r["run"]) for r in mine] == [0, 1, 2, 3, 4]
        s = summary[name]
        assert s["runs"] == 5
        assert s["crashed"] == sum(r["crashed"] == "True" for r in mine)
        assert s["failed"] == len(s["failed_draws"])
        for metric in ("rmse_position_m", "control_total_variation", "saturation_fraction"):
            x = sorted(float(r[metric]) for r in mine)
            for q in (5, 50, 95):
                h = (len(x) - 1) * q / 100.0
                lo = math.floor(h)
                want = x[lo] + (h - lo) * (x[min(lo + 1, len(x) - 1)] - x[lo])
                assert s["metrics"][metric][f"p{q}"] == pytest.approx(want, rel=1e-12)
            assert s["metrics"][metric]["max"] == x[-1]
        # the 10 s window of a 2.4 s flight is empty: undefined, not zero
        assert s["metrics"]["max_error_after_perturbation_m"]["n_undefined"] == 5
        assert s["metrics"]["max_error_after_perturbation_m"]["p50"] is None
    # common random numbers: both controllers flew the same draws
    draw_cols = [k for k in rows[0] if k.startswith("draw_")]
    for a, b in zip(rows[:5], rows[5:], strict=True):
        assert [a[k] for k in draw_cols] == [b[k] for k in draw_cols]
    assert len({r["draw_mass_scale"] for r in rows[:5]}) == 5


def test_same_draws_give_the_same_rows(fleet):
    """A second fleet on two worker processes writes the same rows (and the figures)."""
    tmp, out = fleet
    code, again = _montecarlo(tmp, "b", "--jobs", "2")
    assert code == 0
    assert _rows(again) == _rows(out)
    assert len(list((again / "figures").glob("*.png"))) == 8


def test_percentile_keeps_infinite_order_statistics():
    x = np.array([1.0, 2.0, 3.0, math.inf])
    assert percentile(x, 50) == 2.5
    assert percentile(x, 95) == math.inf
    assert percentile(np.array([1.0, math.inf, math.inf]), 75) == math.inf


@pytest.mark.parametrize(
    ("text", "key", "reason"),
    [
        ("mass_scale: {distribution: gamma, low: 1}", "mass_scale", "does not match any"),
        ("mass_scale: {distribution: uniform, low: 1.2, high: 0.8}", "mass_scale", "below high"),
        (
            "inertia_scale: {distribution: normal, mean: 1, std: 0.1, low: 0}",
            "inertia_scale",
            "outside",
        ),
        ("wind_scale: {distribution: fixed, value: 1}", "wind_scale", "unknown key"),
        ("seed: -1", "seed", "greater than or equal to 0"),
        (
            "sensor_noise_scale: {distribution: lognormal, median: 1, sigma: 0.1, low: 5, high: 6}",
            "sensor_noise_scale",
            "no probability",
        ),
    ],
)
def test_bad_spread_is_one_line_exit_2(tmp_path, capsys, text, key, reason):
    spread = tmp_path / "bad_spread.yaml"
    spread.write_text(text + "\n")
    code = main(_argv(tmp_path, spread, "out", 2, "pid"))
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1
    assert str(spread) in err and key in err and reason in err, err
    assert not (tmp_path / "out").exists()
