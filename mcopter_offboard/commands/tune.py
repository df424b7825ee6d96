"""``mcopter-offboard tune``: search a controller's gains with Optuna (ask/tell, batched).

    mcopter-offboard tune --config V.yaml --scenario S.yaml --space SPACE.yaml --trials N
        [--spread SPREAD.yaml] [--runs-per-trial K] [--storage URL] [--study NAME]
        [--jobs J] [--batch B] --out DIR

Each trial sets the SPACE file's gains in the vehicle YAML and flies K draws, the same for
every trial (the SPREAD file's draws ``--seed`` .. ``--seed + K - 1``, or without one the
nominal scenario on those seeds); a batch of B trials x K draws is one fleet. A trial's
value is the cost of :mod:`mcopter_offboard.tune.cost` [mm]. The study lives in
``--storage`` (default: the SQLite file ``DIR/study.sqlite3``), so it can be stopped
(Ctrl-C keeps every finished trial) and resumed by the same command; ``--trials`` is the
study's total. Many machines share one study through a server storage, each running the
same command with the same ``--storage`` and ``--study`` (README). ``--jobs J`` runs J
worker processes here. When the workers stop, the report of the finished trials
(:mod:`mcopter_offboard.tune.report`) is written into ``--out``.

Exit codes: 0 done; 1 a worker failed; 2 bad input (one line: file, key, reason);
130 interrupted (finished trials kept).
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import signal
import sys
import threading
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

from ..cli import nonempty_path, seed

if TYPE_CHECKING:
    import optuna

    from ..config import ScenarioConfig
    from ..fleet import Spread
    from ..tune.space import SearchSpace
    from ..tune.study import BatchDone

EPILOG = """\
exit codes:
  0    the study has its N trials (or every one is running elsewhere); the report
       (best_vehicle.yaml, summary.json, PNGs) written into --out
  1    a worker failed
  2    bad input: unreadable or invalid YAML, bad SPACE file, unusable --storage,
       a study made with other settings
  130  interrupted (SIGINT): the finished trials kept; the same command continues
