"""The paper's equations of sec. 2 checked numerically (eq. numbers of the paper).

Notation: a rotor part ``R = a0 + a`` lives in coefficients 0..3, a "dual rotor" ``R'`` of
``M = R + I_m R'`` (eq. 19) is ``(b0, b) = (c7, c4, c5, c6)``.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

from mcopter_offboard.algebra import (
    Motor,
    bivector_to_twist,
    body_velocity,
    commutator,
    motor_rate,
    space_velocity,
    twist_to_bivector,
)

PROPS = settings(max_examples=200, deadline=None)

unit3 = (
    arrays(np.float64, (3,), elements=st.floats(-1, 1))
    .filter(lambda n: np.linalg.norm(n) > 0.1)
    .map(lambda n: n / np.linalg.norm(n))
)
vec3 = arrays(np.float64, (3,), elements=st.floats(-5, 5))
angles = st.floats(-3.0, 3.0)
quats = arrays(np.float64, (4,), elements=st.floats(-1, 1)).filter(
    lambda q: np.linalg.norm(q) > 0.1
)
motors = st.builds(Motor.from_rotation_translation, quats, vec3)


def rot(a0: float, a: np.ndarray) -> Motor:
    """G3+ element ``a0 + a1 e23 + a2 e31 + a3 e12``."""
    return Motor(np.r_[a0, a, 0.0, 0.0, 0.0, 0.0])


def dual(x: float, y: float) -> Motor:
    """Dual number ``x + I_m y``."""
    return Motor(np.r_[x, np.zeros(6), y])


def line(n: np.ndarray, m: np.ndarray) -> Motor:
    """Line bivector ``n + I_m m`` as an even element."""
    return Motor.from_bivector(np.r_[n, m])


def parts(M: Motor) -> tuple[Motor, Motor]:
    """``M = R_s + I_m R'_s`` (eq. 19) -> (R_s, R'_s), both G3+ elements."""
    c = M.coeffs
    return rot(c[0], c[1:4]), rot(c[7], c[4:7])


def close(A: Motor, B: Motor, atol: float = 1e-12) -> None:
    np.testing.assert_allclose(A.coeffs, B.coeffs, atol=atol)


def screw_parts(n: np.ndarray, tc: np.ndarray, theta: float, d: float):
    """The paper's R = cos + sin n (eq. 8), R_s = T_c R ~T_c (9), T_s along n (11)."""
    R = rot(np.cos(theta / 2), np.sin(theta / 2) * n)
    Tc = Motor.translator(tc)
    Rs = Tc * R * Tc.reverse()
    Ts = Motor.translator(d * n)
    return R, Rs, Ts


# -- sec. 2.1 ----------------------------------------------------------------------------


@PROPS
@given(unit3, angles)
def test_eq1_as_printed_rotates_about_a_mirrored_axis(n: np.ndarray, theta: float) -> None:
    q = np.r_[np.cos(theta / 2), np.sin(theta / 2) * n]  # Hamilton, about n by theta
    r0, r1, r2, r3 = q
    ours = rot(r0, -np.array([r1, r2, r3]))  # i, j, k -> -e23, -e31, -e12
    printed = rot(r0, np.array([r1, -r2, r3]))  # eq. (1) as printed
    expect = Rotation.from_rotvec(theta * n).as_matrix()
    np.testing.assert_allclose(ours.to_matrix()[:3, :3], expect, atol=1e-14)
    mirrored = Rotation.from_rotvec(theta * n * [-1, 1, -1]).as_matrix()
    np.testing.assert_allclose(printed.to_matrix()[:3, :3], mirrored, atol=1e-14)


@PROPS
@given(unit3, angles)
def test_eq2_to_6_rotor_reverse_norm_inverse(n: np.ndarray, theta: float) -> None:
    R = rot(np.cos(theta / 2), np.sin(theta / 2) * n)  # eq. (6)
    close(R.reverse(), rot(np.cos(theta / 2), -np.sin(theta / 2) * n), atol=0)  # eq. (2)
    close(R * R.reverse(), Motor.identity(), atol=1e-15)  # eq. (4)
    close(R.inverse(), R.reverse(), atol=1e-15)  # eq. (3)
    close(Motor.exp(np.r_[theta / 2 * n, 0, 0, 0]), R, atol=1e-15)  # eq. (6): e^{theta/2 n}


