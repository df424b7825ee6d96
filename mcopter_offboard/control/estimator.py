"""Adaptive estimator of d/dt log(R_d), paper eqs. (49)-(52) (Assumption 1, Theorem 1).

The unknown rate is modelled as ``S{d/dt log R_d} = B2 S{Omega_S} + f`` with the Kronecker
series of Assumption 1 truncated at order N (eq. 51):

    B2_hat = sum_{l=0}^N 1/l! C_l (I3 (x) phi_l),      f_hat = sum_{l=0}^N 1/l! D_l phi_l,

where ``phi_l = S{R_s}^(x)l`` (Kronecker power of the 4 rotor coefficients of the vehicle,
``phi_0 = [1]``; this is what makes ``C_l`` 3 x 3 4^l and ``D_l`` 3 x 4^l as the paper
states). The estimate evolves by eq. (49) with the robust term of eq. (50),

    gamma_hat' = B2_hat S{Omega_S} + f_hat + eps,    eps = alpha1 g~ + alpha2 sign(g~),

and the adaptation law of eq. (52),

    C_l' = gamma2 / l! g~ (S{Omega_S} (x) phi_l)^T,      D_l' = gamma1 / l! g~ phi_l^T,

since ``S{Omega}^T (I3 (x) phi)^T = (S{Omega} (x) phi)^T``.

Two deviations (docs/derivation.md): (i) ``gamma_hat`` is kept as the rotor
``R_hat = exp(gamma_hat)`` integrated on the rotor group, ``R_hat' = gamma_hat' R_hat``, and
the error is ``g~ = S{log(R_d ~R_hat)}``; to first order this is the paper's
``S{log R_d} - gamma_hat``, but it never jumps by 2 pi when R_d crosses the branch cut of
the logarithm (a yaw of +-180 deg); the estimated rate is then the right-trivialised
``S{R_d' ~R_d} = S{Omega_d} / 2``, exactly what the error dynamics of z1 need. (ii) The
C_l are projected onto ``|C|_F |Phi| <= b2_bound < 1/2`` (``C`` all C_l side by side,
``Phi`` all ``phi_l / l!`` stacked), which bounds ``|B2_hat|_F <= b2_bound`` by
Cauchy-Schwarz, so that ``(1/2 I - B2_hat)`` of the pseudo-control stays invertible (a
standard parameter projection; the paper's proof assumes B2 bounded).

Implementation: the series are one product each, ``f_hat = D Phi`` and
``B2_hat = C Phi`` with ``D = [D_0 | ... | D_N]`` (3, n) and ``C`` (3, 3, n) holding
``C_l[i, j 4^l : (j + 1) 4^l]`` in block l of ``C[i, j]``, ``n = sum_l 4^l``; eq. (52) is
then ``D' = gamma1 g~ Phi^T`` and ``C' = gamma2 g~ (S{Omega} Phi^T)`` blockwise. Every step
is explicit Euler with the controller's dt. Rotation bivectors are in the algebra's
coefficients (``S{Omega_S} = -omega``, world). Written once on components (:mod:`.ops`):
one vehicle's floats or a batch's (N,) arrays, each member its own gains.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields
from operator import mul
from typing import Any, NamedTuple

import numpy as np

from mcopter_offboard.algebra import Motor
from mcopter_offboard.config.gains import EstimatorGains

from .ops import FLOATS, Ops, Scalar, stack

__all__ = [
    "EstimatorCoeffs",
    "EstimatorOutput",
    "EstimatorState",
    "estimator_step",
    "initial_estimator",
    "kronecker_features",
]

Vec = tuple[Scalar, Scalar, Scalar]


def _offsets(order: int) -> list[int]:
    """Start of block l in the stacked features: 0, 1, 5, 21, ... (sum of 4^k, k < l)."""
    out = [0]
    for l in range(order + 1):
        out.append(out[-1] + 4**l)
    return out


@dataclass(frozen=True, slots=True)
class EstimatorCoeffs:
    """The numbers of :class:`EstimatorGains` as components (floats, or (N,) arrays: one
    per member of a batch)."""

    gamma1: Scalar
    gamma2: Scalar
    alpha1: Scalar
    alpha2: Scalar
    b2_bound: Scalar

    @classmethod
    def of(cls, gains: Sequence[EstimatorGains]) -> EstimatorCoeffs:
        """The coefficients of one member (floats) or, for several, (N,) arrays."""
        rows = [tuple(float(getattr(g, f.name)) for f in fields(cls)) for g in gains]
        return cls(*(rows[0] if len(rows) == 1 else stack(rows)))


@dataclass(frozen=True, slots=True)
class EstimatorState:
    """``R_hat`` (a unit rotor; None before the first step) and the coefficients of the
    series of eq. (51) truncated at ``order``: ``W`` 12 rows of n components (one vehicle:
    tuples of floats; a batch: a (12, n, N) array), rows 0-2 the stacked ``D``, row
    ``3 + 3 i + j`` the stacked ``C[i, j]``."""

    rotor: Motor | None
    W: Any
    order: int

    @property
    def D(self) -> np.ndarray:
        """Stacked D = [D_0 | ... | D_N], (3, n) (a new array; (3, n, N) in a batch)."""
        return np.array(self.W[:3])

    @property
    def C(self) -> np.ndarray:
        """Stacked C, (3, 3, n) (a new array; (3, 3, n, N) in a batch)."""
        w = np.array(self.W[3:])
        return w.reshape(3, 3, *w.shape[1:])

    def D_l(self, l: int) -> np.ndarray:
        """The paper's D_l, (3, 4^l) (one vehicle)."""
        o = _offsets(self.order)
        return self.D[:, o[l] : o[l + 1]]

    def C_l(self, l: int) -> np.ndarray:
        """The paper's C_l, (3, 3 4^l): ``C_l[i, j 4^l + k] = C[i, j, block l][k]`` (one
        vehicle)."""
        o = _offsets(self.order)
        return self.C[:, :, o[l] : o[l + 1]].reshape(3, -1)