"""
EXIT_INTERRUPTED = 130
#: Largest --trials, --jobs, --runs-per-trial, --batch.
MAX_TRIALS = 100_000
MAX_JOBS = 64
MAX_RUNS_PER_TRIAL = 10_000
MAX_BATCH = 1024
#: Largest --sampler-seed: numpy's RandomState takes seeds below 2^32 (+ the worker index).
MAX_SAMPLER_SEED = 2**32 - 1 - MAX_JOBS
#: Default file of the embedded storage in --out.
SQLITE_NAME = "study.sqlite3"


def _count(name: str, high: int, low: int = 1) -> type:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{name} is {low} .. {high} (got {value})")
        return value

    return parse  # type: ignore[return-value]


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "tune",
        help="search a controller's gains with Optuna: best gains as a vehicle YAML",
        description="Search the gains named in a SPACE file with Optuna (TPE, ask/tell, a "
        "batch of trials at a time) on a documented cost over K seeded flights per trial; "
        "write the best gains as a vehicle YAML and Optuna's plots into --out.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--config", required=True, type=nonempty_path, help="vehicle YAML (start)")
    p.add_argument("--scenario", required=True, type=nonempty_path, help="scenario YAML")
    p.add_argument("--space", required=True, type=nonempty_path, help="SPACE YAML (gains)")
    p.add_argument(
        "--trials",
        required=True,
        type=_count("--trials", MAX_TRIALS),
        help="N: the study's total of finished trials (a rerun continues up to N)",
    )
    p.add_argument("--spread", type=nonempty_path, help="SPREAD YAML: what each draw perturbs")
    p.add_argument(
        "--runs-per-trial",
        type=_count("--runs-per-trial", MAX_RUNS_PER_TRIAL),
        default=1,
        help="K: flights per trial (draws --seed .. --seed + K - 1), default 1",
    )
    p.add_argument("--seed", type=seed, default=0, help="first draw (default 0)")
    p.add_argument(
        "--sampler-seed",
        type=_count("--sampler-seed", MAX_SAMPLER_SEED, low=0),
        help="seed of the TPE sampler (worker j: + j); default: fresh entropy per worker",
    )
    p.add_argument(
        "--storage",
        help="Optuna storage: an SQLAlchemy URL (postgresql+psycopg2://USER@HOST/DB, "
        f"mysql+pymysql://..., sqlite:///FILE) or journal:FILE; default --out/{SQLITE_NAME}",
    )
    p.add_argument("--study", help="study name (default: the SPACE file's stem)")
    p.add_argument(
        "--jobs",
        type=_count("--jobs", MAX_JOBS),
        default=1,
        help="worker processes here on the storage (default 1)",
    )
    p.add_argument(
        "--batch",
        type=_count("--batch", MAX_BATCH),
        default=8,
        help="trials asked and flown together by a worker (default 8)",
    )
    p.add_argument("--out", required=True, type=nonempty_path, help="output directory (created)")
    p.set_defaults(run=run)


@dataclass(frozen=True)
class WorkerSpec:
    """Everything a worker process needs (picklable)."""

    config: Path
    scenario: Path
    space: Path
    spread: Path | None
    storage: str
    study: str
    trials: int
    runs_per_trial: int
    seed: int
    batch: int
    worker: int
    sampler_seed: int | None = None

    def command(self) -> str:
        """The command line of this tune (the storage left out: its URL may hold a password)."""
        spread = "" if self.spread is None else f" --spread {self.spread}"
        sampler = "" if self.sampler_seed is None else f" --sampler-seed {self.sampler_seed}"
        return (
            f"mcopter-offboard tune --config {self.config} --scenario {self.scenario} "
            f"--space {self.space}{spread} --trials {self.trials} --runs-per-trial "
            f"{self.runs_per_trial} --seed {self.seed}{sampler} --batch {self.batch} "
            f"--study {self.study} --out DIR"
        )


def _problem(
    spec: WorkerSpec, space: SearchSpace, scenario: ScenarioConfig, spread: Spread | None
) -> dict:
    """What a resumed study must share with the one that made it."""
    return {
        "controller": space.controller,
        "parameters": {p.name: p.range.model_dump() for p in space.parameters},
        "cost": space.cost.model_dump(),
        "scenario": scenario.model_dump(mode="json"),
        "spread": None if spread is None else spread.model_dump(mode="json"),
        "runs_per_trial": spec.runs_per_trial,
        "seed": spec.seed,
    }


def _load(spec: WorkerSpec) -> tuple:
    """Inputs, study and evaluator of a worker; ConfigError on any bad input."""
    from ..config import ConfigError, load_scenario, load_vehicle_file, read_yaml
    from ..control.registry import unknown_controller
    from ..fleet import load_spread
    from ..tune.evaluate import FleetEvaluator, trial_draws
    from ..tune.space import load_space
    from ..tune.study import make_storage, open_study

    vehicle = load_vehicle_file(spec.config)
    scenario = load_scenario(spec.scenario)
    spread = None if spec.spread is None else load_spread(spec.spread)
    space = load_space(spec.space, read_yaml(spec.config))
    if (unknown := unknown_controller(space.controller)) is not None:
        raise ConfigError(f"{spec.space}: controller: {unknown}")
    study = open_study(
        make_storage(spec.storage),
        spec.study,
        _problem(spec, space, scenario, spread),
        space.start(),
        spec.trials,
        None if spec.sampler_seed is None else spec.sampler_seed + spec.worker,
    )
    draws = trial_draws(spec.runs_per_trial, spec.seed, spread)
    evaluate = FleetEvaluator(scenario, space.controller, draws)
    return vehicle, scenario, space, study, evaluate


def _work(spec: WorkerSpec) -> int:
    """One worker: load, then fly batches until the budget is spent; returns an exit code."""
    from ..config import ConfigError
    from ..tune.study import run_worker

    try:
        vehicle, scenario, space, study, evaluate = _load(spec)
        run_worker(
            study,
            space,
            evaluate,
            n_trials=spec.trials,
            batch=spec.batch,
            duration_s=scenario.duration_s,
            n_rotors=vehicle.vehicle.n_rotors,
            report=lambda done: _progress(spec, done),
        )
    except ConfigError as exc:
        print(f"mcopter-offboard: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    return 0


#: How often a worker process checks that its parent lives [s].
PARENT_CHECK_S = 1.0


def _child(spec: WorkerSpec) -> None:
    """A worker process of --jobs: if the parent dies (killed), it interrupts itself (its
    batch told FAIL, exit 130) instead of flying on as an orphan."""
    parent = os.getppid()
    signal.signal(signal.SIGINT, signal.default_int_handler)  # even if started ignoring it

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_CHECK_S)
        os.kill(os.getpid(), signal.SIGINT)

    threading.Thread(target=watch, name="tune-parent-watch", daemon=True).start()
    sys.exit(_work(spec))


def _progress(spec: WorkerSpec, done: BatchDone) -> None:
    numbers = ", ".join(str(t.number) for t in done.told)
    best = (
        "" if done.best is None else f"; best {done.best.value:.3f} mm (trial {done.best.number})"
    )
    print(
        f"tune: worker {spec.worker}: trials {numbers} flown; {done.finished}/{spec.trials} "
        f"finished{best}",
        file=sys.stderr,
        flush=True,
    )


def _run_jobs(spec: WorkerSpec, jobs: int) -> int:
    """J worker processes on the storage; SIGINT is passed on to each. The worst exit code."""
    ctx = multiprocessing.get_context("spawn")
    procs = [
        ctx.Process(target=_child, args=(replace(spec, worker=j),), name=f"tune-worker-{j}")
        for j in range(jobs)
    ]
    for proc in procs:
        proc.start()
    interrupted = False
    while any(proc.is_alive() for proc in procs):
        try:
            for proc in procs:
                proc.join()
        except KeyboardInterrupt:
            interrupted = True
            for proc in procs:
                if proc.is_alive() and proc.pid is not None:
                    os.kill(proc.pid, signal.SIGINT)
    codes = [proc.exitcode or 0 for proc in procs]
    if interrupted or EXIT_INTERRUPTED in codes:
        return EXIT_INTERRUPTED
    return max(codes)


def run(args: argparse.Namespace) -> int:
    from ..config import ConfigError

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        print(f"mcopter-offboard: error: --out: {out} is not a directory", file=sys.stderr)
        return 2
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"mcopter-offboard: error: --out: cannot create {out} ({exc})", file=sys.stderr)
        return 2
    storage = args.storage or f"sqlite:///{(out / SQLITE_NAME).resolve()}"
    spec = WorkerSpec(
        config=Path(args.config),
        scenario=Path(args.scenario),
        space=Path(args.space),
        spread=args.spread,
        storage=storage,
        study=args.study or Path(args.space).stem,
        trials=args.trials,
        runs_per_trial=args.runs_per_trial,
        seed=args.seed,
        batch=args.batch,
        worker=0,
        sampler_seed=args.sampler_seed,
    )
    try:
        _load(spec)  # bad input: one line before any worker starts; creates the study
        code = _work(spec) if args.jobs == 1 else _run_jobs(spec, args.jobs)
    except ConfigError as exc:
        print(f"mcopter-offboard: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        code = EXIT_INTERRUPTED
    if code == EXIT_INTERRUPTED:
        return _interrupted(spec)
    if code != 0:
        return code
    return _report(spec, out)


def _study(spec: WorkerSpec) -> optuna.Study:
    import optuna

    from ..tune.study import make_storage

    return optuna.load_study(storage=make_storage(spec.storage), study_name=spec.study)


def _interrupted(spec: WorkerSpec) -> int:
    from optuna.trial import TrialState

    from ..tune.study import count

    done = count(_study(spec), (TrialState.COMPLETE,))
    print(
        f"tune: interrupted: {done}/{spec.trials} trials finished and kept in {spec.storage}; "
        "the same command continues the study",
        file=sys.stderr,
    )
    return EXIT_INTERRUPTED


def _report(spec: WorkerSpec, out: Path) -> int:
    from ..config import read_yaml
    from ..tune.report import (
        BEST_YAML,
        header_lines,
        start_trial,
        summary,
        write_best_vehicle,
        write_plots,
        write_summary,
    )
    from ..tune.space import load_space

    study = _study(spec)
    space = load_space(spec.space, read_yaml(spec.config))
    best = study.best_trial
    header = header_lines(study, best, spec.command())
    yaml_path = write_best_vehicle(space, best, out / BEST_YAML, header)
    write_summary(summary(study, space, best), out)
    for note in write_plots(study, out):
        print(f"tune: {note}", file=sys.stderr)
    start = start_trial(study)
    was = (
        "" if start is None else f" (the input's gains: {start.value:.3f} mm, trial {start.number})"
    )
    print(f"tune: best cost {best.value:.3f} mm, trial {best.number}{was} -> {yaml_path}")
    return 0
