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
coefficients (``S{Omega_S} = -omega``, world).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mcopter_offboard.algebra import Motor
from mcopter_offboard.config.gains import EstimatorGains

__all__ = [
    "EstimatorOutput",
    "EstimatorState",
    "estimator_step",
    "initial_estimator",
    "kronecker_features",
]


def _offsets(order: int) -> list[int]:
    """Start of block l in the stacked features: 0, 1, 5, 21, ... (sum of 4^k, k < l)."""
    out = [0]
    for l in range(order + 1):
        out.append(out[-1] + 4**l)
    return out


@dataclass(frozen=True, slots=True)
class EstimatorState:
    """``R_hat`` (a unit rotor; None before the first step) and the coefficients of the
    series of eq. (51) truncated at ``order``: ``W`` 12 rows of n floats, rows 0-2 the
    stacked ``D``, row ``3 + 3 i + j`` the stacked ``C[i, j]``."""

    rotor: Motor | None
    W: tuple[tuple[float, ...], ...]
    order: int

    @property
    def D(self) -> np.ndarray:
        """Stacked D = [D_0 | ... | D_N], (3, n) (a new array)."""
        return np.array(self.W[:3])

    @property
    def C(self) -> np.ndarray:
        """Stacked C, (3, 3, n) (a new array)."""
        return np.array(self.W[3:]).reshape(3, 3, -1)

    def D_l(self, l: int) -> np.ndarray:
        """The paper's D_l, (3, 4^l)."""
        o = _offsets(self.order)
        return self.D[:, o[l] : o[l + 1]]

    def C_l(self, l: int) -> np.ndarray:
        """The paper's C_l, (3, 3 4^l): ``C_l[i, j 4^l + k] = C[i, j, block l][k]``."""
        o = _offsets(self.order)
        return self.C[:, :, o[l] : o[l + 1]].reshape(3, -1)


@dataclass(frozen=True, slots=True)
class EstimatorOutput:
    """Estimates at the current step (before the update), world bivector coefficients, as
    float tuples (rows for matrices).

    ``f`` (3,) f_hat [rad/s], ``B2`` (3, 3) B2_hat, ``f_dot`` and ``B2_dot`` their time
    derivatives (eq. 52 and the motion of R_s), ``error`` (3,) g~ [rad], ``xi`` (3,) the
    estimate ``B2_hat S{Omega} + f_hat`` of S{d/dt log R_d} [rad/s] (eq. 49 without eps).
    """

    f: tuple[float, float, float]
    B2: tuple[tuple[float, float, float], ...]
    f_dot: tuple[float, float, float]
    B2_dot: tuple[tuple[float, float, float], ...]
    error: tuple[float, float, float]
    xi: tuple[float, float, float]


def initial_estimator(order: int) -> EstimatorState:
    """Zero C_l, D_l and no R_hat yet."""
    n = _offsets(order)[-1]
    return EstimatorState(rotor=None, W=((0.0,) * n,) * 12, order=order)


