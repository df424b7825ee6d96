"""Each block of the paper's law (sec. 4) against a hand-computed case."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from mcopter_offboard.algebra import Motor
from mcopter_offboard.config import load_vehicle_file
from mcopter_offboard.config.gains import EstimatorGains
from mcopter_offboard.control.estimator import (
    estimator_step,
    initial_estimator,
    kronecker_features,
)
from mcopter_offboard.control.interface import Reference, VehicleState
from mcopter_offboard.control.motor_sta import MotorSTAController, _xi_hat
from mcopter_offboard.control.reference import (
    desired_attitude,
    limit_tilt,
    pose_motor,
    reference_motor,
    rotor_of,
    yaw_of,
)
from mcopter_offboard.control.sta import linear_pi, super_twisting
from mcopter_offboard.model import quat_to_matrix

ROOT = Path(__file__).resolve().parents[1]
VF = load_vehicle_file(ROOT / "configs" / "paper_quad.yaml")
VEHICLE = VF.vehicle
GAINS = VF.controller.motor_sta
G = VEHICLE.gravity_m_s2


def _state(p=(0.0, 0.0, 1.0), v=(0.0, 0.0, 0.0), q=(1.0, 0.0, 0.0, 0.0), w=(0.0, 0.0, 0.0)):
    return VehicleState(0.0, np.array(p), np.array(v), np.array(q), np.array(w))


def _ref(p=(0.0, 0.0, 1.0), v=(0.0, 0.0, 0.0), a=(0.0, 0.0, 0.0), yaw=0.0):
    return Reference(np.array(p), np.array(v), np.array(a), np.zeros(3), yaw)


# -- eq. (48): R_d from the thrust direction and the yaw -----------------------------------


def test_desired_attitude_level_is_pure_yaw():
    q = desired_attitude((0.0, 0.0, G), 0.7)
    np.testing.assert_allclose(q, (math.cos(0.35), 0.0, 0.0, math.sin(0.35)), atol=1e-15)
    assert yaw_of(q) == pytest.approx(0.7, abs=1e-15)


def test_desired_attitude_hand_case_pitch_45():
    # a = (g, 0, g) with yaw 0: pitch +45 deg about y, q = (cos 22.5, 0, sin 22.5, 0)
    q = desired_attitude((G, 0.0, G), 0.0)
    c, s = math.cos(math.pi / 8), math.sin(math.pi / 8)
    np.testing.assert_allclose(q, (c, 0.0, s, 0.0), atol=1e-15)


@pytest.mark.parametrize("seed", range(5))
def test_desired_attitude_solves_eq48_and_the_final_equation(seed):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=3) + np.array([0.0, 0.0, 2.0])
    psi = rng.uniform(-math.pi, math.pi)
    q = np.array(desired_attitude(a, psi))
    assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-14)  # second line of eq. (48)
    assert yaw_of(q) == pytest.approx(psi, abs=1e-12)  # first line of eq. (48)
    b3 = np.array(quat_to_matrix(q))[:, 2]  # R_d e3
    np.testing.assert_allclose(b3, a / np.linalg.norm(a), atol=1e-14)


def test_limit_tilt_hand_case():
    # 20 deg limit on a (10, 0, 10): horizontal shrinks to 10 tan 20 deg
    ax, ay, az = limit_tilt((10.0, 0.0, 10.0), math.radians(20.0), 1.0)
    assert (ax, ay, az) == pytest.approx((10.0 * math.tan(math.radians(20.0)), 0.0, 10.0))
    assert limit_tilt((0.1, 0.2, -5.0), 1.0, 2.0)[2] == 2.0  # never command downwards


def test_reference_motor_places_the_vehicle_at_t_r():
    q_d = desired_attitude((1.0, -2.0, 9.0), 0.4)
    M_r = reference_motor(q_d, (1.0, 2.0, 3.0))
    np.testing.assert_allclose(M_r.apply(np.zeros(3)), (1.0, 2.0, 3.0), atol=1e-15)
    np.testing.assert_allclose(M_r.rotation_quaternion(), q_d, atol=1e-15)


# -- tracking error M_e = M_r ~M, z1 = log M_e ----------------------------------------------


def test_rotation_part_of_log_me_is_log_rd_rs_reverse():
    """The law takes z1 from R_d ~R_s: the rotation part of log(M_r ~M) for any positions."""
    rng = np.random.default_rng(4)
    for _ in range(20):
        q, q_d = rng.normal(size=4), rng.normal(size=4)
        q, q_d = q / np.linalg.norm(q), q_d / np.linalg.norm(q_d)
        M_e = reference_motor(q_d, rng.normal(size=3)) * pose_motor(q, rng.normal(size=3)).reverse()
        np.testing.assert_allclose(
            M_e.log()[:3], (rotor_of(q_d) * rotor_of(q).reverse()).log()[:3], atol=1e-12
        )


def test_tracking_error_is_half_angle_of_the_rotation_error():
    # R_d = 0.2 rad about z, R = identity: S{log(R_d ~R)} = -0.1 e3 (algebra's sign)
    q_d = (math.cos(0.1), 0.0, 0.0, math.sin(0.1))
    M = pose_motor((1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    M_e = reference_motor(q_d, (1.0, 0.0, 1.0)) * M.reverse()
    np.testing.assert_allclose(M_e.log()[:3], (0.0, 0.0, -0.1), atol=1e-15)


# -- eq. (56): super-twisting ----------------------------------------------------------------


def test_super_twisting_hand_case():
    u, nu = super_twisting(
        (0.04, -0.01, 0.0), (0.1, 0.0, 0.0), (2.0, 2.0, 2.0), (5.0, 5.0, 5.0), 0.004, 10.0
    )
    assert u == pytest.approx((2.0 * 0.2 + 0.1, -2.0 * 0.1, 0.0))
    assert nu == pytest.approx((0.1 + 0.02, -0.02, 0.0))


def test_super_twisting_boundary_layer_and_limit():
    phi = (0.04, 0.04, 0.04)
    s = (0.01, 0.09, -1.0)
    u, nu = super_twisting(s, (0.0, 0.0, 0.0), (2.0,) * 3, (5.0,) * 3, 0.1, 0.3, phi)
    # inside the layer: 2 * 0.01 / sqrt(0.04); outside: 2 * sqrt(0.09); integral clipped
    assert u == pytest.approx((0.1, 0.6, -2.0))
    assert nu == pytest.approx((0.1 * 5.0 * 0.25, 0.3, -0.3))  # dt alpha s / phi


def test_linear_ablation_hand_case():
    u, nu = linear_pi((0.5, -1.0, 0.0), (0.1, 0.0, 0.0), (2.0,) * 3, (10.0,) * 3, 0.01, 5.0)
    assert u == pytest.approx((1.1, -2.0, 0.0))
    assert nu == pytest.approx((0.15, -0.1, 0.0))


# -- eqs. (49)-(52): adaptive estimator --------------------------------------------------------


def test_kronecker_features_hand_case():
    r = np.array([0.5, 0.5, -0.5, 0.5])
    dr = np.array([1.0, 0.0, 0.0, 0.0])
    phis, dots = kronecker_features(r, dr, 2)
    assert [len(p) for p in phis] == [1, 4, 16]
    np.testing.assert_array_equal(phis[1], r)
    np.testing.assert_allclose(phis[2][:4], 0.5 * r)  # r0 * r
    np.testing.assert_allclose(dots[2][:4], r + 0.5 * dr)  # d(r0 r) = r0' r + r0 r'
    np.testing.assert_allclose(dots[2][4:8], 0.5 * dr)  # d(r1 r) = r1 r'


def test_estimator_one_step_by_hand():
    gains = EstimatorGains(gamma1=10.0, gamma2=2.0, alpha1=3.0, alpha2=0.5, order=1)
    st = initial_estimator(1)
    R0 = rotor_of((1.0, 0.0, 0.0, 0.0))
    r = np.array([1.0, 0.0, 0.0, 0.0])
    w = np.array([0.0, 0.0, -0.4])  # S{Omega_S}: omega = +0.4 about z
    out, st = estimator_step(st, gains, R0, r, np.zeros(4), w, 0.01)
    np.testing.assert_array_equal(out.error, 0.0)  # R_hat starts at R_d
    # second step with R_d turned by 0.02 rad about z: g~ = S{log(R_d ~R_hat)} = -0.01 e3
    R1 = rotor_of((math.cos(0.01), 0.0, 0.0, math.sin(0.01)))
    out, st2 = estimator_step(st, gains, R1, r, np.zeros(4), w, 0.01)
    np.testing.assert_allclose(out.error, (0.0, 0.0, -0.01), atol=1e-12)
    err = np.array(out.error)
    # eq. (52): D_0 += dt gamma1 g~, D_1 += dt gamma1 g~ r^T, C_0 += dt gamma2 g~ w^T
    np.testing.assert_allclose(st2.D_l(0)[:, 0], 0.01 * 10.0 * err, atol=1e-15)
    np.testing.assert_allclose(st2.D_l(1), 0.01 * 10.0 * np.outer(err, r), atol=1e-15)
    np.testing.assert_allclose(st2.C_l(0), 0.01 * 2.0 * np.outer(err, w), atol=1e-15)
    # C_1 = dt gamma2 g~ (w (x) r)^T, 3 x 12
    c1 = 0.01 * 2.0 * np.outer(err, np.kron(w, r))
    np.testing.assert_allclose(st2.C_l(1), c1, atol=1e-15)
    # f_dot of eq. (51)-(52) at this step: gamma1 g~ (|phi_0|^2 + |phi_1|^2) = 2 gamma1 g~
    np.testing.assert_allclose(out.f_dot, 2.0 * 10.0 * err, atol=1e-15)
    # the estimates of this step come from the zero state: xi = B2 w + f = 0
    assert out.xi == (0.0, 0.0, 0.0)
    out3, _ = estimator_step(st2, gains, R1, r, np.zeros(4), w, 0.01)
    f, b2 = np.array(out3.f), np.array(out3.B2)
    np.testing.assert_allclose(f, st2.D_l(0)[:, 0] + st2.D_l(1) @ r, atol=1e-15)
    np.testing.assert_allclose(out3.xi, b2 @ w + f, atol=1e-15)
    assert np.abs(out3.xi).max() > 1e-4


def test_estimator_learns_a_constant_rate():
    gains = EstimatorGains(gamma1=25.0, gamma2=0.0, alpha1=10.0, alpha2=0.0, order=1)
    st = initial_estimator(1)
    dt, wz = 0.004, 0.5
    r = np.array([1.0, 0.0, 0.0, 0.0])
    for k in range(1500):
        R_d = rotor_of((math.cos(wz * k * dt / 2), 0.0, 0.0, math.sin(wz * k * dt / 2)))
        out, st = estimator_step(st, gains, R_d, r, np.zeros(4), np.zeros(3), dt)
    # S{R_d' ~R_d} = -wz / 2 on e12 (the rotor of +wz about z)
    np.testing.assert_allclose(out.f, (0.0, 0.0, -wz / 2), atol=1e-4)


def test_estimator_projection_bounds_b2():
    gains = EstimatorGains(gamma1=0.0, gamma2=1e6, alpha1=0.0, alpha2=0.0, b2_bound=0.2)
    st = initial_estimator(1)
    r = np.array([1.0, 0.0, 0.0, 0.0])
    R1 = rotor_of((math.cos(0.1), math.sin(0.1), 0.0, 0.0))
    for R in (rotor_of((1.0, 0.0, 0.0, 0.0)), R1, R1):
        out, st = estimator_step(st, gains, R, r, np.zeros(4), np.array([1.0, 2.0, 3.0]), 0.01)
    # |C|_F |Phi| = b2_bound with |Phi|^2 = 1 + |r|^2 = 2 (order 1, unit rotor)
    assert np.linalg.norm(st.C) * math.sqrt(2.0) == pytest.approx(0.2)
    assert np.linalg.norm(out.B2) <= 0.2 + 1e-12
    out, _ = estimator_step(st, gains, R1, r, np.zeros(4), np.array([1.0, 2.0, 3.0]), 0.01)
    assert np.linalg.norm(out.B2) <= 0.2 + 1e-12


# -- the pseudo-control Omega_sd and the torque ---------------------------------------------------


def _controller(**updates):
    gains = GAINS.model_copy(update=updates)
    return MotorSTAController(VEHICLE, gains, 250.0)


def test_omega_sd_without_estimator_is_2_k1_z1():
    ctrl = _controller(estimator=GAINS.estimator.model_copy(update={"enabled": False}))
    z1 = np.array([0.01, -0.02, 0.03])
    w_sd, w_sd_dot = ctrl._omega_sd(None, z1, (0.1, 0.2, 0.3), _xi_hat(None))
    k1 = np.array(GAINS.k1_rotation)
    np.testing.assert_allclose(w_sd, 2.0 * k1 * z1)
    np.testing.assert_allclose(w_sd_dot, -k1 * np.array([0.1, 0.2, 0.3]))


def test_omega_sd_with_b2_hand_case():
    from mcopter_offboard.control.estimator import EstimatorOutput

    ctrl = _controller()
    zero3 = (0.0, 0.0, 0.0)
    est = EstimatorOutput(
        f=(0.1, 0.0, 0.0),
        B2=((0.1, 0.0, 0.0), (0.0, 0.1, 0.0), (0.0, 0.0, 0.1)),
        f_dot=zero3,
        B2_dot=(zero3, zero3, zero3),
        error=zero3,
        xi=(0.1, 0.0, 0.0),  # B2 Omega + f at Omega = 0
    )
    z1 = np.array([0.0, 0.02, 0.0])
    w_sd, w_sd_dot = ctrl._omega_sd(est, z1, zero3, _xi_hat(est))
    k1 = np.array(GAINS.k1_rotation)
    # (B2 - I/2)^-1 = -2.5 I: Omega_sd = 2.5 (f + k1 z1)
    np.testing.assert_allclose(w_sd, 2.5 * (np.array(est.f) + k1 * z1))
    # B2' = 0, f' = 0, z1' = xi - Omega / 2 = f: Omega_sd' = 2.5 k1 f
    np.testing.assert_allclose(w_sd_dot, 2.5 * k1 * np.array(est.f))


def test_torque_cancels_the_drift_of_eq47():
    ctrl = _controller()
    w_b = (1.0, -2.0, 0.5)
    speeds = (600.0, 620.0, 640.0, 660.0)
    t = ctrl._torque((3.0, 0.0, -1.0), w_b, speeds)
    j = np.diag([21.6e-3, 21.6e-3, 43.2e-3])
    h = VEHICLE.rotor_inertia_kg_m2 * (600.0 - 620.0 + 640.0 - 660.0)
    expect = j @ [3.0, 0.0, -1.0] + np.cross(w_b, j @ w_b) + np.cross(w_b, [0.0, 0.0, h])
    np.testing.assert_allclose(t, expect, atol=1e-15)


# -- the whole step -------------------------------------------------------------------------------


def test_hover_step_by_hand():
    ctrl = MotorSTAController.from_config(VEHICLE, VF.controller)
    sp = ctrl.update(_state(), _ref())
    np.testing.assert_allclose(sp.rotor_speeds_rad_s, VEHICLE.omega_hover_rad_s, rtol=1e-12)
    assert sp.thrust_n == pytest.approx(VEHICLE.mass_kg * G, rel=1e-12)
    np.testing.assert_allclose(sp.torque_flu_nm, 0.0, atol=1e-12)
    np.testing.assert_allclose(sp.q_enu_flu_d, (1.0, 0.0, 0.0, 0.0), atol=1e-15)
    np.testing.assert_allclose(sp.w_flu_d, 0.0, atol=1e-15)
    assert not sp.saturated


def test_thrust_vector_is_m_u_f():
    """The final equation of sec. 4: thrust along R_d e3 equals m U_F (no saturation)."""
    ctrl = MotorSTAController.from_config(VEHICLE, VF.controller)
    sp = ctrl.update(_state(p=(0.01, -0.02, 0.98), v=(0.1, 0.0, -0.05)), _ref(a=(0.3, -0.2, 0.1)))
    d = ctrl.diagnostics()
    b3 = np.array(quat_to_matrix(sp.q_enu_flu_d))[:, 2]
    force = VEHICLE.mass_kg * np.array(d.u_f)
    np.testing.assert_allclose(d.thrust_request_n * b3, force, atol=1e-9)
    # translational block by hand at the first step (integral 0, no filter history):
    k1 = np.array(GAINS.k1_translation)
    e = np.array([-0.01, 0.02, 0.02])
    v = np.array([0.1, 0.0, -0.05])
    s = k1 * e - v
    np.testing.assert_allclose(d.z2[3:], s, atol=1e-15)
    phi = np.array(GAINS.boundary_layer_translation)
    k2 = np.array(GAINS.k2_translation)
    inside = k2 * s / np.sqrt(np.maximum(phi, 1e-300))
    sta = np.where(np.abs(s) < phi, inside, k2 * np.sqrt(np.abs(s)) * np.sign(s))
    u_f = np.array([0.3, -0.2, 0.1]) + k1 * (-v) + sta + (0.0, 0.0, G)
    np.testing.assert_allclose(d.u_f, u_f, atol=1e-12)


def test_setpoint_forms_agree():
    """Rotor speeds, thrust + torque and attitude are one law: the speeds give the wrench."""
    ctrl = MotorSTAController.from_config(VEHICLE, VF.controller)
    sp = ctrl.update(_state(q=(0.999, 0.02, -0.03, 0.01), w=(0.1, -0.1, 0.05)), _ref())
    from mcopter_offboard.control.allocation import wrench_matrix

    wrench = wrench_matrix(VEHICLE) @ (VEHICLE.thrust_coefficient * sp.rotor_speeds_rad_s**2)
    np.testing.assert_allclose(wrench[0], sp.thrust_n, rtol=1e-12)
    np.testing.assert_allclose(wrench[1:], sp.torque_flu_nm, atol=1e-12)
    assert np.linalg.norm(sp.q_enu_flu_d) == pytest.approx(1.0)


def test_reset_restores_the_initial_state():
    ctrl = MotorSTAController.from_config(VEHICLE, VF.controller)
    first = ctrl.update(_state(p=(0.1, 0.0, 1.0)), _ref())
    for _ in range(20):
        ctrl.update(_state(p=(0.1, 0.0, 1.0)), _ref())
    assert ctrl.state.nu_translation != (0.0, 0.0, 0.0)
    ctrl.reset()
    again = ctrl.update(_state(p=(0.1, 0.0, 1.0)), _ref())
    np.testing.assert_array_equal(first.rotor_speeds_rad_s, again.rotor_speeds_rad_s)


@pytest.mark.parametrize(
    "field, value",
    [
        ("p_enu", np.array([np.nan, 0.0, 1.0])),
        ("v_enu", np.array([0.0, np.inf, 0.0])),
        ("q_enu_flu", np.array([np.nan, 0.0, 0.0, 0.0])),
        ("w_flu", np.array([0.0, 0.0, -np.inf])),
    ],
)
def test_non_finite_state_raises(field, value):
    ctrl = MotorSTAController.from_config(VEHICLE, VF.controller)
    kw = {"p": (0, 0, 1), "v": (0, 0, 0), "q": (1, 0, 0, 0), "w": (0, 0, 0)}
    kw[{"p_enu": "p", "v_enu": "v", "q_enu_flu": "q", "w_flu": "w"}[field]] = value
    with pytest.raises(ValueError, match=rf"non-finite state\.{field}"):
        ctrl.update(_state(**kw), _ref())


def test_zero_quaternion_raises():
    ctrl = MotorSTAController.from_config(VEHICLE, VF.controller)
    with pytest.raises(ValueError, match="not a rotation"):
        ctrl.update(_state(q=(0.0, 0.0, 0.0, 0.0)), _ref())


def test_wild_finite_states_never_give_nan():
    ctrl = MotorSTAController.from_config(VEHICLE, VF.controller)
    rng = np.random.default_rng(7)
    for _ in range(300):
        q = rng.normal(size=4)
        st = _state(
            p=rng.normal(scale=50.0, size=3),
            v=rng.normal(scale=20.0, size=3),
            q=q / np.linalg.norm(q),
            w=rng.normal(scale=20.0, size=3),
        )
        sp = ctrl.update(st, _ref(a=rng.normal(scale=5.0, size=3), yaw=rng.uniform(-4, 4)))
        for arr in (sp.rotor_speeds_rad_s, sp.torque_flu_nm, sp.q_enu_flu_d, sp.w_flu_d):
            assert np.all(np.isfinite(arr))
        assert math.isfinite(sp.thrust_n)
        assert np.all(sp.rotor_speeds_rad_s >= 0.0)
        assert np.all(sp.rotor_speeds_rad_s <= VEHICLE.omega_max_rad_s)


def test_motor_rate_of_the_rotor_is_eq41():
    """R_s' = 1/2 Omega_S R_s used by the estimator features: check against finite differences."""
    q = np.array([0.9, 0.1, -0.3, 0.2])
    q /= np.linalg.norm(q)
    omega = np.array([0.3, -0.5, 0.8])  # world
    h = 1e-7
    ang = np.linalg.norm(omega) * h
    dq = np.concatenate([[math.cos(ang / 2)], math.sin(ang / 2) * omega / np.linalg.norm(omega)])
    from mcopter_offboard.frames import quat_multiply

    q2 = quat_multiply(dq, q)  # world-frame rate: left multiplication
    fd = (rotor_of(q2).coeffs[:4] - rotor_of(q).coeffs[:4]) / h
    half_w = Motor((0.0, *(-0.5 * omega), 0.0, 0.0, 0.0, 0.0))
    np.testing.assert_allclose((half_w * rotor_of(q)).coeffs[:4], fd, atol=1e-6)


