"""An Optuna study driven by ask/tell, a batch of trials at a time, on any storage.

Storage: an SQLAlchemy URL (``sqlite:///DIR/study.sqlite3``, ``postgresql+psycopg2://...``,
``mysql+pymysql://...``) is Optuna's RDB storage; ``journal:PATH`` is its journal file
storage (one append-only file, for workers that share a file system but no server).

Budget: ``n_trials`` is the study's total of finished (COMPLETE) trials. A worker asks up
to ``batch`` trials while finished + running trials (every worker's) stay below it, flies
them as one batch, and tells each its cost. Two workers that ask at the same instant can
overshoot: a trial whose number finds ``n_trials`` finished or running trials before it is
told FAIL at once (user attribute ``surplus``), never flown, so the study ends with exactly
``n_trials`` COMPLETE trials. An interrupt (SIGINT) or an error while a batch flies tells
its trials FAIL (``interrupted``); finished trials stay, and a rerun continues the count.
Each tell is shielded from SIGINT (an interrupt there waits until the tell is stored).
A worker killed outright (SIGKILL, a machine lost) leaves its batch RUNNING: on RDB storages
each running trial's heartbeat is recorded every :data:`HEARTBEAT_S`, and a worker about to
ask fails every trial silent for :data:`GRACE_S` (Optuna's ``fail_stale_trials``), so the
budget is not held by the dead.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import threading
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import optuna
import sqlalchemy
from optuna.trial import FrozenTrial, Trial, TrialState

from ..config import ConfigError
from .cost import trial_cost
from .evaluate import Evaluator
from .space import SearchSpace

#: Trial states that use up the budget.
_BUDGET_STATES = (TrialState.COMPLETE, TrialState.RUNNING)
#: SQLite's wait for a lock held by another worker [s] (a tell takes milliseconds).
SQLITE_LOCK_TIMEOUT_S = 60.0
#: Attempts to open a storage (see :func:`make_storage`).
STORAGE_ATTEMPTS = 3
#: Period of a running trial's heartbeat [s] (RDB storages) and the silence after which a
#: running trial counts as its worker's death [s]: several heartbeats, far above any pause
#: of a loaded machine.
HEARTBEAT_S = 20
GRACE_S = 120


def make_storage(url: str) -> optuna.storages.BaseStorage:
    """Optuna storage of ``url`` (see the module docstring); ConfigError if unusable.

    Workers started together on a new database race to create its tables: a failed
    attempt is retried (:data:`STORAGE_ATTEMPTS`, 1 s apart) before it is an error."""
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    for _ in range(STORAGE_ATTEMPTS - 1):
        with contextlib.suppress(ConfigError):
            return _storage(url)
        time.sleep(1.0)
    return _storage(url)


def _storage(url: str) -> optuna.storages.BaseStorage:
    try:
        if url.startswith("journal:"):
            from optuna.storages.journal import JournalFileBackend

            return optuna.storages.JournalStorage(JournalFileBackend(url.removeprefix("journal:")))
        sqlite = url.startswith("sqlite")
        kwargs: dict[str, Any] = {}
        if sqlite:  # no implicit transactions: _serialize begins each one itself
            kwargs = {"connect_args": {"timeout": SQLITE_LOCK_TIMEOUT_S, "isolation_level": None}}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            storage = optuna.storages.RDBStorage(
                url, engine_kwargs=kwargs, heartbeat_interval=HEARTBEAT_S, grace_period=GRACE_S
            )
        if sqlite:
            _serialize(storage.engine)
        return storage
    except Exception as exc:  # any driver's refusal: one line, exit 2
        reason = " ".join(str(exc).split())[:300]
        raise ConfigError(
            f"--storage {url}: cannot open ({type(exc).__name__}: {reason})"
        ) from None


def _serialize(engine: sqlalchemy.Engine) -> None:
    """Every SQLite transaction ``BEGIN IMMEDIATE`` (the write lock at once). Optuna numbers
    a new trial and claims an enqueued one with ``SELECT ... FOR UPDATE``, which SQLite
    ignores: two workers could both claim the start trial (seen with --jobs 2) or take one
    number. Serialised, each read-then-write is atomic (SQLAlchemy's pysqlite recipe)."""

    @sqlalchemy.event.listens_for(engine, "begin")
    def begin(conn: sqlalchemy.Connection) -> None:
        conn.exec_driver_sql("BEGIN IMMEDIATE")


def open_study(
    storage: optuna.storages.BaseStorage,
    name: str,
    problem: dict[str, Any],
    start: dict[str, float] | None,
    n_trials: int,
    seed: int | None = None,
) -> optuna.Study:
    """Create the study (then enqueue ``start`` as its first trial and record ``problem``)
    or load it; a loaded study made for another problem is a ConfigError naming the key.

    Creation is atomic in the storage (a unique study name), so of many workers started
    together exactly one enqueues the start."""
    sampler = optuna.samplers.TPESampler(
        seed=seed,
        constant_liar=True,  # pending trials of a batch count as bad: the batch spreads out
        multivariate=True,
        n_startup_trials=min(10, max(2, n_trials // 3)),
    )
    try:
        study = optuna.create_study(storage=storage, study_name=name, sampler=sampler)
    except optuna.exceptions.DuplicatedStudyError:
        study = optuna.load_study(storage=storage, study_name=name, sampler=sampler)
        _check_problem(name, study.user_attrs.get("problem"), problem)
        return study
    study.set_user_attr("problem", problem)
    if start is not None:
        study.enqueue_trial(start, user_attrs={"start": True})
    return study


def _check_problem(name: str, recorded: dict | None, problem: dict[str, Any]) -> None:
    if recorded is None:
        return  # its creator has not recorded it yet
    for key, value in problem.items():
        if recorded.get(key) != value:
            raise ConfigError(
                f"--study {name}: {key}: the study was made with {recorded.get(key)!r}, "
                f"not {value!r} (use another --study or --out)"
            )


def count(study: optuna.Study, states: Sequence[TrialState]) -> int:
    return len(study.get_trials(deepcopy=False, states=tuple(states)))


@contextlib.contextmanager
def sigint_deferred() -> Iterator[None]:
    """Hold off SIGINT in the block; an interrupt received there is raised after it."""
    got: list[int] = []
    try:
        previous = signal.signal(signal.SIGINT, lambda signum, frame: got.append(signum))
    except ValueError:  # not the main thread: nothing to shield from
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if got:
        raise KeyboardInterrupt


def _ask_batch(study: optuna.Study, space: SearchSpace, n_trials: int, batch: int) -> list[Trial]:
    """Up to ``batch`` new trials within the budget (surplus ones told FAIL). A trial's
    heartbeat is recorded before its gains are sampled (the sampling takes a while)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        optuna.storages.fail_stale_trials(study)
    trials: list[Trial] = []
    try:
        while len(trials) < batch and count(study, _BUDGET_STATES) < n_trials:
            with sigint_deferred():
                with warnings.catch_warnings():
                    warnings.filterwarnings("ignore", "Heartbeat of storage", UserWarning)
                    trial = study.ask()  # (the heartbeats are ours, not Study.optimize's)
                _beat(study, [trial])  # a worker killed from here on leaves a stale trial
                before = [
                    t
                    for t in study.get_trials(deepcopy=False, states=_BUDGET_STATES)
                    if t.number < trial.number
                ]
                if len(before) >= n_trials:
                    trial.set_user_attr("surplus", True)
                    study.tell(trial, state=TrialState.FAIL)
                    break
                trials.append(trial)
                for p in space.parameters:
                    trial.suggest_float(p.name, p.range.low, p.range.high, log=p.range.log)
    except BaseException:
        _fail_interrupted(study, trials)
        raise
    return trials


def _fail_interrupted(study: optuna.Study, trials: Sequence[Trial]) -> None:
    """Tell ``trials`` FAIL (user attribute ``interrupted``), shielded from SIGINT."""
    with sigint_deferred():
        for t in trials:
            t.set_user_attr("interrupted", True)
            study.tell(t, state=TrialState.FAIL)


def _beat(study: optuna.Study, trials: Sequence[Trial]) -> bool:
    """Record the trials' heartbeats now; False on a storage without (the journal)."""
    storage = study._storage
    if getattr(storage, "get_heartbeat_interval", lambda: None)() is None:
        return False
    for t in trials:
        storage.record_heartbeat(t._trial_id)
    return True


@contextlib.contextmanager
def _heartbeats(study: optuna.Study, trials: Sequence[Trial]) -> Iterator[None]:
    """Record the trials' heartbeats every :data:`HEARTBEAT_S` in the block (RDB storages;
    Optuna's own optimize loop does the same per trial)."""
    if not _beat(study, trials):
        yield
        return
    stop = threading.Event()

    def beat() -> None:
        while not stop.wait(HEARTBEAT_S):
            _beat(study, trials)

    thread = threading.Thread(target=beat, name="tune-heartbeat", daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()


@dataclass(frozen=True)
class BatchDone:
    """What a worker reports after each batch: the trials it told and the study's best."""

    told: tuple[FrozenTrial, ...]
    best: FrozenTrial | None
    finished: int


def run_worker(
    study: optuna.Study,
    space: SearchSpace,
    evaluate: Evaluator,
    *,
    n_trials: int,
    batch: int,
    duration_s: float,
    n_rotors: int,
    report: Callable[[BatchDone], None] | None = None,
) -> int:
    """Ask, fly and tell batches until the study has ``n_trials`` finished or running
    trials; returns how many trials this worker finished. Each told trial records its cost
    terms, its draws' RMSE and the worker (``host:pid``) as user attributes."""
    done, worker = 0, f"{socket.gethostname()}:{os.getpid()}"
    while trials := _ask_batch(study, space, n_trials, batch):
        try:
            with _heartbeats(study, trials):
                results = evaluate([space.vehicle(t.params) for t in trials])
        except BaseException:
            _fail_interrupted(study, trials)
            raise
        told = []
        with sigint_deferred():
            for t, metrics in zip(trials, results, strict=True):
                c = trial_cost(metrics, duration_s, n_rotors, space.cost)
                t.set_user_attr("terms", c.terms())
                t.set_user_attr("rmse_position_m", _floats(metrics["rmse_position_m"]))
                t.set_user_attr("worker", worker)
                told.append(study.tell(t, c.cost_mm))
        done += len(told)
        if report is not None:
            finished = count(study, (TrialState.COMPLETE,))
            report(BatchDone(tuple(told), _best(study), finished))
    return done


def _best(study: optuna.Study) -> FrozenTrial | None:
    try:
        return study.best_trial
    except ValueError:  # no trial finished yet
        return None


def _floats(values: np.ndarray) -> list[float | None]:
    return [float(v) if np.isfinite(v) else None for v in np.asarray(values, dtype=float)]
