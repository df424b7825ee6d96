"""Workers on one storage: exactly N trials, none twice; SIGINT keeps every finished trial."""

from __future__ import annotations

import contextlib
import signal
import sqlite3
import time

import pytest
from optuna.trial import TrialState
from test_tune_support import (
    assert_exact_budget,
    kill_group,
    study_trials,
    tune_argv,
    tune_process,
    write_inputs,
)

#: Longest wait for a tune child process [s] (a trial flies 3 s in ~ 0.3 s unloaded).
TIMEOUT_S = 240.0


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    return write_inputs(tmp_path_factory.mktemp("tune_inputs"), duration_s=3.0)


@pytest.fixture(scope="module")
def slow_inputs(tmp_path_factory):
    """Trials of 12 s flight (~ 1.2 s each unloaded): after the second finished trial the
    rest of the budget outlasts the 0.05 s poll by far, so the SIGINT cannot land after
    the last trial on an idle machine."""
    return write_inputs(tmp_path_factory.mktemp("tune_slow_inputs"), duration_s=12.0)


def _finish(proc) -> tuple[int, str]:
    try:
        _, err = proc.communicate(timeout=TIMEOUT_S)
    except BaseException:
        kill_group(proc)
        raise
    return proc.returncode, err


def test_two_jobs_finish_exactly_n_trials_none_twice(inputs, tmp_path):
    """--jobs 2 on the embedded SQLite storage, batches of 1: 8 COMPLETE trials, distinct
    numbers and gains, both worker processes flew some, nothing left RUNNING."""
    out = tmp_path / "out"
    proc = tune_process(tune_argv(inputs, out, 8, "--jobs", "2", "--batch", "1",
                                  "--runs-per-trial", "1"))  # fmt: skip
    code, err = _finish(proc)
    assert code == 0, err
    complete = assert_exact_budget(study_trials(f"sqlite:///{out / 'study.sqlite3'}"), 8)
    workers = {t.user_attrs["worker"] for t in complete}
    assert len(workers) == 2, workers
    assert [t.number for t in complete if t.user_attrs.get("start")] == [0]  # claimed once
    assert (out / "best_vehicle.yaml").is_file()


#: Finished trials, and running trials with a heartbeat, in Optuna's SQLite schema.
_COUNTS = (
    "SELECT (SELECT count(*) FROM trials WHERE state = 'COMPLETE'), (SELECT count(*) FROM "
    "trials JOIN trial_heartbeats USING (trial_id) WHERE state = 'RUNNING')"
)


def _counts_in(path) -> tuple[int, int]:
    """(COMPLETE, RUNNING with a heartbeat) in the SQLite file, read only (0, 0 before its
    tables exist)."""
    if not path.exists():
        return 0, 0
    try:
        with contextlib.closing(sqlite3.connect(f"file:{path}?mode=ro", uri=True)) as db:
            return db.execute(_COUNTS).fetchone()
    except sqlite3.OperationalError:  # no such table yet, or locked by a writer
        return 0, 0


def _wait_for_complete(path, n: int, proc, running: int = 0) -> None:
    """Until the study in the SQLite file ``path`` has ``n`` finished trials (and
    ``running`` trials in flight with their heartbeat)."""
    deadline = time.monotonic() + TIMEOUT_S
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()[1]
        done, flying = _counts_in(path)
        if done >= n and flying >= running:
            return
        time.sleep(0.05)
    raise AssertionError(f"fewer than {n} finished trials after {TIMEOUT_S} s")


@pytest.mark.parametrize("jobs", [1, 2])
def test_sigint_keeps_finished_trials_and_the_rerun_completes_them(slow_inputs, tmp_path, jobs):
    """SIGINT to the tune process after >= 2 finished trials: exit 130, the finished trials
    stored, the batch in flight told FAIL (interrupted). The same command then brings the
    study to exactly 8 COMPLETE trials and leaves every earlier one as it was."""
    out = tmp_path / "out"
    argv = tune_argv(
        slow_inputs, out, 8, "--jobs", str(jobs), "--batch", "1", "--runs-per-trial", "1"
    )
    storage = f"sqlite:///{out / 'study.sqlite3'}"
    proc = tune_process(argv)
    _wait_for_complete(out / "study.sqlite3", 2, proc)
    proc.send_signal(signal.SIGINT)
    code, err = _finish(proc)
    assert code == 130, err
    assert "interrupted" in err
    first = {t.number: t for t in study_trials(storage) if t.state == TrialState.COMPLETE}
    assert 2 <= len(first) < 8
    assert all(t.state != TrialState.RUNNING for t in study_trials(storage))
    code, err = _finish(tune_process(argv))
    assert code == 0, err
    complete = assert_exact_budget(study_trials(storage), 8)
    again = {t.number: t for t in complete}
    for number, t in first.items():
        assert again[number].value == t.value
        assert again[number].params == t.params
        assert again[number].datetime_complete == t.datetime_complete  # not flown again


def test_a_killed_workers_running_trials_are_failed_and_the_budget_completes(inputs, tmp_path):
    """SIGKILL mid-batch leaves the batch RUNNING with its heartbeats; once they are older
    than the grace period (aged here in the SQLite file instead of waiting 120 s), the rerun
    fails them (FAIL, no value) and still finishes exactly 8 COMPLETE trials."""
    out = tmp_path / "out"
    argv = tune_argv(inputs, out, 8, "--batch", "1", "--runs-per-trial", "1")
    proc = tune_process(argv)
    _wait_for_complete(out / "study.sqlite3", 2, proc, running=1)
    proc.kill()
    proc.communicate(timeout=TIMEOUT_S)
    storage = f"sqlite:///{out / 'study.sqlite3'}"
    running = [t.number for t in study_trials(storage) if t.state == TrialState.RUNNING]
    with contextlib.closing(sqlite3.connect(out / "study.sqlite3")) as db, db:
        beats = db.execute("UPDATE trial_heartbeats SET heartbeat = datetime(heartbeat, '-1 hour')")
    assert running
    assert beats.rowcount >= len(running)
    code, err = _finish(tune_process(argv))
    assert code == 0, err
    trials = {t.number: t for t in study_trials(storage)}
    assert all(trials[n].state == TrialState.FAIL for n in running)
    assert_exact_budget([t for n, t in trials.items() if n not in running], 8)