@PROPS
@given(unit3, unit3)
def test_eq5_rotor_of_two_vectors(m: np.ndarray, n: np.ndarray) -> None:
    """R = m n = m . n + m ^ n (with m ^ n = S{m x n}) is a unit rotor; R n ~R = m n m is
    n reflected in m, 2 (m . n) m - n: the rotation by twice the angle from n to m."""
    R = rot(float(m @ n), np.cross(m, n))  # eq. (5)
    close(R * R.reverse(), Motor.identity(), atol=1e-14)  # eq. (4): ||m n|| = 1
    np.testing.assert_allclose(R.apply(n), 2.0 * (m @ n) * m - n, atol=1e-14)
    np.testing.assert_allclose(R.apply(np.cross(m, n)), np.cross(m, n), atol=1e-14)  # the axis


# -- sec. 2.3 ----------------------------------------------------------------------------


@PROPS
@given(unit3, vec3, angles)
def test_eq9_translated_rotor(n: np.ndarray, tc: np.ndarray, theta: float) -> None:
    _, Rs, _ = screw_parts(n, tc, theta, 0.0)
    a = np.sin(theta / 2) * n
    # R_s = a0 + a + I_m (a x t_c), the cross product taken in S coordinates
    expect = Motor(np.r_[np.cos(theta / 2), a, np.cross(a, tc), 0.0])
    close(Rs, expect, atol=1e-14)


@PROPS
@given(unit3, vec3, angles)
def test_eq10_rotor_about_a_line(n: np.ndarray, tc: np.ndarray, theta: float) -> None:
    _, Rs, _ = screw_parts(n, tc, theta, 0.0)
    m = np.cross(n, tc)  # moment m = n x t_c
    l = line(n, m)
    close(l * l, Motor(-np.eye(8)[0]), atol=1e-13)  # a unit line squares to -1
    expect = Motor(dual(np.cos(theta / 2), 0.0).coeffs + np.sin(theta / 2) * l.coeffs)
    close(Rs, expect, atol=1e-14)


@PROPS
@given(unit3, vec3, angles, st.floats(-5, 5))
def test_eq11_14_17_screw_motor(n: np.ndarray, tc: np.ndarray, theta: float, d: float) -> None:
    _, Rs, Ts = screw_parts(n, tc, theta, d)
    M = Ts * Rs
    l = line(n, np.cross(n, tc))
    ac, as_ = np.cos(theta / 2), np.sin(theta / 2)
    # eq. (11) = eq. (14): (a_c - I a_s d/2) + (a_s + I a_c d/2) l
    rhs = Motor(dual(ac, -as_ * d / 2).coeffs + (dual(as_, ac * d / 2) * l).coeffs)
    close(M, rhs, atol=1e-13)
    # eq. (17): M = exp(l theta/2 + I_m t_S/2) = R_s T_s (T_s and R_s commute)
    B = np.r_[theta / 2 * n, theta / 2 * np.cross(n, tc) + d / 2 * n]
    close(Motor.exp(B), M, atol=1e-13)
    close(Rs * Ts, M, atol=1e-13)


@PROPS
@given(unit3, vec3, angles, st.floats(-5, 5))
def test_eq22_23_translations(n: np.ndarray, tc: np.ndarray, theta: float, d: float) -> None:
    R, Rs, Ts = screw_parts(n, tc, theta, d)
    M = Rs * Ts  # eq. (17)
    Rm = R.to_matrix()[:3, :3]
    # eq. (23): t = t_c - R t_c ~R + t_S (rotation part of the sandwich)
    t = tc - Rm @ tc + d * n
    np.testing.assert_allclose(M.translation(), t, atol=1e-12)
    # eq. (22) with R_s, R'_s the real and dual parts of M (eq. 19): 2 ~R_s R'_s is the
    # body-frame translation R^T t; it is the slide t_S = d n only for an axis through 0
    A, Ad = parts(M)
    np.testing.assert_allclose(
        (A.reverse() * Ad).coeffs * 2, np.r_[0, Rm.T @ t, 0, 0, 0, 0], atol=1e-12
    )
    np.testing.assert_allclose(M.translation_body(), Rm.T @ t, atol=1e-12)
    M0 = Motor.rotor(-n, theta) * Ts  # R_s = R, t_c = 0
    A0, Ad0 = parts(M0)
    np.testing.assert_allclose(
        (A0.reverse() * Ad0).coeffs * 2, np.r_[0, d * n, 0, 0, 0, 0], atol=1e-13
    )


# -- sec. 2.4 ----------------------------------------------------------------------------


