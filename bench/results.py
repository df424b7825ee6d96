"""The tables of docs/results.md, from fleets: every cell is a distribution over draws.

    .venv/bin/python bench/results.py [--runs 20] [--spread configs/spreads/seeds.yaml]
                                      [--scenarios a,b,...] [--rows label,label,...]
                                      [--out out/results] [--write docs/results.md]

Each scenario is one batch (:func:`mcopter_offboard.fleet.fly_fleet`): every row of
:data:`ROWS` flies the same ``--runs`` draws of ``--spread`` (common random numbers; with the
default spread, run i is ``simulate --seed i``). A cell gives the median and, in brackets,
the 95th percentile over the runs (:mod:`mcopter_offboard.fleet.summary`), and the row the
number of failed runs (crashed, or the law went non-finite, or the error exceeded 1 m).
``out/results/<scenario>/<row>.csv`` keeps every run of a cell; the tables are made from
those files, so ``--rows a,b`` flies only rows a and b (on the same draws) and rewrites the
tables with the other rows' saved runs (``--table-only`` flies nothing). ``--write``
replaces the text between the ``<!-- results:begin -->`` / ``<!-- results:end -->``
markers (and ``--scan`` the ``scan`` markers) of the markdown file.

``--scan`` instead runs the bandwidth grid behind ``se3_realistic`` / ``pid_realistic``:
both baselines with ``*_gains_for_bandwidth(w, a, 4)`` on paper_square_realistic for position
w in {3, 4, 5, 6, 8, 10} and attitude a in {12, 15, 20, 25, 30} rad/s, the median position
RMSE over the runs of each cell and its failed runs.

A row is a label, a registry controller and a vehicle YAML (its gains): add tuned gain
files and ablations to :data:`ROWS`.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mcopter_offboard.config import VehicleFile, load_scenario, load_vehicle_file
from mcopter_offboard.fleet import fly_fleet, load_spread
from mcopter_offboard.fleet.summary import percentile, write_csv

VEHICLE = "configs/paper_quad.yaml"
SENSING = "configs/paper_quad_sensing.yaml"
SENSING_MILD = "configs/paper_quad_sensing_mild.yaml"
SCENARIOS = (
    "paper_square",
    "paper_square_realistic",
    "figure_eight_wind",
    "sensing_mild",
    "sensing_moderate",
    "sensing_severe",
)
SCAN_POSITION = (3.0, 4.0, 5.0, 6.0, 8.0, 10.0)
SCAN_ATTITUDE = (12.0, 15.0, 20.0, 25.0, 30.0)
SCAN_YAW = 4.0


@dataclass(frozen=True)
class Row:
    """One table row: ``label`` flies registry controller ``controller`` with the gains of
    vehicle YAML ``config``."""

    label: str
    controller: str
    config: str = VEHICLE


ROWS: list[Row] = [
    Row("motor_sta", "motor_sta"),
    Row("motor_sta_no_estimator", "motor_sta_no_estimator"),
    Row("motor_sta_linear", "motor_sta_linear"),
    Row("se3", "se3"),
    Row("pid", "pid"),
    Row("se3_realistic", "se3_realistic"),
    Row("pid_realistic", "pid_realistic"),
    # retuned with `tune` on paper_square_realistic + configs/spreads/model_error.yaml
    Row("se3_tuned_model_error", "se3", "configs/tuned/se3_model_error.yaml"),
    Row("pid_tuned_model_error", "pid", "configs/tuned/pid_model_error.yaml"),
    # the law designed for real sensing (configs/paper_quad_sensing.yaml) and its ablations
    Row("motor_sta_sensing", "motor_sta", SENSING),
    Row("motor_sta_sensing_no_predictor", "motor_sta_no_predictor", SENSING),
    Row("motor_sta_sensing_explicit", "motor_sta_explicit", SENSING),
    Row("motor_sta_sensing_yaw_coupled", "motor_sta_yaw_coupled", SENSING),
    # the paper's gains with the yaw axis designed for a lagged rotor pair (sensing_mild)
    Row("motor_sta_sensing_mild", "motor_sta", SENSING_MILD),
    Row("motor_sta_sensing_mild_yaw_coupled", "motor_sta_yaw_coupled", SENSING_MILD),
    # pid retuned on the sensing family with the law's cost and budget (configs/spaces/)
    Row("pid_sensing_family", "pid", "configs/tuned/pid_sensing_family.yaml"),
    # the law and both baselines on a bandwidth grid of sensing_severe
    Row("motor_sta_sensing_severe", "motor_sta", "configs/paper_quad_sensing_severe.yaml"),
    Row("pid_severe", "pid", "configs/tuned/pid_severe.yaml"),
    Row("se3_severe", "se3", "configs/tuned/se3_severe.yaml"),
    Row("motor_sta_world_origin", "motor_sta_world_origin"),
]


def fleet(scenario: str, rows: list[Row], files: list[VehicleFile], draws: list, out: Path) -> None:
    """Every row on the scenario's draws in one batch; each row's runs to
    ``out/<scenario>/<label>.csv``."""
    sc = load_scenario(f"configs/scenarios/{scenario}.yaml")
    k = len(draws)
    names = [r.controller for r in rows for _ in range(k)]
    vfs = [vf for vf in files for _ in range(k)]
    t0 = time.perf_counter()
    results = fly_fleet(names, vfs, sc, draws * len(rows), rate_hz=sc.controller_rate_hz)
    wall = time.perf_counter() - t0
    print(f"{scenario}: {len(results)} flights in {wall:.0f} s", file=sys.stderr)
    (out / scenario).mkdir(parents=True, exist_ok=True)
    for i, r in enumerate(rows):
        write_csv(out / scenario / f"{r.label}.csv", results[i * k : (i + 1) * k])


def cells(out: Path, scenario: str, rows: list[Row]) -> dict[str, list[dict[str, str]]]:
    """The saved runs of each row (a row not flown yet is left out, with a warning)."""
    got = {}
    for r in rows:
        path = out / scenario / f"{r.label}.csv"
        if not path.exists():
            print(f"{scenario}: no runs of {r.label} in {path}: row left out", file=sys.stderr)
            continue
        with path.open() as f:
            got[r.label] = list(csv.DictReader(f))
    return got


def _cell(values: list[float], scale: float, digits: int) -> str:
    x = np.array(values, dtype=float)
    x = x[~np.isnan(x)]
    if not x.size:
        return "-"

    def fmt(v: float) -> str:
        return "never" if v == math.inf else f"{scale * v:.{digits}f}"

    return f"{fmt(percentile(x, 50))} ({fmt(percentile(x, 95))})"


#: Table columns: header, metric, scale, digits.
COLUMNS = (
    ("RMSE [mm]", "rmse_position_m", 1000.0, 2),
    ("max err t>=10 s [mm]", "max_error_after_perturbation_m", 1000.0, 1),
    ("recovery [s]", "recovery_time_s", 1.0, 2),
    ("mean offset [mm]", "mean_offset_m", 1000.0, 2),
    ("RMSE yaw [mrad]", "rmse_yaw_rad", 1000.0, 2),
    ("saturated [%]", "saturation_fraction", 100.0, 2),
    ("TV [krad/s]", "control_total_variation", 1e-3, 1),
)


def table(scenario: str, by_row: dict[str, list[dict[str, str]]]) -> str:
    """One markdown table: median (p95) per metric, failed runs per row."""
    lines = [
        f"**{scenario}**",
        "",
        "| controller | failed / runs | " + " | ".join(c[0] for c in COLUMNS) + " |",
        "|---|---:|" + "---:|" * len(COLUMNS),
    ]
    for label, runs in by_row.items():
        failed = sum(r["failed"] == "True" for r in runs)
        crashed = sum(r["crashed"] == "True" for r in runs)
        fail = f"{failed} / {len(runs)}" + (f" ({crashed} crashed)" if crashed else "")
        cols = [_cell([float(r[m]) for r in runs], s, d) for _, m, s, d in COLUMNS]
        lines.append(f"| {label} | {fail} | " + " | ".join(cols) + " |")
    lines.append("")
    return "\n".join(lines)


def _with_gains(vf: VehicleFile, kind: str, gains: object) -> VehicleFile:
    controller = vf.controller.model_copy(update={kind: gains})
    return vf.model_copy(update={"controller": controller})


def scan(draws: list, out: Path) -> str:
    """Median position RMSE [mm] of both baselines over the bandwidth grid, one batch."""
    from mcopter_offboard.config.baseline_gains import (
        pid_gains_for_bandwidth,
        se3_gains_for_bandwidth,
    )

    vf = load_vehicle_file(VEHICLE)
    grid = [(w, a) for w in SCAN_POSITION for a in SCAN_ATTITUDE]
    rows, files = [], []
    for kind, make in (("se3", se3_gains_for_bandwidth), ("pid", pid_gains_for_bandwidth)):
        for w, a in grid:
            rows.append(Row(f"{kind} w={w:g} a={a:g}", kind))
            files.append(_with_gains(vf, kind, make(w, a, SCAN_YAW)))
    fleet("paper_square_realistic", rows, files, draws, out / "scan")
    by_row = cells(out / "scan", "paper_square_realistic", rows)
    lines = []
    for kind in ("se3", "pid"):
        lines += [
            f"{kind}: median position RMSE [mm] over {len(draws)} runs on "
            "paper_square_realistic (rows: position w, columns: attitude a [rad/s]; in "
            "brackets the failed runs when any; '-' = median above 1 m)",
            "",
            "| w \\ a | " + " | ".join(f"{a:g}" for a in SCAN_ATTITUDE) + " |",
            "|---|" + "---:|" * len(SCAN_ATTITUDE),
        ]
        for w in SCAN_POSITION:
            texts = []
            for a in SCAN_ATTITUDE:
                runs = by_row[f"{kind} w={w:g} a={a:g}"]
                med = percentile(np.array([float(r["rmse_position_m"]) for r in runs]), 50)
                failed = sum(r["failed"] == "True" for r in runs)
                text = "-" if not med < 1.0 else f"{1000.0 * med:.1f}"
                texts.append(text + (f" ({failed})" if failed else ""))
            lines.append(f"| {w:g} | " + " | ".join(texts) + " |")
        lines.append("")
    return "\n".join(lines)


def write_between_markers(path: Path, text: str, name: str = "results") -> None:
    """Replace the text between the ``name`` markers of ``path`` (re-read right before)."""
    begin, end_marker = f"<!-- {name}:begin -->", f"<!-- {name}:end -->"
    doc = path.read_text()
    start, end = doc.index(begin) + len(begin), doc.index(end_marker)
    path.write_text(doc[:start] + "\n" + text + "\n" + doc[end:])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=20, help="draws per cell")
    p.add_argument("--spread", default="configs/spreads/seeds.yaml", help="SPREAD.yaml")
    p.add_argument("--scenarios", default=",".join(SCENARIOS), help="comma list")
    p.add_argument("--rows", help="comma list of row labels (default: every row of ROWS)")
    p.add_argument("--out", type=Path, default=Path("out/results"), help="runs.csv per scenario")
    p.add_argument("--write", type=Path, help="markdown file with the results markers")
    p.add_argument("--scan", action="store_true", help="run the baselines' bandwidth grid")
    p.add_argument(
        "--table-only", action="store_true", help="fly nothing: the tables from the saved runs"
    )
    args = p.parse_args(argv)
    draws = load_spread(args.spread).draws(args.runs)
    if args.scan:
        text = scan(draws, args.out)
        print(text)
        if args.write:
            write_between_markers(args.write, text, "scan")
        return 0
    scenarios = args.scenarios.split(",")
    rows = ROWS if not args.rows else [r for r in ROWS if r.label in args.rows.split(",")]
    if not args.table_only:
        files = [load_vehicle_file(r.config) for r in rows]
        for s in scenarios:
            fleet(s, rows, files, draws, args.out)
    text = "\n".join(table(s, cells(args.out, s, ROWS)) for s in scenarios)
    print(text)
    if args.write:
        write_between_markers(args.write, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
