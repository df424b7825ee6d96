"""The one place where MAVLink frames meet the paper's z-up frames.

Frames (all right-handed):

- ``enu``: world frame of the controller, the simulator and the paper: x east, y north,
  z up (ROS REP-103). The paper only says "earth frame, z up"; we fix x = east.
- ``flu``: body frame of the controller and the paper: x forward, y left, z up.
- ``ned``: MAVLink LOCAL_NED world frame: x north, y east, z down.
- ``frd``: MAVLink body frame: x forward, y right, z down.

Quaternions are Hamilton, scalar first ``(w, x, y, z)``, shape ``(..., 4)``; ``q_a_b``
rotates vectors from frame ``b`` to frame ``a`` (``v_a = q_a_b v_b q_a_b*``). The MAVLink
attitude quaternion (ATTITUDE_QUATERNION.q, SET_ATTITUDE_TARGET.q) is ``q_ned_frd``.
All functions are batched over leading axes and return new arrays.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

_SQRT_HALF = np.sqrt(0.5)
#: q_ned_enu: 180 deg about (1, 1, 0)/sqrt 2; swaps x, y and negates z.
Q_NED_ENU = np.array([0.0, _SQRT_HALF, _SQRT_HALF, 0.0])
#: q_flu_frd: 180 deg about x; negates y and z.
Q_FLU_FRD = np.array([0.0, 1.0, 0.0, 0.0])


def quat_product(p: Sequence[Any], q: Sequence[Any]) -> tuple[Any, Any, Any, Any]:
    """Hamilton product ``p q`` on components ``(w, x, y, z)``: floats, arrays or tensors.

    The one product of the package: :func:`quat_multiply` stacks it over ``(..., 4)``
    arrays; the law's predictor and command filter call it on components of any backend.
    """
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return (
        pw * qw - px * qx - py * qy - pz * qz,
        pw * qx + px * qw + py * qz - pz * qy,
        pw * qy - px * qz + py * qw + pz * qx,
        pw * qz + px * qy - py * qx + pz * qw,
    )


def quat_multiply(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product ``p q`` of (w, x, y, z) quaternions, shapes broadcast (..., 4)."""
    p = np.asarray(p, dtype=float)
    q = np.asarray(q, dtype=float)
    if p.shape == (4,) and q.shape == (4,):  # one pair: plain floats, ~10x faster
        return np.array(quat_product(p.tolist(), q.tolist()))
    return np.stack(quat_product(np.moveaxis(p, -1, 0), np.moveaxis(q, -1, 0)), axis=-1)


def body_z(q_a_b: Sequence[Any]) -> tuple[Any, Any, Any]:
    """The body z axis in frame ``a``, ``R(q_a_b) e3``, on components (w, x, y, z) (floats
    or arrays); of ``q_enu_flu`` its z component is the cosine of the tilt."""
    w, x, y, z = q_a_b
    return 2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)


def yaw_enu(q_enu_flu: Sequence[Any], atan2: Callable[[Any, Any], Any] = np.arctan2) -> Any:
    """ENU heading [rad] (from east, counter-clockwise: the Z-Y-X yaw) of an attitude's
    components (w, x, y, z), eq. (48); ``atan2`` of the components' kind (``math.atan2``
    for floats, the default for arrays)."""
    w, x, y, z = q_enu_flu
    return atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    """Conjugate (inverse of a unit quaternion), shape (..., 4)."""
    return np.asarray(q, dtype=float) * np.array([1.0, -1.0, -1.0, -1.0])


def quat_rotate(q_a_b: np.ndarray, v_b: np.ndarray) -> np.ndarray:
    """Rotate vectors from frame ``b`` to frame ``a``: ``v_a = q_a_b v_b q_a_b*``, (..., 3).

    E.g. an ODOMETRY velocity in BODY_FRD to LOCAL_NED with ``q_ned_frd``; the inverse is
    ``quat_rotate(quat_conjugate(q_a_b), v_a)``.
    """
    q = np.asarray(q_a_b, dtype=float)
    v = np.asarray(v_b, dtype=float)
    w = q[..., :1]
    u = q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def _canonical(q: np.ndarray) -> np.ndarray:
    """The sign of ``q`` with w >= 0 (q and -q are the same rotation)."""
    return np.where(q[..., :1] < 0, -q, q)


def enu_to_ned(v_enu: np.ndarray) -> np.ndarray:
    """World vector ENU -> NED, shape (..., 3): (x, y, z) -> (y, x, -z)."""
    v = np.asarray(v_enu, dtype=float)
    if v.shape == (3,):
        return np.array([v[1], v[0], -v[2]])
    return np.stack([v[..., 1], v[..., 0], -v[..., 2]], axis=-1)


def ned_to_enu(v_ned: np.ndarray) -> np.ndarray:
    """World vector NED -> ENU, shape (..., 3): (n, e, d) -> (e, n, -d)."""
    v = np.asarray(v_ned, dtype=float)
    if v.shape == (3,):
        return np.array([v[1], v[0], -v[2]])
    return np.stack([v[..., 1], v[..., 0], -v[..., 2]], axis=-1)


def flu_to_frd(v_flu: np.ndarray) -> np.ndarray:
    """Body vector FLU -> FRD, shape (..., 3): (x, y, z) -> (x, -y, -z)."""
    return np.asarray(v_flu, dtype=float) * np.array([1.0, -1.0, -1.0])


def frd_to_flu(v_frd: np.ndarray) -> np.ndarray:
    """Body vector FRD -> FLU, shape (..., 3): (x, y, z) -> (x, -y, -z)."""
    return np.asarray(v_frd, dtype=float) * np.array([1.0, -1.0, -1.0])


def q_ned_frd_from_enu_flu(q_enu_flu: np.ndarray) -> np.ndarray:
    """Attitude ``q_enu_flu`` -> MAVLink ``q_ned_frd`` (w >= 0), shape (..., 4)."""
    q = quat_multiply(quat_multiply(Q_NED_ENU, q_enu_flu), Q_FLU_FRD)
    return _canonical(q)


def q_enu_flu_from_ned_frd(q_ned_frd: np.ndarray) -> np.ndarray:
    """MAVLink attitude ``q_ned_frd`` -> ``q_enu_flu`` (w >= 0), shape (..., 4)."""
    q = quat_multiply(quat_multiply(quat_conjugate(Q_NED_ENU), q_ned_frd), Q_FLU_FRD)
    return _canonical(q)


def yaw_ned_from_enu(yaw_enu_rad: np.ndarray | float) -> np.ndarray:
    """Heading: ENU yaw (from east, counter-clockwise) -> NED yaw (from north, clockwise)."""
    return _wrap(np.pi / 2 - np.asarray(yaw_enu_rad, dtype=float))


def yaw_enu_from_ned(yaw_ned_rad: np.ndarray | float) -> np.ndarray:
    """Heading: NED yaw (from north, clockwise) -> ENU yaw (from east, counter-clockwise)."""
    return _wrap(np.pi / 2 - np.asarray(yaw_ned_rad, dtype=float))


def _wrap(angle_rad: np.ndarray) -> np.ndarray:
    """Wrap to [-pi, pi)."""
    return (angle_rad + np.pi) % (2 * np.pi) - np.pi
