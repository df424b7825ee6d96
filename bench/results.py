"""The results table of docs/results.md: every controller on the comparison scenarios.

    .venv/bin/python bench/results.py [--controllers motor_sta,se3,...] [--scenarios ...]
                                      [--out out/results] [--seed 0] [--write docs/results.md]

Each cell is one run of the ``simulate`` command, exactly

    mcopter-offboard simulate --config configs/paper_quad.yaml \\
        --scenario configs/scenarios/<scenario>.yaml --controller <controller> \\
        --out out/results/<scenario>/<controller> --seed 0

(metrics.json, time series and figures land in that directory). ``--write`` replaces the
text between the ``<!-- results:begin -->`` and ``<!-- results:end -->`` markers of the
given markdown file.

``--scan`` instead runs the bandwidth grid behind ``se3_realistic`` / ``pid_realistic``:
both baselines with ``*_gains_for_bandwidth(w, a, 4)`` on paper_square_realistic for
position w in {3, 4, 5, 6, 8, 10} and attitude a in {12, 15, 20, 25, 30} rad/s, the position
RMSE of each cell (``--write`` fills the ``scan`` markers).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mcopter_offboard.cli import main as cli_main
from mcopter_offboard.control.registry import controller_names

VEHICLE = "configs/paper_quad.yaml"
SCENARIOS = ("paper_square", "paper_square_realistic", "figure_eight_wind")
SCAN_POSITION = (3.0, 4.0, 5.0, 6.0, 8.0, 10.0)
SCAN_ATTITUDE = (12.0, 15.0, 20.0, 25.0, 30.0)
SCAN_YAW = 4.0


def run_one(scenario: str, controller: str, out: Path, seed: int) -> dict:
    """Run the simulate command for one cell; returns its metrics.json."""
    cell = out / scenario / controller
    argv = [
        "simulate",
        "--config",
        VEHICLE,
        "--scenario",
        f"configs/scenarios/{scenario}.yaml",
        "--controller",
        controller,
        "--out",
        str(cell),
        "--seed",
        str(seed),
    ]
    code = cli_main(argv)
    metrics_file = cell / "metrics.json"
    metrics = json.loads(metrics_file.read_text()) if metrics_file.exists() else {}
    if code != 0 and not (code == 1 and metrics.get("crashed")):  # a crash is a result too
        raise SystemExit(f"simulate failed ({code}): {' '.join(argv)}")
    return metrics


def _mm(v: float | None) -> str:
    return "-" if v is None else f"{1000.0 * v:.2f}"


def _s(v: float | None) -> str:
    return "never" if v is None else f"{v:.2f}"


def table(results: dict[str, dict[str, dict]]) -> str:
    """One markdown table per scenario."""
    lines = []
    for scenario, rows in results.items():
        lines += [
            f"**{scenario}**",
            "",
            "| controller | RMSE [mm] | max err t>=10 s [mm] | recovery [s] | mean offset [mm] "
            "| RMSE yaw [mrad] | max rotor [rad/s] | saturated [%] | TV [rad/s] |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for name, m in rows.items():
            crashed = " (crashed)" if m["crashed"] else ""
            lines.append(
                f"| {name}{crashed} | {_mm(m['rmse_position_m'])} "
                f"| {_mm(m['max_error_after_perturbation_m'])} | {_s(m['recovery_time_s'])} "
                f"| {_mm(m['mean_offset_m'])} | {_mm(m['rmse_yaw_rad'])} "
                f"| {m['max_rotor_speed_rad_s']:.0f} | {100.0 * m['saturation_fraction']:.2f} "
                f"| {m['control_total_variation']:.0f} |"
            )
        lines.append("")
    return "\n".join(lines)


def scan(seed: int) -> str:
    """RMSE [mm] of both baselines over the bandwidth grid on the realistic twin."""
    from mcopter_offboard.config import load_scenario, load_vehicle_file
    from mcopter_offboard.config.baseline_gains import (
        pid_gains_for_bandwidth,
        se3_gains_for_bandwidth,
    )
    from mcopter_offboard.control.allocation import Allocator
    from mcopter_offboard.control.pid import PIDController
    from mcopter_offboard.control.se3 import SE3Controller
    from mcopter_offboard.harness import run_closed_loop
    from mcopter_offboard.metrics import compute_metrics

    vf = load_vehicle_file(VEHICLE)
    sc = load_scenario("configs/scenarios/paper_square_realistic.yaml")
    kinds = {
        "se3": lambda w, a: SE3Controller(
            vf.vehicle, se3_gains_for_bandwidth(w, a, SCAN_YAW), Allocator(vf.vehicle)
        ),
        "pid": lambda w, a: PIDController(
            vf.vehicle, pid_gains_for_bandwidth(w, a, SCAN_YAW), Allocator(vf.vehicle)
        ),
    }
    lines = []
    for kind, make in kinds.items():
        lines += [
            f"{kind}: position RMSE [mm] on paper_square_realistic (rows: position w, "
            "columns: attitude a [rad/s]; '-' = above 1 m, i.e. unstable)",
            "",
            "| w \\ a | " + " | ".join(f"{a:g}" for a in SCAN_ATTITUDE) + " |",
            "|---|" + "---:|" * len(SCAN_ATTITUDE),
        ]
        for w in SCAN_POSITION:
            cells = []
            for a in SCAN_ATTITUDE:
                rmse = compute_metrics(run_closed_loop(vf, sc, make(w, a), seed=seed))
                value = rmse.rmse_position_m
                cells.append("-" if not value < 1.0 else f"{1000.0 * value:.1f}")
                print(f"{kind} w={w:g} a={a:g}: {cells[-1]}", file=sys.stderr)
            lines.append(f"| {w:g} | " + " | ".join(cells) + " |")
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
    p.add_argument("--controllers", default=",".join(controller_names()), help="comma list")
    p.add_argument("--scenarios", default=",".join(SCENARIOS), help="comma list")
    p.add_argument("--out", type=Path, default=Path("out/results"), help="run directories")
    p.add_argument("--seed", type=int, default=0, help="seed of every run")
    p.add_argument("--write", type=Path, help="markdown file with the results markers")
    p.add_argument("--scan", action="store_true", help="run the baselines' bandwidth grid")
    args = p.parse_args(argv)
    if args.scan:
        text = scan(args.seed)
        print(text)
        if args.write:
            write_between_markers(args.write, text, "scan")
        return 0
    results: dict[str, dict[str, dict]] = {}
    for scenario in args.scenarios.split(","):
        results[scenario] = {
            name: run_one(scenario, name, args.out, args.seed)
            for name in args.controllers.split(",")
        }
    text = table(results)
    print(text)
    if args.write:
        write_between_markers(args.write, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
