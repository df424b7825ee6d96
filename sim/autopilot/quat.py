"""Scalar Hamilton quaternion helpers on float tuples (w, x, y, z), for the inner loops.

Plain floats because the autopilot runs them hundreds of times per simulated second; no
frame conversion happens here (that is :mod:`mcopter_offboard.frames`' job).
"""

from __future__ import annotations

import math

Quat = tuple[float, float, float, float]
Vec = tuple[float, float, float]


def mul(a: Quat, b: Quat) -> Quat:
    """Hamilton product ``a b``."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def conj(q: Quat) -> Quat:
    """Conjugate (the inverse of a unit quaternion)."""
    return (q[0], -q[1], -q[2], -q[3])


def canonical(q: Quat) -> Quat:
    """The sign of ``q`` with w >= 0 (PX4's ``Quaternion::canonical``)."""
    for c in q:
        if c != 0.0:
            return q if c > 0.0 else (-q[0], -q[1], -q[2], -q[3])
    return q


def normalized(q: Quat) -> Quat:
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def dcm_z(q: Quat) -> Vec:
    """Third column of the rotation matrix: the body z axis in the world frame."""
    w, x, y, z = q
    return (2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y))


def rotate(q: Quat, v: Vec) -> Vec:
    """``q v q*``: vector ``v`` rotated by ``q``."""
    w, x, y, z = q
    vx, vy, vz = v
    # t = 2 (q_vec x v)
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (
        vx + w * tx + (y * tz - z * ty),
        vy + w * ty + (z * tx - x * tz),
        vz + w * tz + (x * ty - y * tx),
    )


def from_two_vectors(src: Vec, dst: Vec, eps: float = 1e-5) -> Quat:
    """Shortest rotation taking direction ``src`` to ``dst`` (PX4's ``Quatf(src, dst)``)."""
    sx, sy, sz = src
    dx, dy, dz = dst
    cx, cy, cz = sy * dz - sz * dy, sz * dx - sx * dz, sx * dy - sy * dx
    dot = sx * dx + sy * dy + sz * dz
    if math.sqrt(cx * cx + cy * cy + cz * cz) < eps and dot < 0.0:
        ax, ay, az = abs(sx), abs(sy), abs(sz)
        if ax < ay:
            e = (1.0, 0.0, 0.0) if ax < az else (0.0, 0.0, 1.0)
        else:
            e = (0.0, 1.0, 0.0) if ay < az else (0.0, 0.0, 1.0)
        cx, cy, cz = sy * e[2] - sz * e[1], sz * e[0] - sx * e[2], sx * e[1] - sy * e[0]
        w = 0.0
    else:
        w = dot + math.sqrt((sx * sx + sy * sy + sz * sz) * (dx * dx + dy * dy + dz * dz))
    return normalized((w, cx, cy, cz))


def from_rotation_matrix(m: tuple[Vec, Vec, Vec]) -> Quat:
    """Unit quaternion of a rotation matrix given as rows (Shepperd's method), w >= 0."""
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = m
    tr = m00 + m11 + m22
    if tr > 0.0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = (0.25 * s, (m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s)
    elif m00 > m11 and m00 > m22:
        s = 2.0 * math.sqrt(1.0 + m00 - m11 - m22)
        q = ((m21 - m12) / s, 0.25 * s, (m01 + m10) / s, (m02 + m20) / s)
    elif m11 > m22:
        s = 2.0 * math.sqrt(1.0 + m11 - m00 - m22)
        q = ((m02 - m20) / s, (m01 + m10) / s, 0.25 * s, (m12 + m21) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + m22 - m00 - m11)
        q = ((m10 - m01) / s, (m02 + m20) / s, (m12 + m21) / s, 0.25 * s)
    return canonical(normalized(q))


def yaw_of(q: Quat) -> float:
    """Heading of ``q`` about the world z axis (ZYX Euler yaw) [rad]."""
    w, x, y, z = q
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def from_yaw(yaw_rad: float) -> Quat:
    """Level attitude with heading ``yaw_rad`` about the world z axis."""
    return (math.cos(0.5 * yaw_rad), 0.0, 0.0, math.sin(0.5 * yaw_rad))


def is_unit(q: Quat, tol: float = 1e-3) -> bool:
    """Finite and of norm within ``tol`` of 1 (ArduPilot's ``is_unit_length`` uses 1e-3)."""
    n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]
    return math.isfinite(n2) and abs(math.sqrt(n2) - 1.0) <= tol
