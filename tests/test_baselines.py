"""SE(3) and PX4-style cascade baselines: gains <-> poles, hand-computed steps, feedforward."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mcopter_offboard.config import load_vehicle_file
from mcopter_offboard.config.baseline_gains import (
    LAW_POLES,
    REALISTIC_PID_BANDWIDTH,
    REALISTIC_SE3_BANDWIDTH,
    default_pid_gains,
    default_se3_gains,
    integrator_pole,
    pid_gains_for_bandwidth,
    se3_gains_for_bandwidth,
)
from mcopter_offboard.config.trajectory import CircleTrajectory
from mcopter_offboard.control.allocation import Allocator
from mcopter_offboard.control.interface import Reference, VehicleState
from mcopter_offboard.control.pid import PIDController, attitude_error, limit_tilt
from mcopter_offboard.control.se3 import SE3Controller, desired_attitude, quaternion_from_matrix
from mcopter_offboard.model import quat_to_matrix
from mcopter_offboard.trajectory import make_trajectory

VEHICLE_FILE = load_vehicle_file("configs/paper_quad.yaml")
VEHICLE = VEHICLE_FILE.vehicle
M, G = VEHICLE.mass_kg, VEHICLE.gravity_m_s2
J = VEHICLE.inertia


def _state(t=0.0, p=(0.0, 0.0, 1.0), v=(0.0, 0.0, 0.0), q=(1.0, 0.0, 0.0, 0.0), w=(0, 0, 0)):
    return VehicleState(t, np.array(p, float), np.array(v, float), np.array(q, float),
                        np.array(w, float))  # fmt: skip


def _ref(p=(0.0, 0.0, 1.0), yaw=0.0):
    z = np.zeros(3)
    return Reference(np.array(p, float), z, z, z, yaw)


def _se3():
    return SE3Controller(VEHICLE, VEHICLE_FILE.controller.se3, Allocator(VEHICLE))


def _pid():
    return PIDController(VEHICLE, VEHICLE_FILE.controller.pid, Allocator(VEHICLE))


def _sorted(poles):
    poles = np.asarray(poles, dtype=complex)
    return poles[np.lexsort((poles.imag, poles.real))]


def test_yaml_gains_sit_on_the_laws_poles():
    se3, pid = VEHICLE_FILE.controller.se3, VEHICLE_FILE.controller.pid
    assert se3 == default_se3_gains()
    assert pid == default_pid_gains()
    axes = (("position_xy", "attitude_rp"), ("position_xy", "attitude_rp"))
    for axis, (pos, att) in enumerate((*axes, ("position_z", "attitude_yaw"))):
        want_pos, want_att = _sorted(LAW_POLES[pos]), _sorted(LAW_POLES[att])
        np.testing.assert_allclose(_sorted(se3.position_poles(axis)), want_pos, atol=1e-4)
        np.testing.assert_allclose(_sorted(se3.attitude_poles(axis)), want_att, atol=1e-4)
        np.testing.assert_allclose(_sorted(pid.attitude_poles(axis)), want_att, atol=1e-4)
        # the cascade keeps the two fastest poles and moves the integrator pole
        got = _sorted(pid.position_poles(axis))
        np.testing.assert_allclose(got[:2], _sorted(LAW_POLES[pos][1:]), atol=1e-4)
        integrator = integrator_pole(LAW_POLES[pos][1:], LAW_POLES[pos][0])
        assert got[2] == pytest.approx(integrator, abs=1e-4)
    assert integrator_pole(LAW_POLES["position_xy"][1:], -5.0) == pytest.approx(-2.2782, abs=1e-4)


def test_cascade_integrator_limit():
    """A real position gain needs lambda <= c / (b + 2 sqrt c) (or >= c / (b - 2 sqrt c))."""
    assert integrator_pole((-8.0, -8.0), -8.0) == pytest.approx(-2.0)  # w / 4
    assert integrator_pole((-8.0, -8.0), -1.0) == -1.0  # feasible: kept
    # real distinct pair (b = 31.3, c = 106.86): infeasible band ]2.06, 10.05[
    assert integrator_pole((-3.9, -27.4), -4.0) == pytest.approx(-2.0560, abs=1e-4)
    assert integrator_pole((-3.9, -27.4), -9.0) == pytest.approx(-10.0571, abs=1e-4)
    for w, a, y in (REALISTIC_PID_BANDWIDTH, (3.0, 12.0, 4.0)):
        gains = pid_gains_for_bandwidth(w, a, y)
        np.testing.assert_allclose(
            _sorted(gains.position_poles(0)), [-w, -w, -w / 4], atol=1e-3 * w
        )
    w, a, y = REALISTIC_SE3_BANDWIDTH
    gains = se3_gains_for_bandwidth(w, a, y)
    np.testing.assert_allclose(gains.position_poles(1), [-w] * 3, atol=1e-3 * w)
    np.testing.assert_allclose(gains.attitude_poles(2), [-y, -y], atol=1e-6)


def test_rotation_helpers_round_trip():
    rng = np.random.default_rng(3)
    for _ in range(50):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        q = q if q[0] >= 0 else -q
        r = np.array(quat_to_matrix(q))
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(quaternion_from_matrix(r), q, atol=1e-12)
    r_d, norm = desired_attitude(np.array([0.0, 0.0, 5.0]), math.pi / 2)
    np.testing.assert_allclose(r_d, [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)
    assert norm == 5.0


@pytest.mark.parametrize("make", [_se3, _pid], ids=["se3", "pid"])
def test_hover_on_reference_gives_weight_and_no_torque(make):
    ctrl = make()
    sp = ctrl.update(_state(), _ref())
    assert sp.thrust_n == pytest.approx(M * G, rel=1e-12)
    np.testing.assert_allclose(sp.torque_flu_nm, 0.0, atol=1e-12)
    np.testing.assert_allclose(sp.q_enu_flu_d, (1.0, 0.0, 0.0, 0.0), atol=1e-15)
    np.testing.assert_allclose(sp.w_flu_d, 0.0, atol=1e-15)
    np.testing.assert_allclose(sp.rotor_speeds_rad_s, [VEHICLE.omega_hover_rad_s] * 4, rtol=1e-12)
    assert sp.saturated is False


def test_se3_position_error_hand_computed():
    gains = VEHICLE_FILE.controller.se3
    ctrl = _se3()
    sp = ctrl.update(_state(p=(0.02, 0.0, 1.0)), _ref())
    assert not sp.saturated
    f = M * np.array([-gains.kx[0] * 0.02, 0.0, G])  # integral still 0 at the first step
    theta = math.atan2(f[0], f[2])  # pitch about +y tilting body z toward -x
    assert sp.thrust_n == pytest.approx(M * G, rel=1e-12)  # F_d . R e3 with R = I
    np.testing.assert_allclose(
        sp.q_enu_flu_d, (math.cos(theta / 2), 0.0, math.sin(theta / 2), 0.0), atol=1e-12
    )
    e_r_y = -math.sin(theta)  # vee(R_d^T - R_d) / 2
    expected = J @ np.array([0.0, -gains.kr[1] * e_r_y, 0.0])
    np.testing.assert_allclose(sp.torque_flu_nm, expected, rtol=1e-12, atol=1e-12)
    diag = ctrl.diagnostics()
    np.testing.assert_allclose(diag.e_p, (0.02, 0.0, 0.0))
    # the integral acts from the second step: ki * e_p * dt
    ctrl.update(_state(t=0.004, p=(0.02, 0.0, 1.0)), _ref())
    want = (gains.ki[0] * 0.02 * 0.004, 0.0, 0.0)
    np.testing.assert_allclose(ctrl.diagnostics().integral_m_s2, want)
    ctrl.reset()
    assert ctrl.diagnostics() is None


def test_pid_position_error_hand_computed():
    gains = VEHICLE_FILE.controller.pid
    ctrl = _pid()
    sp = ctrl.update(_state(p=(0.02, 0.0, 1.0)), _ref())
    assert not sp.saturated
    a_x = gains.velocity_p[0] * gains.position_p[0] * -0.02
    assert sp.thrust_n == pytest.approx(M * math.hypot(a_x, G), rel=1e-12)
    theta = math.atan2(a_x, G)
    np.testing.assert_allclose(
        sp.q_enu_flu_d, (math.cos(theta / 2), 0.0, math.sin(theta / 2), 0.0), atol=1e-12
    )
    w_sp_y = gains.attitude_p[1] * 2.0 * math.sin(theta / 2)
    np.testing.assert_allclose(ctrl.diagnostics().w_sp, (0.0, w_sp_y, 0.0), atol=1e-12)
    expected = J @ np.array([0.0, gains.rate_p[1] * w_sp_y, 0.0])
    np.testing.assert_allclose(sp.torque_flu_nm, expected, rtol=1e-12, atol=1e-12)


def test_pid_helpers():
    np.testing.assert_allclose(
        attitude_error(np.array([1.0, 0, 0, 0]), np.array([math.cos(0.1), 0, 0, math.sin(0.1)])),
        (0.0, 0.0, 2.0 * math.sin(0.1)),
        atol=1e-15,
    )
    # q and -q are the same attitude: the error takes the short way
    q_d = np.array([-math.cos(0.1), 0, 0, -math.sin(0.1)])
    np.testing.assert_allclose(
        attitude_error(np.array([1.0, 0, 0, 0]), q_d), (0.0, 0.0, 2.0 * math.sin(0.1)), atol=1e-15
    )
    limited = limit_tilt(np.array([10.0, 0.0, 10.0]), math.radians(30))
    assert math.degrees(math.atan2(limited[0], limited[2])) == pytest.approx(30.0)
    assert limited[2] == 10.0
    np.testing.assert_array_equal(limit_tilt(np.array([1.0, 0.0, 10.0]), 0.5), (1.0, 0.0, 10.0))


def test_se3_rate_feedforward_is_the_rate_of_the_desired_attitude():
    """On the reference (zero error) Omega_d must equal R_d^T dR_d/dt by finite differences."""
    cfg = CircleTrajectory(
        kind="circle", center_m=(0, 0, 1), radius_m=1.5, period_s=3.0, ramp_s=1.0
    )
    traj = make_trajectory(cfg)
    gains = VEHICLE_FILE.controller.se3.model_copy(update={"ki": (0.0, 0.0, 0.0)})
    ctrl = SE3Controller(VEHICLE, gains, Allocator(VEHICLE))
    h = 1e-5

    def yawing(t):
        ref = traj.reference(t)
        return Reference(ref.p_enu, ref.v_enu, ref.a_enu, ref.j_enu, 0.4 * t, 0.4)

    def r_d_at(t):
        ref = yawing(t)
        return np.array(desired_attitude(M * (ref.a_enu + G * np.array([0, 0, 1])), ref.yaw_rad)[0])

    for t in (0.5, 1.3, 2.2):
        ref = yawing(t)
        r_d = r_d_at(t)
        q_d = quaternion_from_matrix(r_d)
        sp = ctrl.update(_state(t=t, p=ref.p_enu, v=ref.v_enu, q=q_d), ref)
        w_hat = r_d.T @ (r_d_at(t + h) - r_d_at(t - h)) / (2 * h)
        w_fd = np.array([w_hat[2, 1], w_hat[0, 2], w_hat[1, 0]])
        assert np.abs(w_fd).max() > 0.3  # the case is not trivial
        np.testing.assert_allclose(sp.w_flu_d, w_fd, atol=1e-6)
        np.testing.assert_allclose(sp.q_enu_flu_d, q_d, atol=1e-12)


@pytest.mark.parametrize("make", [_se3, _pid], ids=["se3", "pid"])
def test_non_finite_state_is_refused(make):
    ctrl = make()
    with pytest.raises(ValueError, match="v_enu"):
        ctrl.update(_state(v=(0.0, math.nan, 0.0)), _ref())
    with pytest.raises(ValueError, match="q_enu_flu"):
        ctrl.update(_state(q=(math.inf, 0.0, 0.0, 0.0)), _ref())


def test_registry_builds_every_controller():
    from mcopter_offboard.control.registry import controller_names, make_controller

    names = controller_names()
    assert names[:5] == ("motor_sta", "motor_sta_no_estimator", "motor_sta_linear", "se3", "pid")
    for name in names:
        ctrl = make_controller(name, VEHICLE_FILE)
        assert ctrl.name == name
        sp = ctrl.update(_state(), _ref())  # on the reference at rest: exact hover, every law
        assert sp.thrust_n == pytest.approx(M * G, rel=1e-12), name
        np.testing.assert_allclose(sp.torque_flu_nm, 0.0, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(
            sp.rotor_speeds_rad_s, VEHICLE.omega_hover_rad_s, rtol=1e-12, err_msg=name
        )
    assert not make_controller("motor_sta_no_estimator", VEHICLE_FILE).gains.estimator.enabled
    assert make_controller("motor_sta_linear", VEHICLE_FILE).gains.twisting == "linear"
    with pytest.raises(KeyError, match="unknown controller 'lqr'"):
        make_controller("lqr", VEHICLE_FILE)
