"""A second-order command filter on the rotor manifold: a smooth R_d with its rate and
acceleration.

The raw desired attitude ``R_d`` is solved anew each step from ``U_F`` (:mod:`.reference`);
a new 30 Hz position sample moves ``U_F`` in a step and ``R_d`` with it. The filter tracks
it on SO(3) (unit rotors = unit quaternions, world ENU, components as :mod:`.ops`):

    e = 2 log(R_raw ~R_f)                 (world rotation vector of the error) [rad]
    alpha_f = wn^2 e - 2 zeta wn omega_f  [rad/s^2]
    omega_f += dt alpha_f,   R_f = exp(omega_f dt / 2) R_f        (semi-implicit Euler)

so ``R_f`` is continuous and its rate ``omega_f`` (world) continuous; ``alpha_f`` is what
the filter does with a step of ``R_raw`` (a jump of ``wn^2`` times it). At small errors it is
the linear filter ``wn^2 / (s^2 + 2 zeta wn s + wn^2)`` on each axis; ``wn dt < 1`` keeps
the discrete filter stable.
"""

from __future__ import annotations

from dataclasses import dataclass

from .ops import Ops, Scalar
from .predictor import quat_multiply

__all__ = ["FilteredAttitude", "filter_attitude"]

Vec = tuple[Scalar, Scalar, Scalar]
Quat = tuple[Scalar, Scalar, Scalar, Scalar]


@dataclass(frozen=True, slots=True)
class FilteredAttitude:
    """``q`` the filtered attitude (w, x, y, z), ``omega`` its world angular velocity
    [rad/s], ``alpha`` its angular acceleration over the last step [rad/s^2]."""

    q: Quat
    omega: Vec
    alpha: Vec


def _rotation_vector(q: Quat, ops: Ops) -> Vec:
    """``2 log q`` of a unit quaternion on its short branch [rad]."""
    s = ops.where(q[0] < 0.0, -1.0, 1.0)
    w, x, y, z = s * q[0], s * q[1], s * q[2], s * q[3]
    n = ops.sqrt(x * x + y * y + z * z)
    k = ops.where(n > 1e-12, 2.0 * ops.atan2(n, w) / ops.where(n > 0.0, n, 1.0), 2.0)
    return (k * x, k * y, k * z)


def _exp(r: Vec, ops: Ops) -> Quat:
    """The unit quaternion of the rotation vector ``r`` [rad]."""
    n = ops.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
    k = ops.where(n > 1e-12, ops.sin(0.5 * n) / ops.where(n > 0.0, n, 1.0), 0.5)
    return (ops.cos(0.5 * n), k * r[0], k * r[1], k * r[2])


def filter_attitude(
    prev: FilteredAttitude | None,
    q_raw: Quat,
    dt: Scalar,
    wn: Scalar,
    zeta: Scalar,
    ops: Ops,
) -> FilteredAttitude:
    """One filter step towards ``q_raw`` (module docstring); ``None``: start at ``q_raw``
    at rest. ``wn`` [rad/s], ``zeta`` [-]."""
    if prev is None:
        z = 0.0 * dt
        return FilteredAttitude(q_raw, (z, z, z), (z, z, z))
    qf = prev.q
    e = _rotation_vector(quat_multiply(q_raw, (qf[0], -qf[1], -qf[2], -qf[3])), ops)
    w = prev.omega
    alpha = tuple(wn * wn * e[i] - 2.0 * zeta * wn * w[i] for i in range(3))
    w_next = tuple(w[i] + dt * alpha[i] for i in range(3))
    q = quat_multiply(_exp((dt * w_next[0], dt * w_next[1], dt * w_next[2]), ops), qf)
    n = ops.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return FilteredAttitude(
        (q[0] / n, q[1] / n, q[2] / n, q[3] / n),
        w_next,  # type: ignore[arg-type]
        alpha,  # type: ignore[arg-type]
    )
