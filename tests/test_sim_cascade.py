"""The simulated autopilot's control cascade stepped alone on the plant (no commander, no
MAVLink): the PX4 rate and attitude loops' step responses against their closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mcopter_offboard.config import ScenarioConfig, load_vehicle_file
from mcopter_sim.autopilot.allocation import ControlAllocator
from mcopter_sim.autopilot.cascade import IDLE, Cascade, Estimate
from mcopter_sim.autopilot.modes import SimPersonality
from mcopter_sim.autopilot.params import ParamStore, px4_specs
from mcopter_sim.autopilot.setpoints import AttitudeSetpoint
from mcopter_sim.autopilot.stage import CascadeStage
from mcopter_sim.plant import Plant


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle_file("configs/paper_quad.yaml").vehicle


def _airborne(vehicle) -> Plant:
    sc = ScenarioConfig.model_validate(
        {
            "name": "t",
            "duration_s": 5.0,
            "initial": {"position_m": [0.0, 0.0, 5.0]},
            "trajectory": {"kind": "hover", "position_m": [0.0, 0.0, 5.0]},
        }
    )
    return Plant(vehicle, sc)


def _stage(vehicle, plant: Plant) -> CascadeStage:
    return CascadeStage(vehicle, "px4", plant.dt_s, q_enu_flu=tuple(plant.state.q_enu_flu))


def _roll_rad(q) -> float:
    w, x, y, z = q
    return math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))


def test_roll_rate_step_reaches_63_percent_in_the_px4_rate_loops_time_constant(vehicle):
    """A 1 rad/s roll-rate step at hover. PX4's rate PID (MC_ROLLRATE_P 0.15, D 0.003 on
    the measured angular acceleration) on the paper quad (I_xx 0.0216 kg m^2, one unit of
    normalised torque = 15.361 N m) is first order with the D term as added inertia:
    tau = (I_xx + D u) / (P u) = 29.4 ms. Measured 28.0 ms (the integral speeds it a little)."""
    plant = _airborne(vehicle)
    stage = _stage(vehicle, plant)
    u = ControlAllocator.from_vehicle(vehicle).torque_per_unit_nm[0]
    ixx = vehicle.inertia_kg_m2[0][0]
    tau_s = (ixx + 0.003 * u) / (0.15 * u)
    assert tau_s == pytest.approx(0.0294, abs=5e-4)
    hover = stage.cascade.hover_thrust
    level = AttitudeSetpoint(None, w_flu_rad_s=(0.0, 0.0, 0.0), thrust_norm=hover)
    for _ in range(200):
        plant.step(stage(plant, level))
    step = AttitudeSetpoint(None, w_flu_rad_s=(1.0, 0.0, 0.0), thrust_norm=hover)
    w_x = []
    for _ in range(300):
        plant.step(stage(plant, step))
        w_x.append(plant.state.w_flu[0])
    w_x = np.array(w_x)
    t63 = (int(np.argmax(w_x >= 0.63)) + 1) * plant.dt_s
    assert 0.8 * tau_s <= t63 <= 1.2 * tau_s
    assert abs(w_x[-1] - 1.0) < 0.05  # settled on the step within 5 %
    assert w_x.max() < 1.1  # overshoot < 10 %


def test_attitude_step_follows_the_attitude_p_gain(vehicle):
    """A 10 deg roll attitude step: PX4's attitude P (MC_ROLL_P 6.5) over the much faster
    rate loop is first order with tau = 1 / 6.5 = 154 ms (measured 157 ms); it holds the
    attitude to 0.1 deg and the vertical thrust stays the hover thrust."""
    plant = _airborne(vehicle)
    stage = _stage(vehicle, plant)
    a = math.radians(10.0)
    q = (math.cos(a / 2), math.sin(a / 2), 0.0, 0.0)
    sp = AttitudeSetpoint(q, thrust_norm=stage.cascade.hover_thrust)
    rolls = []
    for _ in range(1000):
        plant.step(stage(plant, sp))
        rolls.append(_roll_rad(plant.state.q_enu_flu))
    rolls = np.array(rolls)
    t63 = (int(np.argmax(rolls >= 0.63 * a)) + 1) * plant.dt_s
    assert t63 == pytest.approx(1.0 / 6.5, rel=0.1)
    assert abs(math.degrees(rolls[-1] - a)) < 0.1
    assert stage.cascade.thrust_norm_sp == pytest.approx(stage.cascade.hover_thrust)


def test_idle_and_disarmed_targets(vehicle):
    """IDLE: every rotor at omega_min and the loops reset; None (disarmed): rotors stopped."""
    params = ParamStore(px4_specs(0.5))
    cascade = Cascade(vehicle, SimPersonality.PX4, params, 0.001, q_enu_flu=(1.0, 0.0, 0.0, 0.0))
    est = Estimate((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    cascade.rate_ctrl.integral = [0.1, 0.1, 0.1]
    for _ in range(2):  # the rate loop runs every 2nd physics step at 500 Hz
        omega = cascade.step(est, IDLE, landed=True)
    assert omega == [vehicle.omega_min_rad_s] * vehicle.n_rotors
    assert cascade.rate_ctrl.integral == [0.0, 0.0, 0.0]
    assert cascade.step(est, None, landed=True) == [0.0] * vehicle.n_rotors
