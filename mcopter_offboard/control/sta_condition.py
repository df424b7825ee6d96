"""A sufficient condition on the super-twisting gains for a scenario's disturbance bound.

With ``s' = -u + d`` and the law's ``u = k2 |s|^(1/2) sign s + nu``, ``nu' = alpha sign s``
(eq. 56, :mod:`.sta`), the error ``x2 = d - nu`` obeys
``s' = -k2 |s|^(1/2) sign s + x2``, ``x2' = -alpha sign s + d'``: the super-twisting system
of Moreno and Osorio (2012, IEEE TAC 57(4), "Strict Lyapunov functions for the
super-twisting algorithm") with their ``k1 = k2``, ``k2 = alpha`` and a perturbation
``|d'| <= L``. Their strict Lyapunov function proves finite-time convergence to ``s = 0``
whenever

    alpha > 3 L + 2 L^2 / k2^2.

The margin is ``alpha / (3 L + 2 L^2 / k2^2)`` (> 1: the condition holds) and the largest
admissible ``L`` is the positive root of ``2 L^2 / k2^2 + 3 L = alpha``. It is a sufficient
condition for the exact algorithm only: inside a boundary layer the law is linear, and a
step of ``d`` (an acceleration step, the mass event) has no bounded derivative, after which
the condition only says the algorithm re-converges.

For the translational block ``d`` is the scenario's additive acceleration (world ENU, the
model has no such term): ``|d'| <= sum_j 2 pi f_j |A_j|`` per axis over its sinusoids.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from mcopter_offboard.config.gains import MotorSTAGains
from mcopter_offboard.config.scenario import AccelerationProfile

__all__ = [
    "StaMargin",
    "disturbance_rate_bound",
    "max_disturbance_rate",
    "moreno_osorio_margin",
    "translational_margins",
]

Vec = tuple[float, float, float]


def moreno_osorio_margin(k2: float, alpha: float, rate_bound: float) -> float:
    """``alpha / (3 L + 2 L^2 / k2^2)`` for ``L = rate_bound``; inf for ``L = 0``."""
    L = float(rate_bound)
    need = 3.0 * L + 2.0 * L * L / (k2 * k2)
    return math.inf if need == 0.0 else float(alpha) / need


def max_disturbance_rate(k2: float, alpha: float) -> float:
    """The largest ``L`` with ``alpha >= 3 L + 2 L^2 / k2^2`` (units of alpha)."""
    a = 2.0 / (k2 * k2)
    return (math.sqrt(9.0 + 4.0 * a * alpha) - 3.0) / (2.0 * a)


def disturbance_rate_bound(profile: AccelerationProfile) -> Vec:
    """Bound on the derivative of the sinusoids of ``profile`` per ENU axis [m/s^3]
    (steps excluded: they are jumps)."""
    b = [0.0, 0.0, 0.0]
    for term in profile.sinusoids:
        w = 2.0 * math.pi * term.frequency_hz
        for i in range(3):
            b[i] += w * abs(term.amplitude_m_s2[i])
    return (b[0], b[1], b[2])


@dataclass(frozen=True, slots=True)
class StaMargin:
    """Per ENU axis: the bound ``L`` [m/s^3], the margin [-] and the largest admissible
    ``L`` of the gains [m/s^3]; ``holds`` whether every margin exceeds 1."""

    rate_bound: Vec
    margin: Vec
    max_rate: Vec

    @property
    def holds(self) -> bool:
        return all(m > 1.0 for m in self.margin)


def translational_margins(gains: MotorSTAGains, profile: AccelerationProfile) -> StaMargin:
    """The condition for the translational gains ``k2_translation, alpha_translation``
    against the scenario's acceleration profile."""
    bound = disturbance_rate_bound(profile)
    k2: Sequence[float] = gains.k2_translation
    alpha: Sequence[float] = gains.alpha_translation
    margin = tuple(moreno_osorio_margin(k2[i], alpha[i], bound[i]) for i in range(3))
    top = tuple(max_disturbance_rate(k2[i], alpha[i]) for i in range(3))
    return StaMargin(bound, (margin[0], margin[1], margin[2]), (top[0], top[1], top[2]))
