"""The super-twisting algorithm of eq. (56), per axis, and its linear ablation.

Super-twisting (Levant 1993; the paper's ref. [7]) on a sliding variable ``s``:

    u = k2 |s|^(1/2) sign(s) + nu,        nu' = alpha sign(s)

and with ``s' = -u + d`` it reaches ``s = 0`` in finite time for any disturbance with
``|d'| < alpha`` (suitable k2). The paper prints ``k2 ||z2|| sign(z2)`` and
``V = -alpha sign(z2)``: the power 1/2 and the integral are the algorithm of its ref. [7]
(see docs/derivation.md). The linear ablation is ``u = k s + nu``, ``nu' = ki s``.

Both are explicit Euler steps of size ``dt`` on components (one vehicle's floats or a
batch's arrays, :mod:`.ops`); the integral is clipped to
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

from collections.abc import Sequence

from .ops import FLOATS, Ops, Scalar

__all__ = ["linear_pi", "super_twisting"]

Vec = tuple[Scalar, Scalar, Scalar]


def _clip(x: Scalar, limit: Scalar, ops: Ops) -> Scalar:
    return ops.minimum(ops.maximum(x, -limit), limit)


def super_twisting(
    s: Sequence[Scalar],
    nu: Sequence[Scalar],
    k2: Sequence[Scalar],
    alpha: Sequence[Scalar],
    dt: Scalar,
    limit: Scalar,
    phi: Sequence[Scalar] = (0.0, 0.0, 0.0),
    ops: Ops = FLOATS,
) -> tuple[Vec, Vec]:
    """One step of eq. (56) per axis: ``u = k2 |s|^1/2 sign s + nu``, ``nu += dt alpha sign s``
    (with the boundary layer ``phi`` per axis, see the module docstring); components are
    floats or (N,) arrays (:mod:`.ops`)."""

    def axis(si: Scalar, ni: Scalar, ki: Scalar, ai: Scalar, pi: Scalar) -> tuple:
        a = ops.abs(si)
        inside = a < pi
        p_safe = ops.where(inside, pi, 1.0)  # the side not taken stays finite
        sgn = ops.sign(si)
        root = ops.where(inside, si / ops.sqrt(p_safe), ops.sqrt(a) * sgn)
        sg = ops.where(inside, si / p_safe, sgn)
        return ki * root + ni, _clip(ni + dt * ai * sg, limit, ops)

    u, nxt = ops.lanes(axis, s, nu, k2, alpha, phi)
    return u, nxt


def linear_pi(
    s: Sequence[Scalar],
    nu: Sequence[Scalar],
    k: Sequence[Scalar],
    ki: Sequence[Scalar],
    dt: Scalar,
    limit: Scalar,
    ops: Ops = FLOATS,
) -> tuple[Vec, Vec]:
    """The linear ablation per axis: ``u = k s + nu``, ``nu += dt ki s``."""

    def axis(si: Scalar, ni: Scalar, kp: Scalar, kint: Scalar) -> tuple:
        return kp * si + ni, _clip(ni + dt * kint * si, limit, ops)

    u, nxt = ops.lanes(axis, s, nu, k, ki)
    return u, nxt