class EstimatorOutput(NamedTuple):
    """Estimates at the current step (before the update), world bivector coefficients, as
    tuples of components (rows for matrices); a named tuple (built on every step).

    ``f`` (3,) f_hat [rad/s], ``B2`` (3, 3) B2_hat, ``f_dot`` and ``B2_dot`` their time
    derivatives (eq. 52 and the motion of R_s), ``error`` (3,) g~ [rad], ``xi`` (3,) the
    estimate ``B2_hat S{Omega} + f_hat`` of S{d/dt log R_d} [rad/s] (eq. 49 without eps).
    """

    f: Vec
    B2: tuple[Vec, Vec, Vec]
    f_dot: Vec
    B2_dot: tuple[Vec, Vec, Vec]
    error: Vec
    xi: Vec


def initial_estimator(order: int, members: int | None = None) -> EstimatorState:
    """Zero C_l, D_l and no R_hat: one vehicle's float rows, or for a batch of ``members``
    one (12, n, N) array."""
    n = _offsets(order)[-1]
    if members is None:
        return EstimatorState(rotor=None, W=((0.0,) * n,) * 12, order=order)
    return EstimatorState(rotor=None, W=np.zeros((12, n, members)), order=order)


def kronecker_features(
    r: Sequence[Scalar], r_dot: Sequence[Scalar], order: int
) -> tuple[list[list[Scalar]], list[list[Scalar]]]:
    """``phi_l = r^(x)l`` and their time derivatives for l = 0..order (Assumption 1).

    ``r`` (4,) the rotor coefficients S{R_s}, ``r_dot`` (4,) their rate; each ``phi_l`` a
    list of 4^l components (``np.kron`` order).
    """
    phis: list[list[Scalar]] = [[1.0]]
    dots: list[list[Scalar]] = [[0.0]]
    for _ in range(order):
        prev, dprev = phis[-1], dots[-1]
        phis.append([p * rk for p in prev for rk in r])
        dots.append([dp * rk + p * dk for p, dp in zip(prev, dprev, strict=True)
                     for rk, dk in zip(r, r_dot, strict=True)])  # fmt: skip
    return phis, dots


def _stacked(
    r: Sequence[Scalar], r_dot: Sequence[Scalar], order: int
) -> tuple[list[Scalar], list[Scalar]]:
    """``Phi = [phi_0 / 0!, ..., phi_N / N!]`` and its rate, each n components."""
    if order <= 1:
        return [1.0, *r][: 1 + 4 * order], [0.0, *r_dot][: 1 + 4 * order]
    phis, dots = kronecker_features(r, r_dot, order)
    phi: list[Scalar] = []
    dphi: list[Scalar] = []
    for l in range(order + 1):
        k = 1.0 / math.factorial(l)
        phi += [k * p for p in phis[l]]
        dphi += [k * d for d in dots[l]]
    return phi, dphi


