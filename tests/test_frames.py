"""MAVLink NED/FRD <-> z-up ENU/FLU: known values and round trips."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

from mcopter_offboard import frames

finite = st.floats(-1e3, 1e3, allow_nan=False)
vec3 = arrays(np.float64, (3,), elements=finite)
quat = arrays(np.float64, (4,), elements=st.floats(-1, 1)).filter(
    lambda q: np.linalg.norm(q) > 1e-3
)


def _unit(q: np.ndarray) -> np.ndarray:
    return q / np.linalg.norm(q)


def _matrix(q_wxyz: np.ndarray) -> np.ndarray:
    return Rotation.from_quat(q_wxyz, scalar_first=True).as_matrix()


def test_known_positions_and_body_vectors() -> None:
    np.testing.assert_array_equal(frames.enu_to_ned([1.0, 2.0, 3.0]), [2.0, 1.0, -3.0])
    np.testing.assert_array_equal(frames.ned_to_enu([2.0, 1.0, -3.0]), [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(frames.flu_to_frd([1.0, 2.0, 3.0]), [1.0, -2.0, -3.0])


def test_level_facing_east_is_yaw_90_in_ned() -> None:
    q_ned_frd = frames.q_ned_frd_from_enu_flu(np.array([1.0, 0.0, 0.0, 0.0]))
    s = np.sqrt(0.5)
    np.testing.assert_allclose(q_ned_frd, [s, 0.0, 0.0, s], atol=1e-15)
    assert np.isclose(frames.yaw_ned_from_enu(0.0), np.pi / 2)


def test_level_facing_north_is_identity_in_ned() -> None:
    q_enu_flu = np.array([np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)])  # yaw_enu = 90 deg
    np.testing.assert_allclose(
        frames.q_ned_frd_from_enu_flu(q_enu_flu), [1.0, 0.0, 0.0, 0.0], atol=1e-15
    )


@settings(max_examples=200, deadline=None)
@given(vec3)
def test_vector_round_trips(v: np.ndarray) -> None:
    np.testing.assert_array_equal(frames.ned_to_enu(frames.enu_to_ned(v)), v)
    np.testing.assert_array_equal(frames.frd_to_flu(frames.flu_to_frd(v)), v)


@settings(max_examples=200, deadline=None)
@given(quat, vec3)
def test_quaternion_conversion_maps_the_same_physical_vector(q: np.ndarray, v_frd: np.ndarray):
    q_enu_flu = _unit(q)
    q_ned_frd = frames.q_ned_frd_from_enu_flu(q_enu_flu)
    assert q_ned_frd[0] >= 0
    direct = _matrix(q_ned_frd) @ v_frd
    via_enu = frames.enu_to_ned(_matrix(q_enu_flu) @ frames.frd_to_flu(v_frd))
    np.testing.assert_allclose(direct, via_enu, atol=1e-9 * (1 + np.abs(v_frd).max()))
    back = frames.q_enu_flu_from_ned_frd(q_ned_frd)
    assert min(np.abs(back - q_enu_flu).max(), np.abs(back + q_enu_flu).max()) < 1e-12


@settings(max_examples=200, deadline=None)
@given(st.floats(-np.pi, np.pi - 1e-9))
def test_yaw_conversion_matches_quaternions(yaw_enu: float) -> None:
    q_enu_flu = np.array([np.cos(yaw_enu / 2), 0.0, 0.0, np.sin(yaw_enu / 2)])
    q_ned_frd = frames.q_ned_frd_from_enu_flu(q_enu_flu)
    yaw_ned = Rotation.from_quat(q_ned_frd, scalar_first=True).as_euler("ZYX")[0]
    err = np.angle(np.exp(1j * (frames.yaw_ned_from_enu(yaw_enu) - yaw_ned)))
    assert abs(err) < 1e-9
    assert abs(np.angle(np.exp(1j * (frames.yaw_enu_from_ned(yaw_ned) - yaw_enu)))) < 1e-9


def test_batched_shapes() -> None:
    q = np.tile([1.0, 0.0, 0.0, 0.0], (5, 2, 1))
    assert frames.q_ned_frd_from_enu_flu(q).shape == (5, 2, 4)
    assert frames.enu_to_ned(np.zeros((7, 3))).shape == (7, 3)
