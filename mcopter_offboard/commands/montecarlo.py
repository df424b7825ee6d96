"""``mcopter-offboard montecarlo``: a fleet of seeded flights, each controller on the same draws.

Run i of every controller flies the same draw (common random numbers: seed, model error,
sensing, start; :mod:`mcopter_offboard.fleet.spread`). Writes into ``--out DIR``:

- ``runs.csv``: one row per (controller, run): every metric, the draw, crashed / diverged /
  failed (an undefined metric is nan, a recovery that never happens inf);
- ``summary.json``: per controller the crash, divergence and failure counts with the failing
  draws, and p5 / p50 / p95 / max of every metric; the command line;
- ``figures/<metric>.png``: the empirical CDF of each metric, controllers side by side.

``--jobs J`` splits the runs into J worker processes (each one batch of its runs for all
controllers). Exit codes: see :data:`EPILOG`.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import multiprocessing
import queue
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from pathlib import Path

from ..cli import nonempty_path
from .outdir import make_out_dir

EPILOG = """\
exit codes:
  0  flown; runs.csv, summary.json and the figures written (crashes are results)
  2  bad input: unreadable or invalid YAML (vehicle, scenario, spread), unknown
     controller, bad --runs / --jobs / --out
"""
#: Most runs of one fleet (1e6 flights of 20 s are weeks of CPU).
MAX_RUNS = 1_000_000
#: Most worker processes.
MAX_JOBS = 256
#: How long the progress loop waits for news before it checks the workers again [s].
POLL_S = 0.5


def _bounded_int(name: str, hi: int) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if not 1 <= value <= hi:
            raise argparse.ArgumentTypeError(f"{name} is 1 .. {hi} (got {value})")
        return value

    return parse


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "montecarlo",
        help="a fleet of seeded flights: runs.csv, summary.json (percentiles), ECDF figures",
        description="Fly --runs draws of SPREAD.yaml with every --controller (the same draws\n"
        "for each) in batches, and write runs.csv, summary.json and figures into --out.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--config", required=True, type=nonempty_path, help="vehicle YAML (nominal)")
    p.add_argument("--scenario", required=True, type=nonempty_path, help="scenario YAML")
    p.add_argument(
        "--spread", required=True, type=nonempty_path, help="SPREAD.yaml (configs/spreads/)"
    )
    p.add_argument(
        "--runs", required=True, type=_bounded_int("--runs", MAX_RUNS), help="draws per controller"
    )
    p.add_argument(
        "--controller",
        action="append",
        required=True,
        help="controller name; repeat for several (they fly the same draws)",
    )
    p.add_argument(
        "--jobs", type=_bounded_int("--jobs", MAX_JOBS), default=1, help="worker processes"
    )
    p.add_argument("--out", required=True, type=nonempty_path, help="output directory (created)")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.set_defaults(run=run)


def _error(message: str) -> int:
    print(f"mcopter-offboard montecarlo: error: {message}", file=sys.stderr)
    return 2


_progress_queue: multiprocessing.Queue | None = None


def _init_worker(q: multiprocessing.Queue) -> None:
    global _progress_queue
    _progress_queue = q


def _fly_chunk(
    config: str,
    scenario: str,
    controllers: Sequence[str],
    draws: list,
    progress: Callable[[float], object] | None = None,
) -> list:
    """One batch: every controller on ``draws`` (files loaded here: a worker process gets
    paths); a worker reports its progress through the queue of :func:`_init_worker`."""
    from ..config import load_scenario, load_vehicle_file
    from ..fleet import fly_fleet

    vf, sc = load_vehicle_file(config), load_scenario(scenario)
    if progress is None and _progress_queue is not None:
        progress = _progress_queue.put
    return fly_fleet(
        [c for c in controllers for _ in draws],
        [vf] * (len(controllers) * len(draws)),
        sc,
        list(draws) * len(controllers),
        progress=progress,
        rate_hz=sc.controller_rate_hz,
    )


def _fly(args: argparse.Namespace, draws: list, total_s: float) -> list:
    from tqdm import tqdm

    chunks = [c for c in (draws[j :: args.jobs] for j in range(args.jobs)) if c]
    bar = tqdm(total=round(total_s), unit="flight-s", desc="montecarlo", file=sys.stderr)
    work = (str(args.config), str(args.scenario), args.controller)
    with bar:
        if args.jobs == 1:
            return _fly_chunk(*work, chunks[0], bar.update)
        ctx = multiprocessing.get_context("fork")
        q: multiprocessing.Queue = ctx.Queue()
        with ProcessPoolExecutor(
            len(chunks), mp_context=ctx, initializer=_init_worker, initargs=(q,)
        ) as pool:
            futures: list[Future] = [pool.submit(_fly_chunk, *work, c) for c in chunks]
            while not all(f.done() for f in futures):
                with contextlib.suppress(queue.Empty):
                    bar.update(q.get(timeout=POLL_S))
            bar.update(bar.total - bar.n)
            results = [r for f in futures for r in f.result()]
    return sorted(results, key=lambda r: (args.controller.index(r.controller), r.draw.index))


def _mm(value: float | None) -> str:
    return "n/a" if value is None or not math.isfinite(value) else f"{1000.0 * value:.2f} mm"


def _command(args: argparse.Namespace) -> str:
    """The command line that reproduces this fleet."""
    parts = ["mcopter-offboard montecarlo", f"--config {args.config}"]
    parts += [f"--scenario {args.scenario}", f"--spread {args.spread}", f"--runs {args.runs}"]
    parts += [f"--controller {c}" for c in args.controller]
    parts += [f"--jobs {args.jobs}", f"--out {args.out}"]
    return " ".join(parts)


def run(args: argparse.Namespace) -> int:
    from ..config import load_scenario, load_vehicle_file
    from ..control.registry import unknown_controller
    from ..fleet import load_spread
    from ..fleet.summary import figures, summarize, write_csv
    from ..metrics import json_safe

    load_vehicle_file(args.config)
    scenario = load_scenario(args.scenario)
    spread = load_spread(args.spread)
    for name in args.controller:
        if (unknown := unknown_controller(name)) is not None:
            return _error(f"--controller: {unknown}")
    if len(set(args.controller)) != len(args.controller):
        return _error("--controller: a controller is given twice")
    out = Path(args.out)
    if (why := make_out_dir(out)) is not None:
        return _error(why)
    draws = spread.draws(args.runs)
    args.jobs = min(args.jobs, args.runs)
    total_s = scenario.duration_s * args.runs * len(args.controller)
    results = _fly(args, draws, total_s)
    write_csv(out / "runs.csv", results)
    summary = {"command": _command(args), **summarize(results)}
    text = json.dumps(json_safe(summary), indent=2, allow_nan=False)
    (out / "summary.json").write_text(text + "\n")
    if not args.no_figures:
        figures(results, out / "figures")
    for name in args.controller:
        s = summary[name]
        rmse = s["metrics"]["rmse_position_m"]  # type: ignore[index]
        print(
            f"{name}: {s['runs']} runs, rmse p50 {_mm(rmse['p50'])} p95 {_mm(rmse['p95'])}, "
            f"{s['failed']} failed ({s['crashed']} crashed, {s['diverged']} diverged)"
        )
    print(f"-> {out}")
    return 0