def test_integrals_use_the_measured_step_clipped_to_four_periods() -> None:
    """The super-twisting integral grows by ``dt alpha sign(z2')`` with dt the measured stamp
    difference (a late or skipped sample is integrated over its real length), 1 / rate_hz
    on the first step, at most 4 periods after a gap, nothing on a repeated stamp."""
    law = MotorSTAController.from_config(VEHICLE, VF.controller)  # 250 Hz: 4 ms
    ref = Reference(np.zeros(3), np.zeros(3), np.zeros(3), 0.0, 0.0)
    alpha = np.array(GAINS.alpha_translation)

    def step(t_s: float) -> np.ndarray:
        """Vehicle 1 m/s off in each axis (|z2'| >> phi_T): the integral's increment."""
        before = np.array(law.state.nu_translation)
        law.update(VehicleState(t_s, np.zeros(3), np.array([1.0, -1.0, 1.0]),
                                np.array([1.0, 0.0, 0.0, 0.0]), np.zeros(3)), ref)  # fmt: skip
        return np.array(law.state.nu_translation) - before

    sign = np.array([-1.0, 1.0, -1.0])  # z2' = v_r + k1 z1 - v
    assert step(10.0) == pytest.approx(0.004 * alpha * sign, rel=1e-9)  # first: nominal
    assert step(10.010) == pytest.approx(0.010 * alpha * sign, rel=1e-9)  # 100 Hz stamps
    assert step(11.0) == pytest.approx(0.016 * alpha * sign, rel=1e-9)  # 0.99 s gap: 4 periods
    assert step(11.0) == pytest.approx(np.zeros(3), abs=1e-15)  # the same stamp again
    assert step(10.5) == pytest.approx(np.zeros(3), abs=1e-15)  # out of order: no step


