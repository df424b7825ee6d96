"""What every trajectory provides, and the helper that packs plain floats into a Reference."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np

from ..control.interface import Reference


class Trajectory(Protocol):
    """A reference generator: flat outputs (position, derivatives, yaw) at any time.

    World frame ENU (z up), metres, seconds, radians. Defined for every real ``t_s``: before
    the start it holds the start, after the end it holds the end.
    """

    @property
    def duration_s(self) -> float:
        """Time after which the reference stops changing [s] (inf for periodic ones)."""

    def reference(self, t_s: float) -> Reference:
        """Position [m], velocity [m/s], acceleration [m/s^2], jerk [m/s^3] (ENU), yaw [rad],
        yaw rate [rad/s] at ``t_s`` [s]."""


def make_reference(
    p: Sequence[float],
    v: Sequence[float],
    a: Sequence[float],
    j: Sequence[float],
    yaw_rad: float,
    yaw_rate_rad_s: float = 0.0,
) -> Reference:
    """A :class:`Reference` with read-only (3,) arrays from four triples of floats (ENU)."""
    rows = np.array((p, v, a, j), dtype=float)  # one allocation, four read-only row views
    rows.flags.writeable = False
    return Reference(rows[0], rows[1], rows[2], rows[3], float(yaw_rad), float(yaw_rate_rad_s))


ZERO3 = (0.0, 0.0, 0.0)


def along_curve(
    center: Sequence[float],
    f: Sequence[Sequence[float]],
    phase: Sequence[float],
    yaw_rad: float,
) -> Reference:
    """Reference on a planar curve c + f(phi(t)) by the chain rule (Faa di Bruno).

    ``f`` = (f, f', f'', f''') with each a horizontal (x, y) pair, derivatives with respect
    to phi [m/rad^k]; ``phase`` = (phi, phi', phi'', phi''') [rad/s^k]. The height is
    ``center[2]``, the heading constant.
    """
    f0, f1, f2, f3 = f
    _, w1, w2, w3 = phase
    p = (center[0] + f0[0], center[1] + f0[1], center[2])
    v = (f1[0] * w1, f1[1] * w1, 0.0)
    a = (f2[0] * w1 * w1 + f1[0] * w2, f2[1] * w1 * w1 + f1[1] * w2, 0.0)
    j = (
        f3[0] * w1 * w1 * w1 + 3.0 * f2[0] * w1 * w2 + f1[0] * w3,
        f3[1] * w1 * w1 * w1 + 3.0 * f2[1] * w1 * w2 + f1[1] * w3,
        0.0,
    )
    return make_reference(p, v, a, j, yaw_rad)
