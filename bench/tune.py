"""Speed of ``tune``: trials per minute with ``--jobs 1`` and ``--jobs 2`` (issue 12).

    .venv/bin/python bench/tune.py [--trials 16] [--runs-per-trial 4] [--batch 4]
                                   [--scenario configs/scenarios/paper_square_realistic.yaml]

Runs ``mcopter-offboard tune`` on ``configs/spaces/se3.yaml`` (se3 from se3_realistic's
gains) once per job count, each on a fresh SQLite study in a temp dir, with the same
trials, draws and batch, and prints per run: the trial phase (the first trial's start to
the last one's end, from the study), trials per minute over it, the command's wall time,
and the speed-up of ``--jobs 2`` over ``--jobs 1`` (ratio of the trials per minute). The
machine's load average is printed beside: other work on its cores lowers the speed-up.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import optuna
from optuna.trial import TrialState

ROOT = Path(__file__).resolve().parents[1]
VEHICLE = "configs/paper_quad.yaml"
SPACE = "configs/spaces/se3.yaml"


def run(jobs: int, args: argparse.Namespace, out: Path) -> tuple[float, float]:
    """One tune; returns (trial-phase seconds, wall seconds)."""
    argv = [
        sys.executable, "-m", "mcopter_offboard.cli", "tune", "--config", VEHICLE,
        "--scenario", args.scenario, "--space", SPACE, "--trials", str(args.trials),
        "--runs-per-trial", str(args.runs_per_trial), "--batch", str(args.batch),
        "--jobs", str(jobs), "--sampler-seed", "0", "--out", str(out),
    ]  # fmt: skip
    t0 = time.perf_counter()
    subprocess.run(argv, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    study = optuna.load_study(storage=f"sqlite:///{out / 'study.sqlite3'}", study_name="se3")
    done = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    start = min(t.datetime_start for t in done)
    end = max(t.datetime_complete for t in done)
    return (end - start).total_seconds(), wall


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--trials", type=int, default=16)
    p.add_argument("--runs-per-trial", type=int, default=4)
    p.add_argument("--batch", type=int, default=4)
    p.add_argument("--scenario", default="configs/scenarios/paper_square_realistic.yaml")
    args = p.parse_args()
    rate = {}
    with tempfile.TemporaryDirectory(prefix="bench-tune-") as tmp:
        for jobs in (1, 2):
            load = os.getloadavg()[0]
            phase, wall = run(jobs, args, Path(tmp) / f"jobs{jobs}")
            rate[jobs] = 60.0 * args.trials / phase
            print(
                f"tune --jobs {jobs}: {args.trials} trials x {args.runs_per_trial} draws "
                f"(batch {args.batch}) in {phase:.1f} s = {rate[jobs]:.2f} trials/min "
                f"(command {wall:.1f} s; load average {load:.1f} at the start)"
            )
    print(f"speed-up of --jobs 2 over --jobs 1: {rate[2] / rate[1]:.2f} x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