def test_make_controller_takes_the_loop_rate() -> None:
    from mcopter_offboard.control.registry import make_controller

    assert make_controller("motor_sta", VF).dt == pytest.approx(1.0 / VF.controller.rate_hz)
    assert make_controller("motor_sta", VF, 100.0).dt == pytest.approx(0.01)
    assert VF.controller.rate_hz == 250.0  # the file's value is left alone


def test_position_filter_is_exact_on_exact_state_and_predicts_through_a_held_sample() -> None:
    """With p the integral of v the filter returns p (it once ran a step ahead: p_hat - p
    = dt v, 4 ms of along-track lead, 3 mm on the figure-eight); a held sample is not
    pulled back to, the estimate moves on with v; a new one is corrected by 1 - exp(-L age)."""
    law = MotorSTAController.from_config(VEHICLE, VF.controller)
    lp, dt = GAINS.position_filter_rad_s, law.dt
    assert lp > 0.0
    v = (0.7, -0.3, 0.2)
    p_hat = p_sample = None
    state = law.state
    for k in range(200):  # exact ramp p = v t: the trapezoid integrates it exactly
        t = k * dt
        p = (v[0] * t, v[1] * t, v[2] * t)
        p_hat, p_sample, age = law._filter_position(state, p, v, dt)
        assert p_hat == pytest.approx(p, abs=1e-12) and age == 0.0
        state = dataclasses.replace(state, p_hat=p_hat, v_prev=v, p_sample=p_sample,
                                    sample_age_s=age)  # fmt: skip
    held = p_sample
    for n in range(1, 8):  # the sample is held (a 30 Hz position at 250 Hz)
        p_hat, p_sample, age = law._filter_position(state, held, v, dt)
        assert p_hat == pytest.approx(np.add(held, np.multiply(v, n * dt)), abs=1e-12)
        assert age == pytest.approx(n * dt) and p_sample == held
        state = dataclasses.replace(state, p_hat=p_hat, v_prev=v, p_sample=p_sample,
                                    sample_age_s=age)  # fmt: skip
    off = tuple(np.add(held, np.multiply(v, 8 * dt)) + np.array([0.01, 0.0, 0.0]))
    p_hat, _, age = law._filter_position(state, off, v, dt)  # new sample, 1 cm off the prediction
    k = 1.0 - math.exp(-lp * 8 * dt)
    assert p_hat[0] - (off[0] - 0.01) == pytest.approx(k * 0.01, rel=1e-9) and age == 0.0
