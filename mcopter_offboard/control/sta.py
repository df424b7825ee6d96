"""The super-twisting algorithm of eq. (56), per axis, and its linear ablation.

Super-twisting (Levant 1993; the paper's ref. [7]) on a sliding variable ``s``:

    u = k2 |s|^(1/2) sign(s) + nu,        nu' = alpha sign(s)

and with ``s' = -u + d`` it reaches ``s = 0`` in finite time for any disturbance with
``|d'| < alpha`` (suitable k2). The paper prints ``k2 ||z2|| sign(z2)`` and
``V = -alpha sign(z2)``: the power 1/2 and the integral are the algorithm of its ref. [7]
(see docs/derivation.md). The linear ablation is ``u = k s + nu``, ``nu' = ki s``.

Both are explicit Euler steps of size ``dt`` on plain floats; the integral is clipped to
``+-limit`` (anti-windup). Each returns ``(u, nu_next)``.

Boundary layer (optional, ``phi > 0``): inside ``|s| < phi`` the two discontinuous
functions are replaced by their secants, ``|s|^(1/2) sign(s) -> s / sqrt(phi)`` and
``sign(s) -> s / phi`` (continuous at ``|s| = phi``), so that near the sliding surface the
algorithm is the linear PI ``k2 / sqrt(phi) s + (alpha / phi) int s``. This is the usual
continuous implementation of sliding modes in front of unmodelled actuator lag and sampling
(Slotine and Li, ch. 7): the infinite gain of ``|s|^(1/2)`` and of the relay integral at
``s = 0`` otherwise turns any loop delay into a limit cycle (docs/derivation.md).
``phi = 0`` is the exact algorithm of the paper.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__ = ["linear_pi", "super_twisting"]

Vec = tuple[float, float, float]


def _clip(x: float, limit: float) -> float:
    return limit if x > limit else -limit if x < -limit else x


def super_twisting(
    s: Sequence[float],
    nu: Sequence[float],
    k2: Sequence[float],
    alpha: Sequence[float],
    dt: float,
    limit: float,
    phi: Sequence[float] = (0.0, 0.0, 0.0),
) -> tuple[Vec, Vec]:
    """One step of eq. (56) per axis: ``u = k2 |s|^1/2 sign s + nu``, ``nu += dt alpha sign s``
    (with the boundary layer ``phi`` per axis, see the module docstring)."""
    u = []
    nxt = []
    for si, ni, ki, ai, pi in zip(s, nu, k2, alpha, phi, strict=True):
        a = abs(si)
        if a < pi:
            root = si / math.sqrt(pi)
            sg = si / pi
        else:
            sg = 1.0 if si > 0.0 else -1.0 if si < 0.0 else 0.0
            root = math.sqrt(a) * sg
        u.append(ki * root + ni)
        nxt.append(_clip(ni + dt * ai * sg, limit))
    return (u[0], u[1], u[2]), (nxt[0], nxt[1], nxt[2])


def linear_pi(
    s: Sequence[float],
    nu: Sequence[float],
    k: Sequence[float],
    ki: Sequence[float],
    dt: float,
    limit: float,
) -> tuple[Vec, Vec]:
    """The linear ablation per axis: ``u = k s + nu``, ``nu += dt ki s``."""
    u = []
    nxt = []
    for si, ni, kp, kint in zip(s, nu, k, ki, strict=True):
        u.append(kp * si + ni)
        nxt.append(_clip(ni + dt * kint * si, limit))
    return (u[0], u[1], u[2]), (nxt[0], nxt[1], nxt[2])
