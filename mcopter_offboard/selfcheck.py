"""``run_selfcheck``: the motor algebra checked against its own laws on random motors.

Each check reports the worst error over a batch of random unit motors (batch path) and over
a few of them one at a time (single-float path); ``mcopter-offboard selfcheck`` prints the
table and exits 0 when every error is below its tolerance, else 1.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .algebra import Motor

#: Batch size and single-path sample size of the self-check.
N_BATCH = 2000
N_SINGLE = 50
_ONE = np.eye(8)[0]


@dataclass(frozen=True)
class CheckResult:
    """One row of the table: the worst error of a law and its tolerance."""

    name: str
    error: float
    tolerance: float

    @property
    def ok(self) -> bool:
        return bool(self.error <= self.tolerance)  # False for nan


def _worst(x: np.ndarray) -> float:
    """Max |x|, nan if any entry is not finite."""
    x = np.abs(np.asarray(x, dtype=float))
    return float(x.max()) if np.all(np.isfinite(x)) else float("nan")


def _same_up_to_sign(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per motor: min(|a - b|, |a + b|) over the 8 coefficients, (..., 8) -> (...)."""
    return np.minimum(np.abs(a - b).max(axis=-1), np.abs(a + b).max(axis=-1))


def _checks(rng: np.random.Generator) -> list[tuple[str, Callable[[], float], float]]:
    """(name, error function, tolerance) of each law, on fresh random motors."""
    A, B, C = (Motor.random(N_BATCH, rng, translation_scale=3.0) for _ in range(3))
    x = rng.uniform(-10.0, 10.0, size=(N_BATCH, 3))
    # bivectors with rotation half-angle below pi/2 (rotation angle below pi)
    bv = rng.normal(size=(N_BATCH, 6))
    bv[:, :3] *= (rng.uniform(0.0, 1.55, N_BATCH) / np.linalg.norm(bv[:, :3], axis=1))[:, None]

    def homomorphism() -> float:
        return _worst((A * B).to_matrix() - A.to_matrix() @ B.to_matrix())

    def associativity() -> float:
        return _worst(((A * B) * C).coeffs - (A * (B * C)).coeffs)

    def apply_vs_matrix() -> float:
        T = A.to_matrix()
        return _worst(A.apply(x) - (T[:, :3, :3] @ x[..., None])[..., 0] - T[:, :3, 3])

    def matrix_round_trip() -> float:
        return _worst(_same_up_to_sign(Motor.from_matrix(A.to_matrix()).coeffs, A.coeffs))

    def exp_log() -> float:
        return _worst(_same_up_to_sign(Motor.exp(A.log()).coeffs, A.coeffs))

    def single_vs_batch() -> float:
        ab, logs = (A * B).coeffs, A.log()
        errs = [np.abs((A[i] * B[i]).coeffs - ab[i]).max() for i in range(N_SINGLE)]
        errs += [np.abs(A[i].log() - logs[i]).max() for i in range(N_SINGLE)]
        return _worst(errs)

    return [
        ("unit: M ~M - 1", lambda: _worst((A * A.reverse()).coeffs - _ONE), 1e-13),
        ("homomorphism: T(AB) - T(A) T(B)", homomorphism, 1e-12),
        ("associativity: (AB)C - A(BC)", associativity, 1e-13),
        ("inverse: M M^-1 - 1", lambda: _worst((A * A.inverse()).coeffs - _ONE), 1e-13),
        ("points: apply(x) - T [x; 1]", apply_vs_matrix, 1e-12),
        ("from_matrix(T(M)) -+ M", matrix_round_trip, 1e-13),
        ("exp(log M) -+ M", exp_log, 1e-12),
        ("log(exp B) - B", lambda: _worst(Motor.exp(bv).log() - bv), 1e-12),
        ("single path - batch path", single_vs_batch, 1e-14),
    ]


def run_selfcheck(seed: int = 0) -> int:
    """Run the checks, print a table of worst errors; 0 if all pass, else 1."""
    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    results = []
    for name, check, tol in _checks(rng):
        try:
            err = check()
        except Exception as exc:  # a crash is a failed check, reported with the rest
            print(f"{name}: raised {type(exc).__name__}: {exc}")
            err = float("nan")
        results.append(CheckResult(name, err, tol))
    width = max(len(r.name) for r in results)
    print(f"motor algebra self-check: {N_BATCH} random motors (seed {seed})")
    print(f"{'check':<{width}}  {'worst error':>11}  {'tolerance':>9}  result")
    for r in results:
        print(f"{r.name:<{width}}  {r.error:11.2e}  {r.tolerance:9.0e}  {'ok' if r.ok else 'FAIL'}")
    failed = sum(not r.ok for r in results)
    verdict = "all checks passed" if failed == 0 else f"{failed} check(s) FAILED"
    print(f"{verdict} in {time.perf_counter() - t0:.2f} s")
    return 0 if failed == 0 else 1
