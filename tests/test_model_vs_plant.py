"""The paper's motor-algebra model (eqs. 39-47) against the independent plant simulator.

Same random rotor inputs, same initial state: the two formulations (motor + space velocity
bivector here; position, velocity, quaternion and body rates with rotation matrices there)
must agree to integration tolerance over 2 s. This is the check that our reading of the
paper's signs (eq. 41 left multiplication, world-frame angular velocity in V_S, the moment
terms of eq. 47, c w^2 for the yaw torque) is the real rigid body.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mcopter_offboard.algebra import Motor
from mcopter_offboard.config import load_vehicle_file
from mcopter_offboard.frames import quat_multiply
from mcopter_offboard.model import (
    ModelParams,
    ModelState,
    gyro_torque,
    motor_derivative,
    predict,
    rotor_wrench,
    split,
)
from mcopter_sim.plant import Plant
from mcopter_sim.state import RigidBodyState

ROOT = Path(__file__).resolve().parents[1]
VEHICLE = load_vehicle_file(ROOT / "configs" / "paper_quad.yaml").vehicle
PARAMS = ModelParams.from_vehicle(VEHICLE)


def _even(bivector) -> Motor:
    """The even element 0 + B + 0 I_m of a 6-bivector."""
    return Motor([0.0, *bivector, 0.0])


def _state_of(plant: Plant) -> ModelState:
    s = plant.state
    return ModelState.from_rigid_body(s.p_enu, s.v_enu, s.q_enu_flu, s.w_flu)


def test_state_round_trip():
    rng = np.random.default_rng(1)
    p, v, w = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    s = ModelState.from_rigid_body(p, v, q, w)
    np.testing.assert_allclose(s.position, p, atol=1e-14)
    np.testing.assert_allclose(s.velocity, v, atol=1e-14)
    np.testing.assert_allclose(s.body_rates, w, atol=1e-14)
    qq = np.array(s.quaternion)
    assert abs(abs(qq @ q) - 1.0) < 1e-14


def test_space_velocity_is_2_mdot_mrev():
    """V_S of the state equals 2 M' ~M (eq. 39), M' by finite differences of the motion."""
    rng = np.random.default_rng(2)
    p, v, w = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    s = ModelState.from_rigid_body(p, v, q, w)
    h = 1e-7
    ang = np.linalg.norm(w) * h  # body rates: q(t + h) = q exp(w h / 2)
    dq = np.concatenate([[np.cos(ang / 2)], np.sin(ang / 2) * w / np.linalg.norm(w)])
    ahead = ModelState.from_rigid_body(p + v * h, v, quat_multiply(q, dq), w)
    behind = ModelState.from_rigid_body(
        p - v * h, v, quat_multiply(q, dq * [1.0, -1.0, -1.0, -1.0]), w
    )
    mdot = (ahead.M.coeffs - behind.M.coeffs) / (2 * h)
    V = 2.0 * (Motor(mdot) * s.M.reverse()).coeffs[1:7]
    np.testing.assert_allclose(V, s.V, atol=1e-7)
    # eq. (41) as we read it, M' = 1/2 V_S M; the paper's printed M V_S is the body velocity
    np.testing.assert_allclose(motor_derivative(s.M, s.V).coeffs, mdot, atol=1e-7)
    V_body = (s.M.reverse() * _even(s.V) * s.M).coeffs[1:7]
    right = (s.M * _even(V_body)).coeffs * 0.5
    np.testing.assert_allclose(right, mdot, atol=1e-7)
    wrong = (s.M * _even(s.V)).coeffs * 0.5
    assert np.abs(wrong - mdot).max() > 0.1


def test_hover_split_is_balanced():
    """At hover the rotor part U cancels gravity in F exactly (eq. 46)."""
    s = ModelState.from_rigid_body((1.0, -2.0, 3.0), (0, 0, 0), (1, 0, 0, 0), (0, 0, 0))
    sp = split(PARAMS, s, [VEHICLE.omega_hover_rad_s] * 4)
    np.testing.assert_allclose(sp.total, np.zeros(6), atol=1e-12)
    assert sp.F[5] == pytest.approx(-VEHICLE.gravity_m_s2)


def test_yaw_torque_is_c_w_squared():
    """T_prop z = c sum (-1)^i w_i^2 (eq. 45 with c acting on w^2, not on F_i)."""
    w = [600.0, 650.0, 610.0, 640.0]
    _, t = rotor_wrench(PARAMS, w)
    c = VEHICLE.drag_coefficient
    assert t[2] == pytest.approx(c * sum((-1) ** i * wi**2 for i, wi in enumerate(w, 1)))
    d, b = VEHICLE.arm_length_m, VEHICLE.thrust_coefficient
    assert t[0] == pytest.approx(d * b * (w[3] ** 2 - w[1] ** 2))
    assert t[1] == pytest.approx(d * b * (w[2] ** 2 - w[0] ** 2))
    g = gyro_torque(PARAMS, (0.3, -0.2, 0.0), w)
    jr = VEHICLE.rotor_inertia_kg_m2
    hz = jr * (w[0] - w[1] + w[2] - w[3])  # (-1)^(i+1) w_i
    np.testing.assert_allclose(g, np.cross([0.3, -0.2, 0.0], [0, 0, hz]), atol=1e-15)


@pytest.mark.parametrize("seed", [0, 1])
def test_model_matches_plant_over_2s(seed):
    rng = np.random.default_rng(seed)
    q0 = rng.normal(size=4) * [4.0, 1.0, 1.0, 1.0]
    q0 /= np.linalg.norm(q0)
    start = RigidBodyState(
        p_enu=np.array([0.3, -0.7, 20.0]),
        v_enu=rng.normal(scale=0.5, size=3),
        q_enu_flu=q0,
        w_flu=rng.normal(scale=0.5, size=3),
        omega_rad_s=np.full(4, VEHICLE.omega_hover_rad_s),
    )
    plant = Plant(VEHICLE, None, initial=start, physics_rate_hz=1000.0)
    model = _state_of(plant)
    dt = plant.dt_s
    hold = 20  # new random rotor speeds every 20 ms
    worst = np.zeros(4)
    for k in range(2000):
        if k % hold == 0:
            omega = VEHICLE.omega_hover_rad_s * (1.0 + rng.uniform(-0.04, 0.04, size=4))
        plant.step(omega)
        model = predict(PARAMS, model, omega, dt)
        s = plant.state
        err = [
            np.linalg.norm(np.array(model.position) - s.p_enu),
            np.linalg.norm(np.array(model.velocity) - s.v_enu),
            1.0 - abs(float(np.dot(model.quaternion, s.q_enu_flu))),
            np.linalg.norm(np.array(model.body_rates) - s.w_flu),
        ]
        worst = np.maximum(worst, err)
    # It did move: a few metres and a tumble, so the comparison is not trivial.
    assert np.linalg.norm(plant.state.p_enu - start.p_enu) > 0.5
    assert np.linalg.norm(plant.state.w_flu) > 0.5
    assert worst[0] < 1e-8, worst
    assert worst[1] < 1e-8, worst
    assert worst[2] < 1e-12, worst
    assert worst[3] < 1e-8, worst
