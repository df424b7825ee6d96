"""One study on a real PostgreSQL server: the many-machines path of ``tune --storage``.

A throwaway cluster in a temp dir (initdb; Unix socket only: ``listen_addresses = ''``, no
TCP port), a database, two ``tune`` processes started together on it with the same
``--storage`` and ``--study`` (the command each machine runs), then the cluster stopped.
Skips, saying why, where no PostgreSQL server binaries exist (``.ci/run`` installs Debian's
``postgresql`` when apt can) or where root has no unprivileged user to run them as
(initdb refuses root).
"""

from __future__ import annotations

import glob
import os
import pwd
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest
from test_tune_support import (
    assert_exact_budget,
    study_trials,
    tune_argv,
    tune_process,
    write_inputs,
)

#: Bound on each server command (initdb, start, createdb, stop) and on each tune [s].
SERVER_TIMEOUT_S = 120.0
TUNE_TIMEOUT_S = 300.0


def _bindir() -> Path | None:
    """The newest PostgreSQL server's bin directory (Debian's layout, else the PATH)."""
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"), key=_version)
    if found:
        return Path(found[-1]).parent
    initdb = shutil.which("initdb")
    return Path(initdb).parent if initdb else None


def _version(path: str) -> float:
    try:
        return float(Path(path).parts[-3])
    except ValueError:
        return 0.0


def _runner() -> tuple[list[str], str | None]:
    """The prefix that runs a server command unprivileged, and the user to chown to."""
    if os.geteuid() != 0:
        return [], None
    if shutil.which("runuser") is None:
        pytest.skip("running as root and no runuser: initdb refuses root")
    try:
        pwd.getpwnam("nobody")
    except KeyError:
        pytest.skip("running as root and no user 'nobody' to run initdb as")
    return ["runuser", "-u", "nobody", "--"], "nobody"


@pytest.fixture
def postgres_url():
    """A fresh database on a throwaway cluster; yields its SQLAlchemy URL."""
    bindir = _bindir()
    if bindir is None:
        pytest.skip("no PostgreSQL server binaries (initdb): .ci/run installs Debian's postgresql")
    prefix, user = _runner()
    root = Path(tempfile.mkdtemp(prefix="tune-pg-"))  # short: a socket path has 107 bytes
    if user is not None:
        shutil.chown(root, user=user)

    def server(*argv: str) -> None:
        subprocess.run([*prefix, *argv], check=True, timeout=SERVER_TIMEOUT_S,
                       capture_output=True, text=True, cwd=root)  # fmt: skip

    data, log = root / "data", root / "server.log"
    options = f"-c listen_addresses='' -c unix_socket_directories='{root}' -c fsync=off"
    try:
        server(str(bindir / "initdb"), "-D", str(data), "-A", "trust", "-U", "tune", "--no-sync")
        server(str(bindir / "pg_ctl"), "-D", str(data), "-l", str(log), "-o", options,
               "-w", "-t", "60", "start")  # fmt: skip
        try:
            server(str(bindir / "createdb"), "-h", str(root), "-U", "tune", "tune_test")
            yield f"postgresql+psycopg2://tune@/tune_test?host={root}"
        finally:
            server(str(bindir / "pg_ctl"), "-D", str(data), "-m", "fast", "-w", "stop")
    except subprocess.CalledProcessError as exc:
        server_log = log.read_text() if log.exists() else ""
        raise AssertionError(f"{exc.cmd}: {exc.stderr}{server_log}") from None
    finally:
        shutil.rmtree(root, ignore_errors=True)


def test_two_machines_on_one_postgres_study_finish_exactly_n(postgres_url, tmp_path):
    """Two tune processes (each as one machine: --jobs 1, its own --out) started together
    on a new database: 6 COMPLETE trials, none twice, both flew some, each wrote the report."""
    inputs = write_inputs(tmp_path / "inputs", duration_s=3.0)
    extra = ("--storage", postgres_url, "--study", "pg", "--batch", "1")
    procs = [tune_process(tune_argv(inputs, tmp_path / f"m{i}", 6, *extra)) for i in (1, 2)]
    for proc in procs:
        try:
            _, err = proc.communicate(timeout=TUNE_TIMEOUT_S)
        finally:
            proc.kill()
        assert proc.returncode == 0, err
    complete = assert_exact_budget(study_trials(postgres_url, "pg"), 6)
    assert len({t.user_attrs["worker"] for t in complete}) == 2
    assert sum(bool(t.user_attrs.get("start")) for t in complete) == 1  # enqueued once
    for i in (1, 2):
        assert (tmp_path / f"m{i}" / "best_vehicle.yaml").is_file()
        assert not (tmp_path / f"m{i}" / "study.sqlite3").exists()
