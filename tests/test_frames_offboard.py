"""Conversions the offboard process added to mcopter_offboard.frames, with round trips."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from mcopter_offboard import frames


def test_quat_rotate_matches_the_rotation_matrix() -> None:
    rng = np.random.default_rng(3)
    q = rng.normal(size=(50, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    v = rng.normal(size=(50, 3))
    expected = Rotation.from_quat(q, scalar_first=True).apply(v)
    np.testing.assert_allclose(frames.quat_rotate(q, v), expected, atol=1e-12)


def test_quat_rotate_round_trip_and_known_value() -> None:
    rng = np.random.default_rng(4)
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    v = rng.normal(size=3)
    back = frames.quat_rotate(frames.quat_conjugate(q), frames.quat_rotate(q, v))
    np.testing.assert_allclose(back, v, atol=1e-12)
    yaw90 = np.array([np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)])
    np.testing.assert_allclose(frames.quat_rotate(yaw90, [1.0, 0.0, 0.0]), [0, 1, 0], atol=1e-15)


def test_body_frd_velocity_to_ned_agrees_with_the_enu_flu_path() -> None:
    """An ODOMETRY velocity in BODY_FRD rotated with q_ned_frd is the ENU velocity obtained
    by rotating the same vector expressed in FLU with q_enu_flu."""
    rng = np.random.default_rng(5)
    q_enu_flu = rng.normal(size=4)
    q_enu_flu /= np.linalg.norm(q_enu_flu)
    v_flu = rng.normal(size=3)
    v_ned = frames.quat_rotate(frames.q_ned_frd_from_enu_flu(q_enu_flu), frames.flu_to_frd(v_flu))
    np.testing.assert_allclose(
        frames.ned_to_enu(v_ned), frames.quat_rotate(q_enu_flu, v_flu), atol=1e-12
    )


def test_single_value_fast_paths_equal_the_batched_ones() -> None:
    """quat_multiply / ned_to_enu / enu_to_ned on one value take a plain-float path; it
    gives bit-for-bit the batched result."""
    rng = np.random.default_rng(6)
    p, q = rng.normal(size=(2, 8, 4))
    v = rng.normal(size=(8, 3))
    batched = frames.quat_multiply(p, q)
    for i in range(8):
        single = frames.quat_multiply(p[i], q[i])
        assert single.shape == (4,)
        np.testing.assert_array_equal(single, batched[i])
        np.testing.assert_array_equal(frames.ned_to_enu(v[i]), frames.ned_to_enu(v)[i])
        np.testing.assert_array_equal(frames.enu_to_ned(v[i]), frames.enu_to_ned(v)[i])
    assert frames.quat_multiply(p[0], q).shape == (8, 4)  # broadcasting still batched
