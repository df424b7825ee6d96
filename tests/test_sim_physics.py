"""The plant's rigid body, rotors and motors against closed-form solutions (issue 3, item 7)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from mcopter_offboard.config import ScenarioConfig, VehicleConfig
from mcopter_sim import Plant, RigidBodyState, RotorSet
from mcopter_sim.state import rotation_matrix

ROOT = Path(__file__).resolve().parents[1]
G = 9.81


def state(p, v=(0, 0, 0), q=(1, 0, 0, 0), w=(0, 0, 0), omega=(0, 0, 0, 0)) -> RigidBodyState:
    return RigidBodyState(*(np.array(x, dtype=float) for x in (p, v, q, w, omega)))


def scenario(**fields) -> ScenarioConfig:
    base = {
        "name": "t",
        "duration_s": 1.0,
        "trajectory": {"kind": "hover", "position_m": [0, 0, 1]},
    }
    return ScenarioConfig.model_validate(base | fields)


def test_free_fall_matches_g_t2_over_2(quad):
    p = Plant(quad, initial=state((1.0, -2.0, 100.0)))
    p.advance(3.0, [0.0] * 4)
    s = p.state
    assert p.t_s == pytest.approx(3.0, abs=1e-12)
    np.testing.assert_allclose(s.p_enu, [1.0, -2.0, 100.0 - G * 9.0 / 2.0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(s.v_enu, [0.0, 0.0, -G * 3.0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(p.specific_force_flu(), 0.0, atol=1e-12)


def test_hover_holds_position_to_1e_9_over_10_s(quad):
    w_hover = math.sqrt(quad.mass_kg * G / (4 * quad.thrust_coefficient))
    assert w_hover == pytest.approx(quad.omega_hover_rad_s, rel=1e-15)
    p = Plant(quad, initial=RigidBodyState.hover(quad, (0.3, -0.2, 1.0), yaw_rad=0.7))
    p.advance(10.0, [w_hover] * 4)
    s = p.state
    np.testing.assert_allclose(s.p_enu, [0.3, -0.2, 1.0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(s.w_flu, 0.0, atol=1e-12)
    np.testing.assert_allclose(p.specific_force_flu(), [0, 0, G], atol=1e-9)


def _torque_free_errors(vehicle: VehicleConfig, rate_hz: float) -> tuple[float, float]:
    """Relative drift of world angular momentum and of kinetic energy over 10 s."""
    j = vehicle.inertia
    w0 = np.array([3.0, -2.0, 4.0])
    p = Plant(vehicle, initial=state((0, 0, 1000.0), w=w0), physics_rate_hz=rate_hz)
    p.advance(10.0, [0.0] * 4)
    s = p.state
    l0, e0 = j @ w0, 0.5 * w0 @ j @ w0
    l1 = rotation_matrix(s.q_enu_flu) @ j @ s.w_flu
    e1 = 0.5 * s.w_flu @ j @ s.w_flu
    return float(np.linalg.norm(l1 - l0) / np.linalg.norm(l0)), float(abs(e1 - e0) / e0)


def test_torque_free_motion_conserves_momentum_and_energy_to_rk4_accuracy(quad):
    """General (non-diagonal) inertia, |Omega| = 5.4 rad/s tumbling for 10 s, rotors off.

    RK4 bound: the local error per step is about (lambda h)^5 / 120 with lambda the fastest
    rate of the motion (<= 2 |Omega| = 10.8 rad/s here), so at h = 1 ms over 10^4 steps the
    relative drift is at most 10^4 (0.0108)^5 / 120 = 1.2e-8. The order itself is checked
    too: halving h divides the drift by 2^4 = 16.
    """
    inertia = ((0.02, 0.001, -0.002), (0.001, 0.03, 0.0015), (-0.002, 0.0015, 0.045))
    tumbler = quad.model_copy(update={"inertia_kg_m2": inertia})
    bound = 1e4 * (2 * math.sqrt(29.0) * 1e-3) ** 5 / 120
    dl_1k, de_1k = _torque_free_errors(tumbler, 1000.0)
    dl_500, de_500 = _torque_free_errors(tumbler, 500.0)
    assert dl_1k < bound and de_1k < bound
    assert 12.0 < dl_500 / dl_1k < 20.0
    assert 12.0 < de_500 / de_1k < 20.0


def test_constant_yaw_torque_gives_analytic_yaw_acceleration(quad):
    """Rotors 1, 3 (spin +1) slower, 2, 4 faster, same total thrust: tau_z = 2c(wb^2 - wa^2)."""
    wh = quad.omega_hover_rad_s
    wa, wb = wh * math.sqrt(0.9), wh * math.sqrt(1.1)
    tau_z = 2 * quad.drag_coefficient * (wb**2 - wa**2)
    alpha = tau_z / quad.inertia[2, 2]
    p = Plant(quad, initial=RigidBodyState.hover(quad, (0, 0, 1.0)))
    t = 2.0
    p.advance(t, [wa, wb, wa, wb])
    s = p.state
    np.testing.assert_allclose(s.w_flu, [0.0, 0.0, alpha * t], rtol=0, atol=1e-12)
    yaw = 2 * math.atan2(s.q_enu_flu[3], s.q_enu_flu[0])
    assert yaw == pytest.approx(alpha * t * t / 2, abs=1e-9)
    np.testing.assert_allclose(s.p_enu, [0, 0, 1.0], atol=1e-9)


def test_motor_step_with_lag_matches_first_order_response(quad):
    tau = 0.030
    laggy = quad.model_copy(update={"motor_time_constant_s": tau})
    w0 = laggy.omega_hover_rad_s
    w1 = w0 + 150.0
    p = Plant(laggy, initial=RigidBodyState.hover(laggy, (0, 0, 1.0)))
    for t_check in (0.010, 0.030, 0.100):
        p.advance(round(t_check - p.t_s, 9), [w1] * 4)
        expected = w1 + (w0 - w1) * math.exp(-p.t_s / tau)
        np.testing.assert_allclose(p.state.omega_rad_s, expected, rtol=0, atol=1e-6)
    # symmetric spin-up: no net reaction torque, no rotation
    np.testing.assert_allclose(p.state.w_flu, 0.0, atol=1e-12)


def test_ideal_motors_follow_the_command_and_limits(quad):
    p = Plant(quad, initial=RigidBodyState.hover(quad, (0, 0, 5.0)))
    p.step([100.0, 2000.0, -5.0, 700.0])
    np.testing.assert_array_equal(p.state.omega_rad_s, [100.0, quad.omega_max_rad_s, 0.0, 700.0])
    with pytest.raises(ValueError, match="finite"):
        p.step([float("nan"), 0, 0, 0])
    with pytest.raises(ValueError, match="4 finite"):
        p.step([1.0, 2.0])


def test_motor_reaction_conserves_total_yaw_momentum_without_drag(quad):
    """With c = 0 and lagged motors, body + rotor angular momentum about z is constant."""
    vehicle = quad.model_copy(update={"drag_coefficient": 0.0, "motor_time_constant_s": 0.03})
    wh = vehicle.omega_hover_rad_s
    p = Plant(vehicle, initial=RigidBodyState.hover(vehicle, (0, 0, 1.0)))
    jz, jr = vehicle.inertia[2, 2], vehicle.rotor_inertia_kg_m2
    spins = np.array([r.spin for r in vehicle.rotors])

    def h_total() -> float:
        s = p.state
        return jz * s.w_flu[2] + jr * float(spins @ s.omega_rad_s)

    h0 = h_total()
    p.advance(0.5, [wh + 80, wh - 80, wh + 80, wh - 80])
    assert abs(p.state.w_flu[2]) > 0.01  # the body did counter-rotate
    assert h_total() == pytest.approx(h0, abs=1e-12)


def test_parameter_event_changes_hover_thrust_by_exactly_30_percent(quad):
    sc = scenario(events=[{"t_s": 0.5, "mass_scale": 1.3, "inertia_scale": 1.3}])
    wh = quad.omega_hover_rad_s
    p = Plant(quad, sc, initial=RigidBodyState.hover(quad, (0, 0, 10.0)))
    p.advance(0.5, [wh] * 4)
    np.testing.assert_allclose(p.acceleration_enu(), 0.0, atol=1e-12)  # before: hovers
    assert p.vehicle.mass_kg == quad.mass_kg
    p.step([wh] * 4)  # the event takes effect at t = 0.5 s
    assert p.vehicle.mass_kg == pytest.approx(1.3 * quad.mass_kg, rel=1e-15)
    np.testing.assert_allclose(p.vehicle.inertia, 1.3 * quad.inertia, rtol=1e-15)
    assert p.acceleration_enu()[2] == pytest.approx(G * (1 / 1.3 - 1), rel=1e-12)
    # hover thrust b sum w^2 needed now is 1.3 times the nominal one
    w_new = wh * math.sqrt(1.3)
    p.step([w_new] * 4)
    np.testing.assert_allclose(p.acceleration_enu(), 0.0, atol=1e-12)
    thrust_ratio = 4 * quad.thrust_coefficient * w_new**2 / (quad.mass_kg * G)
    assert thrust_ratio == pytest.approx(1.3, rel=1e-14)


def test_aerodynamic_acceleration_profile_is_integrated_exactly(quad):
    """a_x = 0.5 sin(pi t / 2) + 0.5 [t >= 6]: x(t) = (t - (2/pi) sin(pi t/2))/pi + (t-6)^2/4."""
    sc = scenario(
        duration_s=8.0,
        disturbances={
            "acceleration_enu": {
                "sinusoids": [{"amplitude_m_s2": [0.5, 0, 0], "frequency_hz": 0.25}],
                "steps": [{"t_s": 6.0, "amplitude_m_s2": [0.5, 0, 0]}],
            }
        },
    )
    p = Plant(quad, sc, initial=RigidBodyState.hover(quad, (0, 0, 1.0)))
    wh = quad.omega_hover_rad_s
    for t in (2.0, 6.0, 8.0):
        p.advance(round(t - p.t_s, 9), [wh] * 4)
        x = (t - 2 / math.pi * math.sin(math.pi * t / 2)) / math.pi + max(t - 6, 0) ** 2 / 4
        vx = (1 - math.cos(math.pi * t / 2)) / math.pi + 0.5 * max(t - 6, 0)
        assert p.state.p_enu[0] == pytest.approx(x, abs=1e-9)
        assert p.state.v_enu[0] == pytest.approx(vx, abs=1e-9)


def test_rotor_layout_matches_the_papers_corrected_allocation_matrix(quad):
    """Paper sec. 5 rows (tau_x, tau_y, tau_z, thrust) per w^2, with row 2 corrected to
    [-db, 0, db, 0] (the paper prints [-db, 0, db, -db])."""
    b, c, d = quad.thrust_coefficient, quad.drag_coefficient, quad.arm_length_m
    paper = np.array([[0, -d * b, 0, d * b], [-d * b, 0, d * b, 0], [-c, c, -c, c], [b, b, b, b]])
    a = RotorSet.from_vehicle(quad).allocation_matrix()
    np.testing.assert_allclose(a[[3, 4, 5, 2]], paper, rtol=1e-15, atol=1e-20)


def test_gyroscopic_torque_is_paper_eq_45(quad):
    """T = -T_gyro, T_gyro = sum J_R (Omega x e3) (-1)^(i+1) w_i."""
    rotors = RotorSet.from_vehicle(quad)
    omega = np.array([600.0, 640.0, 610.0, 650.0])
    w = np.array([0.4, -0.3, 0.2])
    _, with_gyro = rotors.wrench_flu(omega, w)
    _, without = rotors.wrench_flu(omega)
    e3 = np.array([0.0, 0.0, 1.0])
    t_gyro = sum(
        quad.rotor_inertia_kg_m2 * np.cross(w, e3) * (-1) ** (i + 1) * omega[i - 1]
        for i in range(1, 5)
    )
    np.testing.assert_allclose(with_gyro - without, -t_gyro, rtol=1e-14, atol=1e-18)


def test_hexacopter_is_configuration_not_code(quad):
    """A flat hexacopter in x layout, alternating spins: hover and a pure yaw torque."""
    d = 0.5
    rotors = [
        {
            "position_m": [
                d * math.cos(math.radians(30 + 60 * k)),
                d * math.sin(math.radians(30 + 60 * k)),
                0.0,
            ],
            "spin": 1 if k % 2 == 0 else -1,
        }
        for k in range(6)
    ]
    data = quad.model_dump() | {"name": "hex", "rotors": rotors}
    hexa = VehicleConfig.model_validate(data)
    wh = hexa.omega_hover_rad_s
    assert wh == pytest.approx(math.sqrt(hexa.mass_kg * G / (6 * hexa.thrust_coefficient)))
    p = Plant(hexa, initial=RigidBodyState.hover(hexa, (0, 0, 2.0)))
    p.advance(1.0, [wh] * 6)
    np.testing.assert_allclose(p.state.p_enu, [0, 0, 2.0], atol=1e-9)
    force, torque = RotorSet.from_vehicle(hexa).wrench_flu(np.array([wh * 1.1, wh] * 3))
    assert torque[2] == pytest.approx(-3 * hexa.drag_coefficient * wh**2 * (1.21 - 1), rel=1e-12)
    np.testing.assert_allclose(torque[:2], 0.0, atol=1e-12)
    assert force[2] == pytest.approx(3 * hexa.thrust_coefficient * wh**2 * 2.21, rel=1e-12)
