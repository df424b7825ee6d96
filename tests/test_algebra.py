"""Motor algebra: group laws, rigid-map views, exp/log, batch vs single path."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

from mcopter_offboard.algebra import (
    BASIS,
    Motor,
    S,
    S_inv,
    commutator,
    join_bivector,
    line_from_point_direction,
    split_bivector,
)

PROPS = settings(max_examples=200, deadline=None)

quats = arrays(np.float64, (4,), elements=st.floats(-1, 1)).filter(
    lambda q: np.linalg.norm(q) > 0.1
)
vec3 = arrays(np.float64, (3,), elements=st.floats(-10, 10))
motors = st.builds(Motor.from_rotation_translation, quats, vec3)
even = arrays(np.float64, (8,), elements=st.floats(-2, 2))
invertible = even.filter(lambda c: np.linalg.norm(c[:4]) > 0.1)
# bivectors with rotation half-angle |u| < pi/2 - 1e-3 (rotation angle below pi)
bivectors = arrays(np.float64, (6,), elements=st.floats(-5, 5)).map(
    lambda b: np.concatenate([b[:3] * min(1.0, 1.57 / max(np.linalg.norm(b[:3]), 1e-300)), b[3:]])
)
points = arrays(np.float64, (3,), elements=st.floats(-10, 10))


def same_motor(A: Motor, B: Motor, tol: float = 1e-12) -> bool:
    """A == +-B coefficient-wise (both describe the same rigid map)."""
    a, b = A.coeffs, B.coeffs
    return min(np.abs(a - b).max(), np.abs(a + b).max()) <= tol * max(1.0, np.abs(b).max())


def test_basis_order_is_the_papers() -> None:
    assert BASIS == ("1", "e23", "e31", "e12", "e41", "e42", "e43", "I")


# -- group laws --------------------------------------------------------------------------


@PROPS
@given(even)
def test_identity_is_neutral(c: np.ndarray) -> None:
    M = Motor(c)
    np.testing.assert_array_equal((Motor.identity() * M).coeffs, c)
    np.testing.assert_array_equal((M * Motor.identity()).coeffs, c)


@PROPS
@given(even, even, even)
def test_product_is_associative(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> None:
    A, B, C = Motor(a), Motor(b), Motor(c)
    np.testing.assert_allclose(((A * B) * C).coeffs, (A * (B * C)).coeffs, atol=1e-13)


@PROPS
@given(motors)
def test_unit_motor_times_reverse_is_one(M: Motor) -> None:
    np.testing.assert_allclose((M * M.reverse()).coeffs, np.eye(8)[0], atol=1e-13)
    np.testing.assert_allclose((M.reverse() * M).coeffs, np.eye(8)[0], atol=1e-13)
    np.testing.assert_allclose(M.norm_squared(), [1.0, 0.0], atol=1e-13)
    assert abs(M.norm() - 1.0) < 1e-15


@PROPS
@given(invertible)
def test_inverse_of_general_even_element(c: np.ndarray) -> None:
    M = Motor(c)
    one = np.eye(8)[0]
    np.testing.assert_allclose((M * M.inverse()).coeffs, one, atol=1e-11)
    np.testing.assert_allclose((M.inverse() * M).coeffs, one, atol=1e-11)


@PROPS
@given(invertible)
def test_normalized_is_exactly_unit_and_idempotent(c: np.ndarray) -> None:
    N = Motor(c).normalized()
    np.testing.assert_allclose(N.norm_squared(), [1.0, 0.0], atol=1e-14)
    np.testing.assert_allclose(N.normalized().coeffs, N.coeffs, atol=1e-14)
    np.testing.assert_allclose(N.inverse().coeffs, N.reverse().coeffs, atol=1e-14)


@PROPS
@given(motors, st.floats(0.01, 100.0))
def test_scaled_motor_normalizes_back(M: Motor, alpha: float) -> None:
    # eq. (24): a general motor alpha M
    A = Motor(alpha * M.coeffs)
    np.testing.assert_allclose(A.norm(), alpha, rtol=1e-14)
    assert same_motor(A.normalized(), M)


# -- rigid-map views ---------------------------------------------------------------------


@PROPS
@given(motors, motors)
def test_product_is_matrix_product(A: Motor, B: Motor) -> None:
    np.testing.assert_allclose((A * B).to_matrix(), A.to_matrix() @ B.to_matrix(), atol=1e-12 * 100)


@PROPS
@given(quats, vec3, points)
def test_from_rotation_translation_matches_scipy(q: np.ndarray, t: np.ndarray, x) -> None:
    M = Motor.from_rotation_translation(q, t)
    rot = Rotation.from_quat(q, scalar_first=True)
    np.testing.assert_allclose(M.apply(x), rot.apply(x) + t, atol=1e-12)
    np.testing.assert_allclose(M.to_matrix()[:3, :3], rot.as_matrix(), atol=1e-14)
    np.testing.assert_allclose(M.to_matrix()[3], [0, 0, 0, 1])
    np.testing.assert_allclose(M.translation(), t, atol=1e-13)
    qn = q / np.linalg.norm(q)
    np.testing.assert_allclose(M.rotation_quaternion(), qn, atol=1e-15)  # same sign kept


@PROPS
@given(motors, points)
def test_apply_is_matrix_and_point_sandwich(M: Motor, x: np.ndarray) -> None:
    np.testing.assert_allclose(M.apply(x), (M.to_matrix() @ np.r_[x, 1.0])[:3], atol=1e-12)
    # the paper's point embedding X = 1 + I_m S^-1(x), moved by M X ~bar M
    X = Motor(np.r_[1.0, 0, 0, 0, x, 0.0])
    Y = (M * X * M.reverse_dual_conjugate()).coeffs
    np.testing.assert_allclose(Y[[0, 1, 2, 3, 7]], [1, 0, 0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(Y[4:7], M.apply(x), atol=1e-11)


@PROPS
@given(motors)
def test_matrix_round_trip(M: Motor) -> None:
    T = M.to_matrix()
    np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-14)
    assert same_motor(Motor.from_matrix(T), M, tol=1e-13)


@PROPS
@given(vec3.filter(lambda a: np.linalg.norm(a) > 1e-3), st.floats(-10, 10))
def test_rotor_is_right_handed_like_scipy(axis: np.ndarray, angle: float) -> None:
    R = Motor.rotor(axis, angle)
    n = axis / np.linalg.norm(axis)
    expected = Rotation.from_rotvec(angle * n).as_matrix()
    np.testing.assert_allclose(R.to_matrix()[:3, :3], expected, atol=1e-14)
    # Hamilton q = (c, s n) <-> R = c - s (n1 e23 + n2 e31 + n3 e12)
    c, s = math.cos(angle / 2), math.sin(angle / 2)
    np.testing.assert_allclose(R.coeffs, [c, *(-s * n), 0, 0, 0, 0], atol=1e-15)


def test_rotor_known_value() -> None:
    # 90 deg about z takes x to y
    np.testing.assert_allclose(
        Motor.rotor([0, 0, 1], np.pi / 2).apply([1, 0, 0]), [0, 1, 0], atol=1e-15
    )


@PROPS
@given(vec3, vec3, points)
def test_translators_add(a: np.ndarray, b: np.ndarray, x: np.ndarray) -> None:
    np.testing.assert_allclose(Motor.translator(a).apply(x), x + a, atol=1e-13)
    np.testing.assert_allclose(
        (Motor.translator(a) * Motor.translator(b)).coeffs,
        Motor.translator(a + b).coeffs,
        atol=1e-14,
    )


@PROPS
@given(motors)
def test_translation_body_is_rotated_back(M: Motor) -> None:
    R = M.to_matrix()[:3, :3]
    np.testing.assert_allclose(M.translation_body(), R.T @ M.translation(), atol=1e-12)


@PROPS
@given(motors, vec3.filter(lambda n: np.linalg.norm(n) > 1e-2), points)
def test_apply_lines_moves_the_line(M: Motor, n: np.ndarray, p: np.ndarray) -> None:
    n = n / np.linalg.norm(n)
    line = np.r_[n, np.cross(n, p)]  # l = n + I_m (n x p): direction n through p
    R = M.to_matrix()[:3, :3]
    n2, p2 = R @ n, M.apply(p)
    np.testing.assert_allclose(M.apply_lines(line), np.r_[n2, np.cross(n2, p2)], atol=1e-11)


# -- exp / log ---------------------------------------------------------------------------


@PROPS
@given(bivectors)
def test_log_exp_round_trip(B: np.ndarray) -> None:
    M = Motor.exp(B)
    np.testing.assert_allclose(M.norm_squared(), [1.0, 0.0], atol=1e-14)
    np.testing.assert_allclose(M.log(), B, atol=1e-12 * max(1.0, np.abs(B).max()))


@PROPS
@given(motors)
def test_exp_log_round_trip(M: Motor) -> None:
    L = M.log()
    assert np.linalg.norm(L[:3]) <= np.pi / 2 + 1e-15  # shortest branch: angle <= pi
    assert same_motor(Motor.exp(L), M)


def screw(n: np.ndarray, p: np.ndarray, theta: float, d: float) -> Motor:
    """Right-handed screw about the line (n, through p): angle theta, slide d, by products."""
    T = Motor.translator
    return T(p) * Motor.rotor(n, theta) * T(-p) * T(d * n)


ANGLES = [0.0, 1e-15, 1e-8, 1.0, np.pi - 1e-6]


@pytest.mark.parametrize("theta", ANGLES)
@pytest.mark.parametrize("d", [0.0, 0.7])
def test_exp_log_accuracy_at_listed_angles(theta: float, d: float) -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        p = rng.normal(size=3)
        # closed form: B = -theta/2 (n + I_m n x p) + I_m d/2 n
        B = np.r_[-theta / 2 * n, d / 2 * n - theta / 2 * np.cross(n, p)]
        M = screw(n, p, theta, d)
        scale = np.abs(B)
        err = np.abs(M.log() - B)
        # componentwise: 1e-12 relative, or 1e-15 absolute for components that are zero
        assert np.all(err <= 1e-12 * scale + 1e-15), (theta, d, err)
        np.testing.assert_allclose(Motor.exp(B).coeffs, M.coeffs, rtol=0, atol=1e-14)
        # rigid map of exp(B): x -> R(x - p) + p + d n
        R = Rotation.from_rotvec(theta * n).as_matrix()
        x = rng.normal(size=3)
        np.testing.assert_allclose(Motor.exp(B).apply(x), R @ (x - p) + p + d * n, atol=1e-14)


@pytest.mark.parametrize("theta", ANGLES)
def test_log_of_pure_rotor_is_relatively_exact(theta: float) -> None:
    n = np.array([0.48, -0.6, 0.64])
    L = Motor.rotor(n, theta).log()
    np.testing.assert_allclose(L[:3], -theta / 2 * n, rtol=1e-14, atol=0)
    np.testing.assert_array_equal(L[3:], 0.0)


@pytest.mark.parametrize("t", [[0, 0, 0], [1e-300, 0, 0], [1e-12, -3e-9, 2e-10], [3.0, -4.0, 1e5]])
def test_pure_translations(t: list[float]) -> None:
    t = np.asarray(t, dtype=float)
    L = Motor.translator(t).log()
    np.testing.assert_allclose(L, np.r_[0, 0, 0, t / 2], rtol=1e-15, atol=0)
    np.testing.assert_allclose(Motor.exp(np.r_[0, 0, 0, t / 2]).translation(), t, rtol=1e-15)


def test_log_takes_the_short_way_round() -> None:
    # 3 pi/2 about z is -pi/2 about z: the log has half-angle pi/4
    L = Motor.rotor([0, 0, 1], 1.5 * np.pi).log()
    np.testing.assert_allclose(L, [0, 0, np.pi / 4, 0, 0, 0], atol=1e-15)


# -- bivector helpers --------------------------------------------------------------------


@PROPS
@given(bivectors, bivectors)
def test_commutator_is_half_the_product_difference(A: np.ndarray, B: np.ndarray) -> None:
    a, b = Motor.from_bivector(A), Motor.from_bivector(B)
    diff = 0.5 * ((a * b).coeffs - (b * a).coeffs)
    np.testing.assert_allclose(diff[[0, 7]], 0.0, atol=1e-13)
    np.testing.assert_allclose(commutator(A, B), diff[1:7], atol=1e-13)
    # S{a x b} = -S{a} x S{b} on rotation bivectors
    np.testing.assert_allclose(commutator(A, B)[:3], -np.cross(S(A[:3]), S(B[:3])), atol=1e-13)


@PROPS
@given(bivectors)
def test_split_join_and_s_maps(B: np.ndarray) -> None:
    r, d = split_bivector(B)
    np.testing.assert_array_equal(join_bivector(r, d), B)
    np.testing.assert_array_equal(S(S_inv(r)), r)
    # S{v} = v I_E: e1 -> e23, e2 -> e31, e3 -> e12, i.e. coefficients coincide
    np.testing.assert_array_equal(S_inv([1.0, 2.0, 3.0]), [1.0, 2.0, 3.0])


# -- batch path --------------------------------------------------------------------------


def test_batch_matches_single_path() -> None:
    rng = np.random.default_rng(7)
    A, B = Motor.random(50, rng), Motor.random(50, rng)
    x = rng.normal(size=(50, 3))
    L = rng.normal(size=(50, 6))
    AB, logs, pts = (A * B).coeffs, A.log(), A.apply(x)
    exps, lines = Motor.exp(L).coeffs, A.apply_lines(L)
    for i in range(50):
        a, b = A[i], B[i]
        assert a.single and (a * b).single and Motor.exp(L[i]).single
        np.testing.assert_allclose(AB[i], (a * b).coeffs, atol=1e-15)
        np.testing.assert_allclose(logs[i], a.log(), atol=1e-15)
        np.testing.assert_allclose(pts[i], a.apply(x[i]), atol=1e-14)
        np.testing.assert_allclose(exps[i], Motor.exp(L[i]).coeffs, atol=1e-15)
        np.testing.assert_allclose(lines[i], a.apply_lines(L[i]), atol=1e-14)
        for f in ("reverse", "dual_conjugate", "reverse_dual_conjugate", "normalized", "inverse"):
            np.testing.assert_allclose(
                getattr(A, f)().coeffs[i], getattr(a, f)().coeffs, atol=1e-15
            )
        np.testing.assert_allclose(A.to_matrix()[i], a.to_matrix(), atol=1e-15)


def test_single_path_holds_python_floats() -> None:
    A, B = Motor.random(rng=1), Motor.random(rng=2)
    made = (
        Motor.screw([0, 0, 1], [1, 2, 3], 0.5, 0.2),
        Motor.rotor([0, 1, 0], 0.3),
        Motor.translator([1, 2, 3]),
        Motor.from_matrix(A.to_matrix()),
        Motor.from_bivector(np.ones(6)),
        Motor.random(),
    )
    for m in (A * B, A.reverse(), A.inverse(), A.normalized(), Motor.exp(A.log()), A, *made):
        assert m.single and m.shape == ()
        assert all(type(x) is float for x in m._c)


def test_shapes_broadcasting_and_indexing() -> None:
    rng = np.random.default_rng(0)
    A = Motor.random((4, 1), rng)
    B = Motor.random(5, rng)
    C = A * B
    assert C.shape == (4, 5) and len(C) == 4 and C.coeffs.shape == (4, 5, 8)
    np.testing.assert_allclose(C[2, 3].coeffs, (A[2, 0] * B[3]).coeffs, atol=1e-15)
    assert (Motor.random(rng=0) * B).shape == (5,)
    assert Motor.identity((2, 3)).shape == (2, 3)
    assert Motor.rotor([0, 0, 1], np.linspace(0, 1, 7)).shape == (7,)
    assert Motor.translator(np.zeros((3, 3))).shape == (3,)
    assert C.to_matrix().shape == (4, 5, 4, 4) and C.log().shape == (4, 5, 6)
    assert C.apply(np.zeros(3)).shape == (4, 5, 3)
    assert C.rotation_quaternion().shape == (4, 5, 4) and C.translation().shape == (4, 5, 3)
    assert Motor.screw(rng.normal(size=(6, 3)), [1, 2, 3], np.ones(6), 0.1).shape == (6,)
    assert Motor.from_matrix(C.to_matrix()).shape == (4, 5)
    assert len(list(B)) == 5
    with pytest.raises(TypeError):
        len(Motor.identity())
    with pytest.raises(ValueError):
        Motor(np.zeros(7))


def test_value_type_is_immutable() -> None:
    c = np.r_[1.0, np.zeros(7)]
    M = Motor(c)
    c[0] = 5.0
    assert M.coeffs[0] == 1.0
    Cb = np.tile(c, (3, 1))
    Mb = Motor(Cb)
    Cb[:] = 0.0
    assert np.all(Mb.coeffs[:, 0] == 5.0)
    for m in (M, Mb, Mb * Mb, Mb.reverse()):
        with pytest.raises(ValueError):
            m.coeffs[..., 0] = 7.0
    with pytest.raises(AttributeError):
        M.foo = 1  # type: ignore[attr-defined]


@PROPS
@given(vec3.filter(lambda n: np.linalg.norm(n) > 1e-2), points, st.floats(-3, 3), st.floats(-5, 5))
def test_screw_and_line_constructors(n: np.ndarray, p: np.ndarray, theta: float, d: float) -> None:
    n = n / np.linalg.norm(n)
    M = Motor.screw(n, p, theta, d)
    expect = screw(n, p, theta, d)
    assert same_motor(M, expect)
    R = Rotation.from_rotvec(theta * n).as_matrix()
    x = p + 2.0 * n + np.cross(n, [1.0, 2.0, 3.0])
    np.testing.assert_allclose(M.apply(x), R @ (x - p) + p + d * n, atol=1e-11)
    # the screw axis is invariant under the screw
    axis = line_from_point_direction(p, n)
    np.testing.assert_allclose(axis, np.r_[n, np.cross(n, p)], atol=1e-15)
    np.testing.assert_allclose(M.apply_lines(axis), axis, atol=1e-11)
