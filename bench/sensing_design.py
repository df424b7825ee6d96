"""The random search behind the moderate sensing design (configs/paper_quad_sensing.yaml).

    .venv/bin/python bench/sensing_design.py [--space configs/spaces/motor_sta_sensing_ranges.yaml]
        [--config configs/paper_quad_sensing.yaml] [--seed 1] [--designs 60] [--pick 56,...]
        [--first-seed 0] [--spread-seed 0] [--draws 40]

Design ``i`` of ``--seed k`` draws every parameter of the SPACE file in its order,
log-uniformly, rounded to 3 decimals (``random.Random(k)``, the same draws whatever
``--pick`` flies). Every design, and the vehicle file itself (row ``file``), flies two sets on
``sensing_moderate`` in one batch: seeds ``--first-seed`` .. +19 (configs/spreads/seeds.yaml's
noise alone) and ``--draws`` draws of configs/spreads/sensing.yaml with its seed set to
``--spread-seed`` (the family's ranges: noise x 0.3-2.2, latency 5-20 ms, motor lag 20-50 ms).
A row gives, on the seeds, failed runs, median (p95) RMSE [mm], the p95 of the largest error
after the +30 % step [mm], the saturation p95 [%] and the median rotor-command total
variation [10^3 rad/s]; on the ranges, failed runs, median RMSE, the worst RMSE flown and the
saturation p95. The pick printed last: of the designs with no failed run on either set and
at most 1.5 % saturation p95 on the ranges, the lowest error after the step. Score on the
default seeds, check the pick on held-out ones (``--first-seed 100 --spread-seed 1000``).
"""

from __future__ import annotations

import argparse
import json
import random
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mcopter_offboard.config import VehicleFile, load_scenario, read_yaml
from mcopter_offboard.fleet import fly_fleet, load_spread
from mcopter_offboard.fleet.summary import summarize
from mcopter_offboard.tune.space import SearchSpace, load_space

SCENARIO = "configs/scenarios/sensing_moderate.yaml"
SPREAD = "configs/spreads/sensing.yaml"
SEEDS = 20
RANGE_SATURATION_MAX = 1.5  # [%], the pick's bound on the ranges' saturation p95


def designs(space: SearchSpace, seed: int, count: int) -> list[dict[str, float]]:
    """The ``count`` designs of ``seed`` (module docstring)."""
    rng = random.Random(seed)
    return [
        {
            p.name: round(p.range.low * (p.range.high / p.range.low) ** rng.random(), 3)
            for p in space.parameters
        }
        for _ in range(count)
    ]


def _indices(text: str) -> list[int]:
    """``--pick``: comma-separated design indices (argparse type)."""
    try:
        picked = [int(i) for i in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a list of indices: {text!r}") from None
    if any(i < 0 for i in picked):
        raise argparse.ArgumentTypeError(f"negative index in {text!r}")
    return picked


def _scores(runs: list) -> dict[str, float]:
    """The row's figures of one set of runs, from the fleet summary (mm, %, 10^3 rad/s)."""
    s = summarize(runs)[runs[0].controller]
    m = s["metrics"]
    flown = [r.metrics.rmse_position_m * 1e3 for r in runs if not r.failed]
    return {
        "failed": s["failed"],
        "rmse": 1e3 * m["rmse_position_m"]["p50"],
        "rmse_p95": 1e3 * m["rmse_position_m"]["p95"],
        "after_p95": 1e3 * m["max_error_after_perturbation_m"]["p95"],
        "sat_p95": 100.0 * m["saturation_fraction"]["p95"],
        "tv": 1e-3 * m["control_total_variation"]["p50"],
        "worst": max(flown, default=float("nan")),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--space", default="configs/spaces/motor_sta_sensing_ranges.yaml")
    ap.add_argument("--config", default="configs/paper_quad_sensing.yaml")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--designs", type=int, default=60)
    ap.add_argument("--pick", type=_indices, help="comma-separated design indices (default all)")
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--spread-seed", type=int, default=0)
    ap.add_argument("--draws", type=int, default=40)
    args = ap.parse_args()
    if args.designs < 0 or args.draws < 1:
        ap.error("--designs must be >= 0 and --draws >= 1")
    if args.pick and max(args.pick) >= args.designs:
        ap.error(f"--pick {max(args.pick)} is not below --designs {args.designs}")

    space = load_space(args.space, read_yaml(args.config))
    every = designs(space, args.seed, args.designs)
    picked = args.pick or range(len(every))
    labels = ["file"] + [f"{args.seed}:{i}" for i in picked]
    files = [VehicleFile.model_validate(space.base)] + [space.vehicle(every[i]) for i in picked]
    seeds = load_spread("configs/spreads/seeds.yaml").model_copy(update={"seed": args.first_seed})
    ranges = load_spread(SPREAD).model_copy(update={"seed": args.spread_seed})
    draws = seeds.draws(SEEDS) + ranges.draws(args.draws)
    sc = load_scenario(SCENARIO)
    k = len(draws)
    runs = fly_fleet(
        [space.controller] * (k * len(files)),
        [f for f in files for _ in range(k)],
        sc,
        draws * len(files),
        rate_hz=sc.controller_rate_hz,
    )
    best = None
    for j, label in enumerate(labels):
        a = _scores(runs[j * k : j * k + SEEDS])
        b = _scores(runs[j * k + SEEDS : (j + 1) * k])
        print(
            f"{label:6s} seeds: failed {a['failed']} rmse {a['rmse']:6.2f} "
            f"({a['rmse_p95']:6.2f}) after p95 {a['after_p95']:6.1f} "
            f"sat p95 {a['sat_p95']:5.2f} tv {a['tv']:6.1f} | ranges: failed {b['failed']} "
            f"rmse {b['rmse']:6.1f} worst {b['worst']:6.1f} "
            f"sat p95 {b['sat_p95']:5.2f}"
        )
        ok = a["failed"] == b["failed"] == 0 and b["sat_p95"] <= RANGE_SATURATION_MAX
        if j and ok and (best is None or a["after_p95"] < best[1]):
            best = (j, a["after_p95"])
    if best is not None:
        j = best[0]
        print(f"pick {labels[j]}: {json.dumps(every[picked[j - 1]])}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