def estimator_step(
    state: EstimatorState,
    gains: EstimatorGains | EstimatorCoeffs,
    R_d: Motor,
    r_s: Sequence[Scalar],
    r_s_dot: Sequence[Scalar],
    w: Sequence[Scalar],
    dt: Scalar,
    ops: Ops = FLOATS,
) -> tuple[EstimatorOutput, EstimatorState]:
    """Estimates now and the state after ``dt`` [s] (eqs. 49-52).

    ``R_d`` desired rotor, ``r_s``/``r_s_dot`` (4,) vehicle rotor coefficients and rate,
    ``w`` (3,) S{Omega_S} (world angular velocity bivector, = -omega) [rad/s].
    """
    R_hat = state.rotor if state.rotor is not None else R_d
    e0, e1, e2 = (R_d * R_hat.reverse()).log_components()[:3]  # g~, eq. (50)
    w0, w1, w2 = w
    phi, dphi = _stacked(r_s, r_s_dot, state.order)
    g1, g2 = gains.gamma1, gains.gamma2
    # eq. (52) on all 12 rows at once: W' = g Phi^T, g = (gamma1 g~, gamma2 g~ (x) S{Omega})
    g = (
        g1 * e0, g1 * e1, g1 * e2,
        g2 * e0 * w0, g2 * e0 * w1, g2 * e0 * w2,
        g2 * e1 * w0, g2 * e1 * w1, g2 * e1 * w2,
        g2 * e2 * w0, g2 * e2 * w1, g2 * e2 * w2,
    )  # fmt: skip
    # eq. (51): y = W Phi (f_hat = D Phi, B2_hat = C Phi), its rate W Phi' + |Phi|^2 g
    # (phi_0 = 1 is constant), and the Euler step W + dt g Phi^T
    phi2 = sum(map(mul, phi, phi))
    y = ops.matvec(state.W, phi)
    yd = [a + phi2 * gi for a, gi in zip(ops.matvec(state.W, dphi), g, strict=True)]
    new = ops.add_outer(state.W, [dt * gi for gi in g], phi)
    size2 = (0.0 + ops.sumsq(new[3:])) * phi2  # >= |B2_hat|_F^2 (Cauchy-Schwarz)
    bound = gains.b2_bound
    over = size2 > bound * bound
    if ops.any(over):
        k = ops.where(over, bound / ops.sqrt(ops.where(over, size2, 1.0)), 1.0)
        new = ops.scale_rows(new, 3, k)
    f0, f1, f2, b00, b01, b02, b10, b11, b12, b20, b21, b22 = y
    a1, a2 = gains.alpha1, gains.alpha2
    xi = (  # B2_hat S{Omega} + f_hat
        b00 * w0 + b01 * w1 + b02 * w2 + f0,
        b10 * w0 + b11 * w1 + b12 * w2 + f1,
        b20 * w0 + b21 * w1 + b22 * w2 + f2,
    )
    rate = (  # eq. (49) with eps of eq. (50)
        dt * (xi[0] + a1 * e0 + a2 * ops.sign(e0)),
        dt * (xi[1] + a1 * e1 + a2 * ops.sign(e1)),
        dt * (xi[2] + a1 * e2 + a2 * ops.sign(e2)),
    )
    # R_hat' = gamma_hat' R_hat, one exponential step; the product of unit rotors stays unit to
    # rounding (the logarithm rescales the rotor part anyway)
    R_next = Motor.exp_components((*rate, 0.0, 0.0, 0.0)) * R_hat
    nxt = EstimatorState(rotor=R_next, W=new, order=state.order)
    out = EstimatorOutput(
        f=(f0, f1, f2),
        B2=((b00, b01, b02), (b10, b11, b12), (b20, b21, b22)),
        f_dot=(yd[0], yd[1], yd[2]),
        B2_dot=((yd[3], yd[4], yd[5]), (yd[6], yd[7], yd[8]), (yd[9], yd[10], yd[11])),
        error=(e0, e1, e2),
        xi=xi,
    )
    return out, nxt