@PROPS
@given(motors)
def test_eq25_to_28_unit_constraints(M: Motor) -> None:
    A, Ad = parts(M)
    one, zero = Motor.identity(), Motor(np.zeros(8))
    close(M * M.reverse(), one, atol=1e-13)  # eq. (25), (26)
    close(A * A.reverse(), one, atol=1e-14)  # eq. (27)
    close(Motor((Ad * A.reverse()).coeffs + (A * Ad.reverse()).coeffs), zero, atol=1e-13)  # (28)


@PROPS
@given(motors, motors)
def test_eq29_composition(Ma: Motor, Mb: Motor) -> None:
    Aa, Ada = parts(Ma)
    Ab, Adb = parts(Mb)
    Ac, Adc = parts(Ma * Mb)
    close(Ac, Aa * Ab, atol=1e-13)
    close(Adc, Motor((Aa * Adb).coeffs + (Ada * Ab).coeffs), atol=1e-12)


@PROPS
@given(unit3, vec3, angles, st.floats(-5, 5))
def test_eq31_32_conjugations(n: np.ndarray, tc: np.ndarray, theta: float, d: float) -> None:
    _, Rs, Ts = screw_parts(n, tc, theta, d)
    M = Rs * Ts
    c = M.coeffs
    a0, a, b, b0 = c[0], c[1:4], c[4:7], c[7]
    np.testing.assert_array_equal(M.reverse().coeffs, np.r_[a0, -a, -b, b0])
    np.testing.assert_array_equal(M.dual_conjugate().coeffs, np.r_[a0, a, -b, -b0])
    np.testing.assert_array_equal(M.reverse_dual_conjugate().coeffs, np.r_[a0, -a, b, -b0])
    close(M.reverse(), Ts.reverse() * Rs.reverse(), atol=1e-13)
    close(M.dual_conjugate(), Ts.dual_conjugate() * Rs.dual_conjugate(), atol=1e-13)
    # eq. (31) prints T_s ~R_s; that holds for an axis through the origin only:
    close(M.reverse_dual_conjugate(), Ts * Rs.reverse_dual_conjugate(), atol=1e-13)
    four = [M, M.reverse(), M.dual_conjugate(), M.reverse_dual_conjugate()]
    C = np.array([m.coeffs for m in four])
    # eq. (32): the four parts from sums of the four conjugates
    np.testing.assert_allclose((C[0] + C[1] + C[2] + C[3]) / 4, np.r_[a0, 0 * c[1:]], atol=1e-15)
    np.testing.assert_allclose((C[0] + C[1] - C[2] - C[3]) / 4, np.r_[0 * c[:7], b0], atol=1e-15)
    np.testing.assert_allclose((C[0] - C[1] + C[2] - C[3]) / 4, np.r_[0, a, 0, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose((C[0] - C[1] - C[2] + C[3]) / 4, np.r_[0, 0, 0, 0, b, 0], atol=1e-15)


@PROPS
@given(unit3, vec3, st.floats(-3.1, 3.1), st.floats(-5, 5))
def test_eq33_log(n: np.ndarray, tc: np.ndarray, theta: float, d: float) -> None:
    _, Rs, Ts = screw_parts(n, tc, theta, d)
    # log(R_s T_s) = theta/2 l + I_m t_S/2 (half-angle form; exp(log M) = M)
    expect = np.r_[theta / 2 * n, theta / 2 * np.cross(n, tc) + d / 2 * n]
    np.testing.assert_allclose((Rs * Ts).log(), expect, atol=1e-12)


# -- sec. 2.5 ----------------------------------------------------------------------------


def rk4(M0: np.ndarray, f, t: float, steps: int) -> np.ndarray:
    h, y = t / steps, M0
    for _ in range(steps):
        k1 = f(y)
        k2 = f(y + h / 2 * k1)
        k3 = f(y + h / 2 * k2)
        k4 = f(y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return y


@pytest.mark.parametrize("seed", range(5))
def test_eq41_integrates_to_the_exponential(seed: int) -> None:
    rng = np.random.default_rng(seed)
    M0 = Motor.random(rng=rng)
    V = twist_to_bivector(rng.normal(size=3), rng.normal(size=3))  # body frame
    t = 1.3
    y = rk4(M0.coeffs, lambda c: motor_rate(Motor(c), V), t, 400)  # eq. (41)
    closed = M0 * Motor.exp(t * V / 2)
    np.testing.assert_allclose(y, closed.coeffs, atol=1e-10)
    # batched integration agrees with the single path
    Mb = Motor(np.tile(M0.coeffs, (3, 1)))
    yb = rk4(Mb.coeffs, lambda c: motor_rate(Motor(c), V), t, 400)
    np.testing.assert_allclose(yb, np.tile(y, (3, 1)), atol=1e-14)
    # the space-frame velocity V_S = M V ~M integrates from the left: M' = 1/2 V_S M
    VS = (M0 * Motor.from_bivector(V) * M0.reverse()).bivector()
    np.testing.assert_allclose((Motor.exp(t * VS / 2) * M0).coeffs, closed.coeffs, atol=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_eq39_41_velocities_have_the_physical_meaning(seed: int) -> None:
    rng = np.random.default_rng(seed)
    w, v, M0 = rng.normal(size=3), rng.normal(size=3), Motor.random(rng=rng)
    # a trajectory with body angular velocity w and body linear velocity v at t = 0
    M = lambda s: M0 * Motor.exp(s * twist_to_bivector(w, v) / 2)  # noqa: E731
    h = 1e-5
    Mdot = (M(h).coeffs - M(-h).coeffs) / (2 * h)
    wb, vb = bivector_to_twist(body_velocity(M0, Mdot))  # V = 2 ~M M' (eq. 41)
    np.testing.assert_allclose(wb, w, atol=1e-8)
    np.testing.assert_allclose(vb, v, atol=1e-8)
    np.testing.assert_allclose(motor_rate(M0, body_velocity(M0, Mdot)), Mdot, atol=1e-14)
    # the rigid map: R' = R [w]x, t' = R v
    T = lambda s: M(s).to_matrix()  # noqa: E731
    Tdot = (T(h) - T(-h)) / (2 * h)
    R = T(0)[:3, :3]
    W = R.T @ Tdot[:3, :3]
    np.testing.assert_allclose([W[2, 1], W[0, 2], W[1, 0]], w, atol=1e-8)
    np.testing.assert_allclose(Tdot[:3, 3], R @ v, atol=1e-8)
    # eq. (39): V_S = 2 M' ~M = (-omega_world, t' - omega_world x t)
    ws, vs = bivector_to_twist(space_velocity(M0, Mdot))
    t = M0.translation()
    np.testing.assert_allclose(ws, R @ w, atol=1e-8)
    np.testing.assert_allclose(vs, R @ v - np.cross(R @ w, t), atol=1e-8)


@pytest.mark.parametrize("seed", range(5))
def test_eq40_space_velocity_of_t_times_r(seed: int) -> None:
    rng = np.random.default_rng(seed)
    w, tdot = rng.normal(size=3), rng.normal(size=3)
    q0, t0 = Rotation.random(random_state=seed), rng.normal(size=3)
    h = 1e-5

    def M(s: float) -> Motor:  # M = T R with world angular velocity w, translation rate tdot
        q = (Rotation.from_rotvec(s * w) * q0).as_quat(scalar_first=True)
        return Motor.from_rotation_translation(q, t0 + s * tdot)

    Mdot = (M(h).coeffs - M(-h).coeffs) / (2 * h)
    VS = space_velocity(M(0.0), Mdot)
    Om = VS[:3]  # Omega_S = 2 R' ~R = -S^-1(omega)
    np.testing.assert_allclose(Om, -w, atol=1e-8)
    # eq. (40) with the last step's sign slip fixed: I_m (t' + (t Omega - Omega t)/2)
    np.testing.assert_allclose(VS[3:], tdot + np.cross(Om, t0), atol=1e-8)
    printed = tdot - np.cross(Om, t0)  # "+ Omega t/2 - t/2 Omega" as printed
    assert np.linalg.norm(printed - VS[3:]) > 1e-3 * np.linalg.norm(np.cross(Om, t0))


@pytest.mark.parametrize("seed", range(5))
def test_eq34_to_38_lines_move_with_the_commutator(seed: int) -> None:
    rng = np.random.default_rng(seed)
    V = rng.normal(size=6)
    M0 = Motor.random(rng=rng)
    l0 = rng.normal(size=6)
    M = lambda s: M0 * Motor.exp(s * V / 2)  # noqa: E731
    h = 1e-5
    ldot = (M(h).apply_lines(l0) - M(-h).apply_lines(l0)) / (2 * h)  # eq. (35)
    Mdot = (M(h).coeffs - M(-h).coeffs) / (2 * h)
    # eq. (37), (38): l' = V_S x l (commutator), V_S = 2 M' ~M (eq. 39)
    expect = commutator(space_velocity(M0, Mdot), M0.apply_lines(l0))
    np.testing.assert_allclose(ldot, expect, atol=1e-8)