def kronecker_features(
    r: np.ndarray, r_dot: np.ndarray, order: int
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """``phi_l = r^(x)l`` and their time derivatives for l = 0..order (Assumption 1).

    ``r`` (4,) the rotor coefficients S{R_s}, ``r_dot`` (4,) their rate.
    """
    phis = [np.ones(1)]
    dots = [np.zeros(1)]
    for _ in range(order):
        prev, dprev = phis[-1], dots[-1]
        phis.append(np.outer(prev, r).ravel())  # = np.kron(prev, r)
        dots.append(np.outer(dprev, r).ravel() + np.outer(prev, r_dot).ravel())
    return phis, dots


def _stacked(
    r: Sequence[float], r_dot: Sequence[float], order: int
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """``Phi = [phi_0 / 0!, ..., phi_N / N!]`` and its rate, each n floats."""
    if order == 0:
        return (1.0,), (0.0,)
    if order == 1:
        return (1.0, *r), (0.0, *r_dot)
    phis, dots = kronecker_features(np.asarray(r, float), np.asarray(r_dot, float), order)
    k = [1.0 / math.factorial(l) for l in range(order + 1)]
    phi = np.concatenate([ki * p for ki, p in zip(k, phis, strict=True)])
    dphi = np.concatenate([ki * d for ki, d in zip(k, dots, strict=True)])
    return tuple(phi.tolist()), tuple(dphi.tolist())


def _series(
    rows: tuple[tuple[float, ...], ...],
    phi: tuple[float, ...],
    dphi: tuple[float, ...],
    g: tuple[float, ...],
    dt: float,
) -> tuple[list[float], list[float], list[tuple[float, ...]], float]:
    """Per row: ``W Phi``, ``W Phi' + |Phi|^2 g``, the Euler step ``W + dt g Phi^T``; and
    ``|Phi|^2``."""
    phi2 = sum(p * p for p in phi)
    y: list[float] = []
    yd: list[float] = []
    new: list[tuple[float, ...]] = []
    if len(phi) == 5:  # order 1, unrolled
        p0, p1, p2, p3, p4 = phi
        _, d1, d2, d3, d4 = dphi
        for (a, b, c, d, e), gi in zip(rows, g, strict=True):
            y.append(a * p0 + b * p1 + c * p2 + d * p3 + e * p4)
            yd.append(b * d1 + c * d2 + d * d3 + e * d4 + phi2 * gi)
            k = dt * gi
            new.append((a + k * p0, b + k * p1, c + k * p2, d + k * p3, e + k * p4))
        return y, yd, new, phi2
    for row, gi in zip(rows, g, strict=True):
        y.append(sum(a * p for a, p in zip(row, phi, strict=True)))
        yd.append(sum(a * p for a, p in zip(row, dphi, strict=True)) + phi2 * gi)
        k = dt * gi
        new.append(tuple(a + k * p for a, p in zip(row, phi, strict=True)))
    return y, yd, new, phi2


def estimator_step(
    state: EstimatorState,
    gains: EstimatorGains,
    R_d: Motor,
    r_s: Sequence[float],
    r_s_dot: Sequence[float],
    w: Sequence[float],
    dt: float,
) -> tuple[EstimatorOutput, EstimatorState]:
    """Estimates now and the state after ``dt`` [s] (eqs. 49-52).

    ``R_d`` desired rotor, ``r_s``/``r_s_dot`` (4,) vehicle rotor coefficients and rate,
    ``w`` (3,) S{Omega_S} (world angular velocity bivector, = -omega) [rad/s].
    """
    R_hat = state.rotor if state.rotor is not None else R_d
    e0, e1, e2 = (R_d * R_hat.reverse()).log()[:3].tolist()  # g~, eq. (50)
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
    y, yd, new, phi2 = _series(state.W, phi, dphi, g, dt)  # eq. (51): D Phi, C Phi
    size2 = sum(map(_sumsq, new[3:])) * phi2  # >= |B2_hat|_F^2 (Cauchy-Schwarz)
    bound = gains.b2_bound
    if size2 > bound * bound:
        k = bound / math.sqrt(size2)
        new[3:] = [tuple(k * a for a in row) for row in new[3:]]
    f0, f1, f2, b00, b01, b02, b10, b11, b12, b20, b21, b22 = y
    a1, a2 = gains.alpha1, gains.alpha2
    xi = (  # B2_hat S{Omega} + f_hat
        b00 * w0 + b01 * w1 + b02 * w2 + f0,
        b10 * w0 + b11 * w1 + b12 * w2 + f1,
        b20 * w0 + b21 * w1 + b22 * w2 + f2,
    )
    rate = (  # eq. (49) with eps of eq. (50)
        dt * (xi[0] + a1 * e0 + a2 * _sign(e0)),
        dt * (xi[1] + a1 * e1 + a2 * _sign(e1)),
        dt * (xi[2] + a1 * e2 + a2 * _sign(e2)),
    )
    # R_hat' = gamma_hat' R_hat, one exponential step; the product of unit rotors stays unit to
    # rounding (the logarithm rescales the rotor part anyway)
    R_next = Motor.exp((*rate, 0.0, 0.0, 0.0)) * R_hat
    nxt = EstimatorState(rotor=R_next, W=tuple(new), order=state.order)
    out = EstimatorOutput(
        f=(f0, f1, f2),
        B2=((b00, b01, b02), (b10, b11, b12), (b20, b21, b22)),
        f_dot=(yd[0], yd[1], yd[2]),
        B2_dot=((yd[3], yd[4], yd[5]), (yd[6], yd[7], yd[8]), (yd[9], yd[10], yd[11])),
        error=(e0, e1, e2),
        xi=xi,
    )
    return out, nxt


def _sumsq(row: tuple[float, ...]) -> float:
    if len(row) == 5:
        a, b, c, d, e = row
        return a * a + b * b + c * c + d * d + e * e
    return sum(x * x for x in row)


def _sign(x: float) -> float:
    return 1.0 if x > 0.0 else -1.0 if x < 0.0 else 0.0
