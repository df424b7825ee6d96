"""Speed of the motor algebra: product, exp, log, point sandwich; single and batched.

    .venv/bin/python bench/algebra.py [--n 100000] [--repeat 15] [--write docs/benchmarks.md]

Single-motor figures are microseconds per call (object overhead included); batched figures
are nanoseconds per motor for one call on ``n`` motors. Every figure is the median over
``--repeat`` timing runs. ``--write`` replaces the ``## Algebra`` section of the given
markdown file (the rest of the file is left as it is). kingdon's batched even product is
timed alongside as a reference for how loaded the machine is, when kingdon is installed.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import timeit
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sections import write_section  # bench/sections.py, beside this script

from mcopter_offboard.algebra import Motor, _mul

TARGET_SINGLE_US = 2.5
TARGET_BATCH_NS = 50.0


def per_call(f: Callable[[], object], number: int, repeat: int) -> tuple[float, float]:
    """(median, min) seconds per call of ``f`` over ``repeat`` runs of ``number`` calls."""
    f()  # warm up
    runs = timeit.repeat(f, number=number, repeat=repeat)
    return statistics.median(runs) / number, min(runs) / number


def _cayley() -> np.ndarray:
    """Dense Cayley table (8, 8, 8): e_i e_j = sum_k table[i, j, k] e_k."""
    eye = np.eye(8)
    return np.array([[(Motor(eye[i]) * Motor(eye[j])).coeffs for j in range(8)] for i in range(8)])


def einsum(a: np.ndarray, table: np.ndarray, b: np.ndarray, path: list) -> np.ndarray:
    """The batched product (8, n) as one einsum over the Cayley table (the rejected way)."""
    return np.einsum("in,ijk,jn->kn", a, table, b, optimize=path)


def kingdon_product(n: int, repeat: int) -> tuple[float, float] | None:
    """Seconds per call of kingdon's batched even product of ``n`` motors (None if absent)."""
    try:
        from kingdon import Algebra
    except ImportError:
        return None
    alg = Algebra(3, 0, 1)
    rng = np.random.default_rng(1)
    a = alg.evenmv(rng.normal(size=(8, n)))
    b = alg.evenmv(rng.normal(size=(8, n)))
    return per_call(lambda: a * b, 5, repeat)


Row = tuple[str, tuple[float, float], tuple[float, float]]


def measure(n: int, repeat: int) -> list[Row]:
    """Rows (operation, single (median, min) [us], batched (median, min) [ns per motor])."""
    rng = np.random.default_rng(0)
    a, b = Motor.random((), rng), Motor.random((), rng)
    A, B = Motor.random(n, rng), Motor.random(n, rng)
    biv, Biv = a.log(), A.log()
    x, X = rng.normal(size=3), rng.normal(size=(n, 3))
    ta, tb = a._c, b._c
    cayley = _cayley()
    cA, cB = np.ascontiguousarray(A.coeffs.T), np.ascontiguousarray(B.coeffs.T)  # (8, n)
    path = np.einsum_path("in,ijk,jn->kn", cA, cayley, cB, optimize="optimal")[0]
    k = 20_000  # calls per timing run of a single-motor operation
    cases = [  # name, single call, calls per run, batched call, calls per run (None: not timed)
        ("product A * B", lambda: a * b, k, lambda: A * B, 5),
        ("product, bare formula", lambda: _mul(ta, tb), k, None, 0),
        ("product, einsum with the Cayley table", None, 0, lambda: einsum(cA, cayley, cB, path), 1),
        ("exp", lambda: Motor.exp(biv), k // 4, lambda: Motor.exp(Biv), 5),
        ("log", lambda: a.log(), k // 4, lambda: A.log(), 5),
        ("point sandwich apply", lambda: a.apply(x), k // 4, lambda: A.apply(X), 5),
    ]
    nan = (np.nan, np.nan)
    rows = []
    for name, one, n_one, many, n_many in cases:
        s = nan if one is None else per_call(one, n_one, repeat)
        bt = nan if many is None else per_call(many, n_many, repeat if n_many > 1 else 3)
        rows.append((name, (s[0] * 1e6, s[1] * 1e6), (bt[0] / n * 1e9, bt[1] / n * 1e9)))
    return rows


def _fmt(x: tuple[float, float], digits: int) -> str:
    return "-" if np.isnan(x[0]) else f"{x[0]:.{digits}f} ({x[1]:.{digits}f})"


def report(rows: list[Row], n: int, repeat: int, ref: tuple[float, float] | None) -> str:
    lines = [
        "## Algebra",
        "",
        "Command: `.venv/bin/python bench/algebra.py --write docs/benchmarks.md` "
        f"(n = {n:,}, median of {repeat} runs; Python {platform.python_version()}, "
        f"numpy {np.__version__}; loaded: load average {os.getloadavg()[0]:.2f} at the start).",
        "",
        "Each cell: median (min) of the runs.",
        "",
        "| operation | single motor [us/call] | batched [ns/motor] |",
        "|---|---:|---:|",
    ]
    for name, s, b in rows:
        lines.append(f"| {name} | {_fmt(s, 2)} | {_fmt(b, 1)} |")
    if ref is not None:
        kref = (ref[0] / n * 1e9, ref[1] / n * 1e9)
        lines.append(f"| kingdon even product (reference) | - | {_fmt(kref, 1)} |")
    single, batch = rows[0][1][0], rows[0][2][0]
    lines += [
        "",
        f"Targets: single product <= {TARGET_SINGLE_US} us: "
        f"{'met' if single <= TARGET_SINGLE_US else 'NOT met'}; "
        f"batched product <= {TARGET_BATCH_NS:.0f} ns/motor: "
        f"{'met' if batch <= TARGET_BATCH_NS else 'NOT met'}. The machine is shared (2 cores, "
        "other work running): figures are upper bounds and vary by +-30 % between runs.",
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=100_000, help="batch size")
    p.add_argument("--repeat", type=int, default=15, help="timing runs per figure")
    p.add_argument("--write", type=Path, help="markdown file whose ## Algebra section to replace")
    args = p.parse_args(argv)
    rows = measure(args.n, args.repeat)
    text = report(rows, args.n, args.repeat, kingdon_product(args.n, args.repeat))
    print(text)
    if args.write:
        write_section(args.write, "## Algebra", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
