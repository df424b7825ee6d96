"""The reference motor M_r (eq. 48) and the solve for R_d and the collective thrust.

The paper fixes R_d by the yaw equation and the unit norm of eq. (48) "and three other
equations deduced later": the last equation of sec. 4,
``m^-1 R_d F_prop ~R_d = U_F`` with ``F_prop = (0, 0, sum F_i)``, says that the body z axis
of R_d points along the translational pseudo-control ``U_F`` (world, gravity included) and
that ``sum F_i = m |U_F|``. Together with the yaw ``psi_r`` of eq. (48) (the Z-Y-X yaw of
the Hamilton quaternion ``(r0, r1, r2, r3)``) this has the closed-form solution
``R_d = Rz(psi_r) Ry(theta) Rx(phi)`` with ``Rz(-psi_r) b3 = (cos phi sin theta,
-sin phi, cos phi cos theta)``, computed here. World ENU, body FLU, SI units; components
are one vehicle's floats or a batch's (N,) arrays (:mod:`.ops`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from mcopter_offboard.algebra import Motor

from .. import frames
from .ops import FLOATS, Ops, Scalar

__all__ = ["desired_attitude", "reference_motor", "yaw_of"]

Quat = tuple[Scalar, Scalar, Scalar, Scalar]


def yaw_of(q: Sequence[float]) -> float:
    """Eq. (48): psi = atan2(2 (r0 r3 + r1 r2), 1 - 2 (r2^2 + r3^2)) of (w, x, y, z) [rad]."""
    return frames.yaw_enu(q, math.atan2)


def limit_tilt(
    a: Sequence[Scalar], max_tilt_rad: Scalar, min_up: Scalar, ops: Ops = FLOATS
) -> tuple[Scalar, Scalar, Scalar]:
    """The pseudo-control acceleration ``a`` (world) with ``a_z >= min_up`` and its tilt
    from the vertical at most ``max_tilt_rad`` (the horizontal part shrinks)."""
    ax, ay, az = a
    az = ops.maximum(az, min_up)
    h = ops.hypot(ax, ay)
    h_max = az * ops.tan(max_tilt_rad)
    over = h > h_max  # then h > 0 (h_max > 0)
    k = ops.where(over, h_max / ops.where(over, h, 1.0), 1.0)
    return ax * k, ay * k, az


def desired_attitude(a: Sequence[Scalar], yaw_rad: Scalar, ops: Ops = FLOATS) -> Quat:
    """R_d as (w, x, y, z): body z along ``a`` (world, any non-zero vector), yaw ``yaw_rad``.

    Exact solution of eq. (48) plus ``R_d e3 = a / |a|`` (Z-Y-X angles; needs a_z > 0 in the
    yaw-rotated frame, which :func:`limit_tilt` guarantees).
    """
    n = ops.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
    bx, by, bz = a[0] / n, a[1] / n, a[2] / n
    cy, sy = ops.cos(yaw_rad), ops.sin(yaw_rad)
    px = cy * bx + sy * by  # Rz(-psi) b3
    py = -sy * bx + cy * by
    roll = -ops.asin(ops.maximum(-1.0, ops.minimum(1.0, py)))
    pitch = ops.atan2(px, bz)
    c1, s1 = ops.cos(0.5 * yaw_rad), ops.sin(0.5 * yaw_rad)
    c2, s2 = ops.cos(0.5 * pitch), ops.sin(0.5 * pitch)
    c3, s3 = ops.cos(0.5 * roll), ops.sin(0.5 * roll)
    return (
        c3 * c2 * c1 + s3 * s2 * s1,
        s3 * c2 * c1 - c3 * s2 * s1,
        c3 * s2 * c1 + s3 * c2 * s1,
        c3 * c2 * s1 - s3 * s2 * c1,
    )


def rotor_of(q: Sequence[Scalar], ops: Ops = FLOATS) -> Motor:
    """The rotor of a Hamilton quaternion (w, x, y, z): ``w - x e23 - y e31 - z e12``."""
    return ops.motor((q[0], -q[1], -q[2], -q[3], 0.0, 0.0, 0.0, 0.0))


def pose_motor(q: Sequence[float], t: Sequence[float]) -> Motor:
    """``T(t) R(q)`` (eq. 17 / 40): the motor of x -> R(q) x + t."""
    return Motor((1.0, 0.0, 0.0, 0.0, 0.5 * t[0], 0.5 * t[1], 0.5 * t[2], 0.0)) * rotor_of(q)


def reference_motor(q_d: Sequence[float], t_r: Sequence[float]) -> Motor:
    """M_r of eq. (48) with the translation in world coordinates: ``T(t_r) R_d``.

    The paper writes ``R_d (1 + t_r I_m / 2)``, which would put the vehicle at R_d t_r; with
    the state motor M = T R of eq. (40) the reference has the same factor order.
    """
    return pose_motor(q_d, t_r)
