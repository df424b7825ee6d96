"""Implicit and semi-implicit discretisations of the super-twisting algorithm of eq. (56).

The law's super-twisting on a sliding variable ``s`` (per axis, :mod:`.sta`) is

    u = k2 |s|^(1/2) sign(s) + nu,        nu' = alpha sign(s),        s' = -u + d.

Its explicit Euler step evaluates ``sign`` and ``|.|^(1/2)`` at the sampled ``s_k``: at a
step ``h`` the relay integral then overshoots by up to ``h alpha`` every sample and ``s``
chatters about zero with an amplitude of order ``h^2 alpha`` (numerical chattering). The
implicit discretisation (Acary and Brogliato 2010; Brogliato, Polyakov and Efimov 2020)
evaluates both at the *predicted* next value ``s*`` of the disturbance-free model
``s* = s_k - tau u_k`` and takes the set-valued ``Sgn`` (``[-1, 1]`` at zero):

    nu_(k+1) = nu_k + h alpha sigma,     u_k = k2 |s*|^(1/2) sigma + nu_(k+1),
    s* = s_k - tau u_k,                  sigma in Sgn(s*).

It has a unique solution in closed form: with ``w = s_k - tau nu_k``, if
``|w| <= tau h alpha`` then ``s* = 0`` and ``sigma = w / (tau h alpha)``; otherwise
``sigma = sign(w)`` and ``x = |s*|^(1/2)`` is the positive root of
``x^2 + tau k2 x = |w| - tau h alpha``. On ``s' = -u`` sampled with ``tau = h`` the step
lands on ``s*`` exactly, so the discrete closed loop reaches ``s = 0, nu = 0`` in finitely
many steps and stays there, at any ``h`` (no numerical chattering). ``tau`` (the
``horizon``) is the time over which the step plans to bring ``s`` to ``s*``; near zero the
law's gain is about ``1 / tau``, so a loop with actuator lag uses ``tau`` of a few steps.
Under a constant disturbance ``d`` the fixed point is ``nu = d``, ``s = tau d`` (the
disturbance-free prediction costs one horizon of it).

The semi-implicit step keeps ``|s_k|^(1/2)`` explicit and takes only the sign implicitly:
``s* = w - c sigma`` with ``c = tau k2 |s_k|^(1/2) + tau h alpha``; ``s* = 0`` and
``sigma = w / c`` if ``|w| <= c``, else ``sigma = sign(w)``.

Written per axis on components as :mod:`.sta` (one vehicle's floats or a batch's (N,)
arrays, :mod:`.ops`); the integral is clipped to ``+-limit`` (anti-windup) and ``u`` uses
the clipped integral. Each returns ``(u, nu_next)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

from .ops import FLOATS, Ops, Scalar

__all__ = ["Discretisation", "discrete_super_twisting"]

Vec = tuple[Scalar, Scalar, Scalar]
#: ``implicit``: sign and square root at ``s*``; ``semi_implicit``: the sign only.
Discretisation = Literal["implicit", "semi_implicit"]


def _selection(w: Scalar, c: Scalar, ops: Ops) -> tuple[Scalar, Scalar]:
    """``sigma in Sgn(s*)`` and whether ``s* = 0``: ``w / c`` where ``|w| <= c`` (0 where
    ``c = 0``), else ``sign w``."""
    inside = ops.abs(w) <= c
    c_safe = ops.where(c > 0.0, c, 1.0)  # the side not taken stays finite
    return ops.where(inside, ops.where(c > 0.0, w / c_safe, 0.0), ops.sign(w)), inside


def _implicit(
    s: Scalar, w: Scalar, k2: Scalar, c: Scalar, tau: Scalar, ops: Ops
) -> tuple[Scalar, Scalar]:
    """``(|s*|^1/2, sigma)``: ``x`` the root of ``x^2 + tau k2 x = |w| - c``, x >= 0."""
    sigma, inside = _selection(w, c, ops)
    r = ops.where(inside, 0.0, ops.abs(w) - c)
    tk = tau * k2
    den = tk + ops.sqrt(tk * tk + 4.0 * r)
    return 2.0 * r / ops.where(den > 0.0, den, 1.0), sigma


def _semi_implicit(
    s: Scalar, w: Scalar, k2: Scalar, c: Scalar, tau: Scalar, ops: Ops
) -> tuple[Scalar, Scalar]:
    """``(|s_k|^1/2, sigma)`` with the sign's zone widened by ``tau k2 |s_k|^1/2``."""
    root = ops.sqrt(ops.abs(s))
    return root, _selection(w, c + tau * k2 * root, ops)[0]


def discrete_super_twisting(
    s: Sequence[Scalar],
    nu: Sequence[Scalar],
    k2: Sequence[Scalar],
    alpha: Sequence[Scalar],
    dt: Scalar,
    limit: Scalar,
    horizon_s: Sequence[Scalar],
    kind: Discretisation,
    ops: Ops = FLOATS,
) -> tuple[Vec, Vec]:
    """One implicit or semi-implicit step per axis (module docstring), horizon
    ``tau = horizon_s`` [s] per axis: ``(u, nu_next)``."""
    axis = _implicit if kind == "implicit" else _semi_implicit
    u = []
    nxt = []
    for si, ni, ki, ai, h in zip(s, nu, k2, alpha, horizon_s, strict=True):
        root, sigma = axis(si, si - h * ni, ki, h * dt * ai, h, ops)
        n1 = ops.minimum(ops.maximum(ni + dt * ai * sigma, -limit), limit)
        u.append(ki * root * sigma + n1)
        nxt.append(n1)
    return (u[0], u[1], u[2]), (nxt[0], nxt[1], nxt[2])
