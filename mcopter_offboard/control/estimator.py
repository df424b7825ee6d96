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
C_l are projected onto ``sum_l |C_l|_F / l! <= b2_bound < 1/2`` so that
``(1/2 I - B2_hat)`` of the pseudo-control stays invertible (a standard parameter
projection; the paper's proof assumes B2 bounded).

Every step is explicit Euler with the controller's dt. Rotation bivectors are in the
algebra's coefficients (``S{Omega_S} = -omega``, world).
"""

from __future__ import annotations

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

_FACT = (1.0, 1.0, 2.0, 6.0)


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


@dataclass(frozen=True, slots=True)
class EstimatorState:
    """``R_hat`` (8 rotor coefficients, None before the first step) and C_l, D_l, l = 0..N."""

    rotor: tuple[float, ...] | None
    C: tuple[np.ndarray, ...]
    D: tuple[np.ndarray, ...]

    @property
    def order(self) -> int:
        return len(self.D) - 1


@dataclass(frozen=True, slots=True)
class EstimatorOutput:
    """Estimates at the current step (before the update), world bivector coefficients.

    ``f`` (3,) f_hat [rad/s], ``B2`` (3, 3) B2_hat, ``f_dot`` and ``B2_dot`` their time
    derivatives (eq. 52 and the motion of R_s), ``error`` (3,) g~ [rad].
    """

    f: np.ndarray
    B2: np.ndarray
    f_dot: np.ndarray
    B2_dot: np.ndarray
    error: np.ndarray


def initial_estimator(order: int) -> EstimatorState:
    """Zero C_l, D_l (shapes 3 x 3 4^l and 3 x 4^l) and no R_hat yet."""
    C = tuple(_frozen(np.zeros((3, 3 * 4**l))) for l in range(order + 1))
    D = tuple(_frozen(np.zeros((3, 4**l))) for l in range(order + 1))
    return EstimatorState(rotor=None, C=C, D=D)


def kronecker_features(
    r: np.ndarray, r_dot: np.ndarray, order: int
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """``phi_l = r^(x)l`` and their time derivatives for l = 0..order (Assumption 1).

    ``r`` (4,) the rotor coefficients S{R_s}, ``r_dot`` (4,) their rate.
    """
    phis = [np.ones(1)]
    dots = [np.zeros(1)]
    for _ in range(order):
        phis.append(np.kron(phis[-1], r))
        dots.append(np.kron(dots[-1], r) + np.kron(phis[-2], r_dot))
    return phis, dots


def _project(C: list[np.ndarray], bound: float) -> list[np.ndarray]:
    size = sum(float(np.linalg.norm(c)) / _FACT[l] for l, c in enumerate(C))
    if size <= bound:
        return C
    k = bound / size
    return [k * c for c in C]


def estimator_step(
    state: EstimatorState,
    gains: EstimatorGains,
    R_d: Motor,
    r_s: np.ndarray,
    r_s_dot: np.ndarray,
    w: np.ndarray,
    dt: float,
) -> tuple[EstimatorOutput, EstimatorState]:
    """Estimates now and the state after ``dt`` [s] (eqs. 49-52).

    ``R_d`` desired rotor, ``r_s``/``r_s_dot`` (4,) vehicle rotor coefficients and rate,
    ``w`` (3,) S{Omega_S} (world angular velocity bivector, = -omega) [rad/s].
    """
    R_hat = Motor(state.rotor) if state.rotor is not None else R_d
    err = np.asarray((R_d * R_hat.reverse()).log()[:3])  # g~, eq. (50)
    phis, dots = kronecker_features(r_s, r_s_dot, state.order)
    f = np.zeros(3)
    f_dot = np.zeros(3)
    B2 = np.zeros((3, 3))
    B2_dot = np.zeros((3, 3))
    new_C: list[np.ndarray] = []
    new_D: list[np.ndarray] = []
    for l, (C, D, phi, dphi) in enumerate(zip(state.C, state.D, phis, dots, strict=True)):
        inv = 1.0 / _FACT[l]
        n = phi.shape[0]
        D_rate = (gains.gamma1 * inv) * np.outer(err, phi)  # eq. (52)
        C_rate = (gains.gamma2 * inv) * np.outer(err, np.kron(w, phi))  # eq. (52)
        C3 = C.reshape(3, 3, n)
        f += inv * (D @ phi)  # eq. (51)
        B2 += inv * (C3 @ phi)  # eq. (51)
        f_dot += inv * (D_rate @ phi + D @ dphi)
        B2_dot += inv * (C_rate.reshape(3, 3, n) @ phi + C3 @ dphi)
        new_C.append(C + dt * C_rate)
        new_D.append(D + dt * D_rate)
    eps = gains.alpha1 * err + gains.alpha2 * np.sign(err)  # eq. (50)
    rate = B2 @ w + f + eps  # eq. (49)
    step = Motor.exp((dt * rate[0], dt * rate[1], dt * rate[2], 0.0, 0.0, 0.0))
    R_next = (step * R_hat).normalized()
    new_C = _project(new_C, gains.b2_bound)
    nxt = EstimatorState(
        rotor=tuple(R_next.coeffs.tolist()),
        C=tuple(_frozen(c) for c in new_C),
        D=tuple(_frozen(d) for d in new_D),
    )
    out = EstimatorOutput(f=f, B2=B2, f_dot=f_dot, B2_dot=B2_dot, error=err)
    return out, nxt
