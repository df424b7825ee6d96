"""The arithmetic the laws are written on: one vehicle's floats or a batch's arrays.

Every law of this package is written once on *components*: each scalar of a vector, a
matrix, a gain or a law state is either a Python float (one vehicle, :data:`FLOATS`: fast
for the handful of numbers of one step) or an (N,) numpy array (N vehicles, one per
member, :data:`ARRAYS`). ``+``, ``-``, ``*`` and ``/`` serve both; the few functions and the
branch-free selection a law needs come from an ops namespace, so the single controller and
the batched one run the same lines (member k of a batch equals the single flight to
round-off). Branches on data become :meth:`where` (both sides evaluated: a law guards its
divisions so that the side not taken is finite) and shortcuts taken only when no member
needs the long way (:meth:`any`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import fields
from operator import add, mul
from typing import Any

import numpy as np

from mcopter_offboard.algebra import Motor

__all__ = ["ARRAYS", "FLOATS", "Ops", "stack", "stack_members"]

#: A component: a float (one vehicle) or an (N,) array (a batch).
Scalar = Any


def _sign(x: float) -> float:
    return 1.0 if x > 0.0 else -1.0 if x < 0.0 else 0.0


def _where(cond: bool, a: float, b: float) -> float:
    return a if cond else b


class FloatOps:
    """Components are Python floats: one vehicle."""

    batched = False
    sqrt = staticmethod(math.sqrt)
    exp = staticmethod(math.exp)
    sin = staticmethod(math.sin)
    cos = staticmethod(math.cos)
    tan = staticmethod(math.tan)
    asin = staticmethod(math.asin)
    atan2 = staticmethod(math.atan2)
    hypot = staticmethod(math.hypot)
    abs = staticmethod(abs)
    sign = staticmethod(_sign)
    maximum = staticmethod(max)
    minimum = staticmethod(min)
    where = staticmethod(_where)
    any = staticmethod(bool)
    all = staticmethod(bool)

    @staticmethod
    def lanes(fn: Callable[..., tuple], *vectors: Sequence[float]) -> tuple[tuple, ...]:
        """``fn`` applied per component of equally long vectors; its outputs as vectors
        (an elementwise function of one component, run once per axis here)."""
        return tuple(zip(*map(fn, *vectors), strict=True))

    @staticmethod
    def matvec(rows: Sequence[Sequence[float]], x: Sequence[float]) -> list[float]:
        """``M x`` of a matrix given as rows (each sum left to right; unrolled for the
        5 columns of the estimator's order 1, the same sums)."""
        if len(x) == 5:
            p0, p1, p2, p3, p4 = x
            return [a * p0 + b * p1 + c * p2 + d * p3 + e * p4 for a, b, c, d, e in rows]
        return [sum(map(mul, row, x)) for row in rows]

    @staticmethod
    def add_outer(rows: Sequence[Sequence[float]], a: Sequence[float], x: Sequence[float]) -> tuple:
        """``M + a x^T`` of a matrix given as rows."""
        if len(x) == 5:
            p0, p1, p2, p3, p4 = x
            return tuple([
                (r0 + k * p0, r1 + k * p1, r2 + k * p2, r3 + k * p3, r4 + k * p4)
                for (r0, r1, r2, r3, r4), k in zip(rows, a, strict=True)
            ])  # fmt: skip
        return tuple(
            tuple(map(add, row, [ai * xk for xk in x])) for row, ai in zip(rows, a, strict=True)
        )

    @staticmethod
    def sumsq(rows: Sequence[Sequence[float]]) -> float:
        """The squared Frobenius norm of a matrix given as rows (rows summed left to right)."""
        total = 0.0
        for row in rows:
            total = total + sum(map(mul, row, row))
        return total

    @staticmethod
    def scale_rows(rows: Sequence[Sequence[float]], start: int, k: float) -> tuple:
        """The matrix with rows ``start:`` multiplied by ``k``."""
        return (*rows[:start], *(tuple(k * a for a in row) for row in rows[start:]))

    #: A motor from 8 coefficient components (floats, no numpy round trip).
    motor = staticmethod(Motor.from_floats)

    @staticmethod
    def coeffs(m: Motor) -> tuple[float, ...]:
        """The 8 coefficient components of a motor."""
        return m.components

    @staticmethod
    def bivector(b: Sequence[float]) -> list[float]:
        """The 6 components of a 6-bivector (e.g. of ``Motor.translation``)."""
        return b.tolist() if isinstance(b, np.ndarray) else list(b)


def rows_of(comps: Sequence[Scalar]) -> np.ndarray:
    """k components (floats or (N,) arrays, or already a (k, N) array) -> a (k, N) array
    ((k, 1) when every component is a float)."""
    if isinstance(comps, np.ndarray):
        return comps
    n = next((len(c) for c in comps if isinstance(c, np.ndarray)), 1)
    out = np.empty((len(comps), n))
    for i, c in enumerate(comps):
        out[i] = c
    return out


class ArrayOps:
    """Components are (N,) arrays: a batch of N vehicles, one entry per member. A vector
    of components may also be one (k, N) array (its rows are the components)."""

    batched = True
    sqrt = staticmethod(np.sqrt)
    exp = staticmethod(np.exp)
    sin = staticmethod(np.sin)
    cos = staticmethod(np.cos)
    tan = staticmethod(np.tan)
    asin = staticmethod(np.arcsin)
    atan2 = staticmethod(np.arctan2)
    hypot = staticmethod(np.hypot)
    abs = staticmethod(np.abs)
    sign = staticmethod(np.sign)
    maximum = staticmethod(np.maximum)
    minimum = staticmethod(np.minimum)
    where = staticmethod(np.where)
    any = staticmethod(np.any)
    all = staticmethod(np.all)

    @staticmethod
    def lanes(fn: Callable[..., tuple], *vectors: Sequence[Scalar]) -> tuple[np.ndarray, ...]:
        """``fn`` once on the vectors stacked as (k, N) arrays (all axes in one call)."""
        return tuple(fn(*map(rows_of, vectors)))

    @staticmethod
    def matvec(rows: np.ndarray, x: Sequence[Scalar]) -> np.ndarray:
        """``M x`` per member: ``rows`` (r, k, N), ``x`` k components -> (r, N)."""
        return np.einsum("rkn,kn->rn", rows, np.broadcast_to(rows_of(x), rows.shape[1:]))

    @staticmethod
    def add_outer(rows: np.ndarray, a: Sequence[Scalar], x: Sequence[Scalar]) -> np.ndarray:
        """``M + a x^T`` per member (a new (r, k, N) array)."""
        return rows + rows_of(a)[:, None, :] * rows_of(x)[None, :, :]

    @staticmethod
    def sumsq(rows: np.ndarray) -> np.ndarray:
        """The squared Frobenius norm per member, (N,)."""
        return np.einsum("rkn,rkn->n", rows, rows)

    @staticmethod
    def scale_rows(rows: np.ndarray, start: int, k: np.ndarray) -> np.ndarray:
        """The matrix with rows ``start:`` multiplied by ``k`` (N,) (a new array)."""
        out = rows.copy()
        out[start:] *= k
        return out

    @staticmethod
    def motor(c: Sequence[Scalar]) -> Motor:
        """A batch of motors (N,) from 8 coefficient components (arrays or floats)."""
        return Motor(rows_of(c).T)

    @staticmethod
    def coeffs(m: Motor) -> np.ndarray:
        """The 8 coefficient components, as an (8, N) array."""
        return m.coeffs.T

    @staticmethod
    def bivector(b: np.ndarray) -> np.ndarray:
        """The 6 components of (N, 6) bivectors (e.g. of ``Motor.translation``), as a (6, N)
        array."""
        return b.T


Ops = type[FloatOps] | type[ArrayOps]
FLOATS: type[FloatOps] = FloatOps
ARRAYS: type[ArrayOps] = ArrayOps


def stack(values: Sequence[Any]) -> Any:
    """N nested structures of floats (tuples of tuples of floats, as gains and layouts are)
    -> one structure of the same shape whose leaves are (N,) arrays; a tuple of floats
    becomes one (k, N) array (its rows are the components)."""
    first = values[0]
    if isinstance(first, tuple | list):
        if any(len(v) != len(first) for v in values):
            raise ValueError("members differ in structure (lengths)")
        if all(not isinstance(x, tuple | list) for x in first):
            return np.array(values, dtype=float).T.copy()
        return tuple(stack([v[i] for v in values]) for i in range(len(first)))
    return np.array([float(v) for v in values])


def stack_members(items: Sequence[Any]) -> Any:
    """N instances of one frozen dataclass whose fields are floats or (nested) tuples of
    floats -> one instance whose leaves are (N,) arrays; one instance is returned as it is
    (floats broadcast against any batch)."""
    if len(items) == 1:
        return items[0]
    names = [f.name for f in fields(items[0])]
    return type(items[0])(*stack([tuple(getattr(x, n) for n in names) for x in items]))
