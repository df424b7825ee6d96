"""Speed of the batched closed loop: N flights of one scenario in one process (issue 12).

    .venv/bin/python bench/fleet.py [--runs 1000] [--controllers motor_sta,se3,pid]
                                    [--scenario paper_square_realistic] [--duration S]
                                    [--write docs/benchmarks.md]

Each controller flies ``--runs`` seeds (``Draw.nominal_draws``: seeds 0 .. N - 1, nominal
vehicle) of the scenario with :func:`mcopter_offboard.fleet.fly_fleet`, in a fresh process
of its own (so that its peak resident memory is its own). Reported: wall and CPU time, the
time per vehicle control step (wall / (N x control steps): plant, sensors, controller and
metrics included) and its split (plant steps, sensor polls, controller updates, the rest:
metrics, reference, bookkeeping), and the peak resident set size. ``--write`` replaces the
text between the ``<!-- fleet:begin -->`` and ``<!-- fleet:end -->`` markers.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

ROOT = Path(__file__).resolve().parents[1]
VEHICLE = ROOT / "configs/paper_quad.yaml"


def _timed(owner: Any, name: str, totals: dict[str, float], key: str) -> None:
    """Wrap ``owner.name`` so that its calls add their wall time to ``totals[key]``."""
    inner: Callable = getattr(owner, name)

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return inner(*args, **kwargs)
        finally:
            totals[key] += time.perf_counter() - t0

    setattr(owner, name, wrapper)


def one(controller: str, runs: int, scenario_name: str, duration_s: float | None) -> dict:
    """Fly the fleet here; the figures as a dict."""
    import mcopter_offboard.fleet.runner as runner
    from mcopter_offboard.config import load_scenario, load_vehicle_file
    from mcopter_offboard.fleet import Draw, fly_fleet
    from mcopter_sim.batch import BatchPlant
    from mcopter_sim.sensors import BatchSensorModel

    vf = load_vehicle_file(VEHICLE)
    sc = load_scenario(ROOT / f"configs/scenarios/{scenario_name}.yaml")
    if duration_s is not None:
        sc = sc.model_copy(update={"duration_s": duration_s})
    totals = {"plant": 0.0, "sensors": 0.0, "controller": 0.0}
    _timed(BatchPlant, "step", totals, "plant")
    _timed(BatchSensorModel, "poll", totals, "sensors")
    make = runner.make_batch_controller

    def make_timed(*args: Any, **kwargs: Any) -> Any:
        ctrl = make(*args, **kwargs)
        _timed(ctrl, "update", totals, "controller")
        return ctrl

    runner.make_batch_controller = make_timed
    draws = Draw.nominal_draws(runs)
    t0, c0 = time.perf_counter(), time.process_time()
    results = fly_fleet(controller, [vf] * runs, sc, draws, rate_hz=sc.controller_rate_hz)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    steps = round(sc.duration_s * sc.controller_rate_hz)
    rmse = sorted(r.metrics.rmse_position_m for r in results)
    return {
        "controller": controller,
        "runs": runs,
        "scenario": sc.name,
        "duration_s": sc.duration_s,
        "wall_s": wall,
        "cpu_s": cpu,
        "us_per_vehicle_step": 1e6 * wall / (runs * steps),
        "split_s": {**totals, "other": wall - sum(totals.values())},
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "failed": sum(r.failed for r in results),
        "rmse_median_mm": 1000.0 * rmse[len(rmse) // 2],
        "load_average": os.getloadavg()[0],
    }


def table(rows: list[dict]) -> str:
    head = (
        "| controller | N | wall [s] | CPU [s] | us / vehicle control step | plant / sensors / "
        "controller / other [s] | peak RSS [MB] | failed | median RMSE [mm] |\n"
        "|---|---:|---:|---:|---:|---|---:|---:|---:|"
    )
    lines = [head]
    for r in rows:
        s = r["split_s"]
        lines.append(
            f"| {r['controller']} | {r['runs']} | {r['wall_s']:.1f} | {r['cpu_s']:.1f} "
            f"| {r['us_per_vehicle_step']:.2f} | {s['plant']:.1f} / {s['sensors']:.1f} / "
            f"{s['controller']:.1f} / {s['other']:.1f} | {r['peak_rss_mb']:.0f} | {r['failed']} "
            f"| {r['rmse_median_mm']:.2f} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=1000, help="flights per controller")
    p.add_argument("--controllers", default="motor_sta,se3,pid", help="comma list")
    p.add_argument("--scenario", default="paper_square_realistic", help="configs/scenarios/ name")
    p.add_argument("--duration", type=float, help="override the scenario's duration [s]")
    p.add_argument("--write", type=Path, help="markdown file with the fleet markers")
    p.add_argument("--one", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.one:
        print(json.dumps(one(args.one, args.runs, args.scenario, args.duration)))
        return 0
    rows = []
    for name in args.controllers.split(","):
        cmd = [sys.executable, __file__, "--one", name, "--runs", str(args.runs)]
        cmd += ["--scenario", args.scenario]
        if args.duration is not None:
            cmd += ["--duration", str(args.duration)]
        out = subprocess.run(cmd, capture_output=True, text=True, check=True, timeout=7200)
        rows.append(json.loads(out.stdout.strip().splitlines()[-1]))
        print(json.dumps(rows[-1]), file=sys.stderr)
    text = table(rows)
    print(text)
    if args.write:
        doc = args.write.read_text()
        begin, end = "<!-- fleet:begin -->", "<!-- fleet:end -->"
        start, stop = doc.index(begin) + len(begin), doc.index(end)
        args.write.write_text(doc[:start] + "\n" + text + "\n" + doc[stop:])
    return 0


if __name__ == "__main__":
    sys.exit(main())
