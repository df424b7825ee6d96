"""Smooth scalar profiles shared by the trajectories: the minimum-jerk quintic and a phase ramp.

Every function returns plain floats (a value and its first three time derivatives), so the
trajectories stay cheap enough to evaluate inside a 250 Hz control step.
"""

from __future__ import annotations

from typing import NamedTuple


class Profile(NamedTuple):
    """A scalar s(t) and derivatives: ``s`` [-], ``d1`` [1/s], ``d2`` [1/s^2], ``d3`` [1/s^3]."""

    s: float
    d1: float
    d2: float
    d3: float


def min_jerk(t_s: float, duration_s: float) -> Profile:
    """Rest-to-rest minimum-jerk blend from 0 to 1 over ``[0, duration_s]``.

    s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 with tau = t / T: zero velocity and acceleration
    at both ends. Before 0 the profile is 0, after T it is 1 (all derivatives zero). The
    jerk is 60 / T^3 at both ends of the interval and zero outside it.
    """
    if t_s <= 0.0:
        return Profile(0.0, 0.0, 0.0, 0.0)
    if t_s >= duration_s:
        return Profile(1.0, 0.0, 0.0, 0.0)
    tau = t_s / duration_s
    u = 1.0 - tau
    inv_t = 1.0 / duration_s
    return Profile(
        tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau),
        30.0 * tau * tau * u * u * inv_t,
        60.0 * tau * u * (1.0 - 2.0 * tau) * inv_t * inv_t,
        (60.0 - 360.0 * tau + 360.0 * tau * tau) * inv_t * inv_t * inv_t,
    )


def ramped_phase(t_s: float, rate_rad_s: float, ramp_s: float) -> Profile:
    """Phase phi(t) [rad] whose rate rises smoothly from 0 to ``rate_rad_s`` over ``ramp_s``.

    phi' = rate * s(t / ramp) with s the minimum-jerk blend, so phi'' and phi''' are
    continuous (phi''' = rate s''/ramp^2 vanishes at both ends of the ramp): the position,
    velocity, acceleration and jerk of a curve driven by phi are all continuous. phi = 0 for
    t <= 0; after the ramp phi = rate (ramp / 2 + t - ramp). ``ramp_s = 0``: phi = rate t.
    """
    if t_s <= 0.0:
        return Profile(0.0, 0.0, 0.0, 0.0)
    if t_s >= ramp_s:
        return Profile(rate_rad_s * (t_s - 0.5 * ramp_s), rate_rad_s, 0.0, 0.0)
    blend = min_jerk(t_s, ramp_s)
    tau = t_s / ramp_s
    tau4 = tau * tau * tau * tau
    integral = ramp_s * tau4 * (2.5 - 3.0 * tau + tau * tau)  # int_0^t s dt
    return Profile(
        rate_rad_s * integral,
        rate_rad_s * blend.s,
        rate_rad_s * blend.d1,
        rate_rad_s * blend.d2,
    )
