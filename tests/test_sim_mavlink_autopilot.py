"""The simulated autopilot's pieces, with numbers: thrust model, PX4 allocation and its
normalisation, the attitude / rate / position cascade, mode encodings, parameters."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

from mcopter_offboard.config import VehicleConfig, load_vehicle_file
from mcopter_sim.autopilot import quat
from mcopter_sim.autopilot.allocation import ControlAllocator
from mcopter_sim.autopilot.attitude_control import AttitudeGains, rate_setpoint
from mcopter_sim.autopilot.autopilot import Autopilot, Estimate
from mcopter_sim.autopilot.modes import (
    PX4_HOLD,
    PX4_LAND,
    PX4_OFFBOARD,
    PX4_POSCTL,
    SimPersonality,
    ardupilot_mode,
    px4_custom_mode,
    px4_mode,
)
from mcopter_sim.autopilot.params import ParamStore, ardupilot_specs, px4_specs
from mcopter_sim.autopilot.position_control import PositionTarget
from mcopter_sim.mavlink.params_proto import decode_value, encode_value
from mcopter_sim.plant import Plant


@pytest.fixture(scope="module")
def vehicle() -> VehicleConfig:
    return load_vehicle_file("configs/paper_quad.yaml").vehicle


def test_allocation_normalisation_of_the_paper_quad(vehicle):
    a = ControlAllocator.from_vehicle(vehicle)
    f_max = vehicle.thrust_coefficient * vehicle.omega_max_rad_s**2  # 24.138 N
    # "+" quad: u_roll = 1 moves the two side rotors by +-1/sqrt(2) of full thrust
    tau_rp = 2 * 0.45 * f_max / math.sqrt(2)
    tau_yaw = 4 * vehicle.drag_coefficient * vehicle.omega_max_rad_s**2
    np.testing.assert_allclose(a.torque_per_unit_nm, [tau_rp, tau_rp, tau_yaw], rtol=1e-12)
    assert a.torque_per_unit_nm[0] == pytest.approx(15.3613, abs=1e-4)
    assert a.torque_per_unit_nm[2] == pytest.approx(0.36936, abs=1e-5)
    assert a.max_thrust_n == pytest.approx(4 * f_max)


@pytest.mark.parametrize("layout", ["paper_plus", "hexa_x"])
def test_unsaturated_allocation_is_exact(vehicle, layout):
    if layout == "hexa_x":
        rotors = [
            {
                "position_m": [0.45 * math.cos(a), 0.45 * math.sin(a), 0.0],
                "spin": 1 if i % 2 == 0 else -1,
            }
            for i, a in enumerate(math.radians(30 + 60 * k) for k in range(6))
        ]
        vehicle = VehicleConfig.model_validate(
            {**vehicle.model_dump(), "rotors": rotors, "name": "hexa"}
        )
    a = ControlAllocator.from_vehicle(vehicle)
    torque_n = np.array([0.05, -0.03, 0.2])
    t, saturated = a.allocate(torque_n, 0.5)
    assert not saturated
    wrench = a.wrench(t)
    np.testing.assert_allclose(wrench[:3], torque_n * a.torque_per_unit_nm, atol=1e-9)
    assert wrench[5] == pytest.approx(0.5 * vehicle.max_thrust_n, rel=1e-12)
    omega = a.rotor_speeds(t)
    np.testing.assert_allclose(vehicle.thrust_coefficient * omega**2, t * a.effectiveness[5])


def test_desaturation_keeps_roll_and_gives_up_yaw_then_thrust(vehicle):
    a = ControlAllocator.from_vehicle(vehicle)
    # full thrust plus roll: thrust is reduced so the roll torque is produced exactly
    t, sat = a.allocate(np.array([0.5, 0.0, 0.0]), 0.95)
    w = a.wrench(t)
    assert sat and w[0] == pytest.approx(0.5 * a.torque_per_unit_nm[0], rel=1e-9)
    assert w[5] < 0.95 * a.max_thrust_n
    assert t.max() == pytest.approx(1.0)
    # a yaw demand beyond the rotors' range is reduced; roll and pitch stay zero
    t, sat = a.allocate(np.array([0.0, 0.0, 2.0]), 0.5)
    w = a.wrench(t)
    assert sat and abs(w[0]) < 1e-9 and abs(w[1]) < 1e-9
    assert 0 < w[2] < 2.0 * a.torque_per_unit_nm[2]
    assert t.min() >= 0.0 and t.max() <= 1.0


def test_attitude_p_law_matches_px4_numbers():
    g = AttitudeGains()
    level = (1.0, 0.0, 0.0, 0.0)
    roll = (math.cos(0.05), math.sin(0.05), 0.0, 0.0)  # 0.1 rad about body x
    w = rate_setpoint(level, roll, None, g)
    assert w[0] == pytest.approx(6.5 * 2 * math.sin(0.05), rel=1e-12)
    assert abs(w[1]) < 1e-12 and abs(w[2]) < 1e-12
    yaw = quat.from_yaw(0.1)
    w = rate_setpoint(level, yaw, None, g)
    # yaw error weighted by MC_YAW_WEIGHT, gain divided by it: 2.8 / 0.4 * 2 sin(0.4 * 0.05)
    assert w[2] == pytest.approx(2.8 / 0.4 * 2 * math.sin(0.02), rel=1e-12)
    w = rate_setpoint(level, level, 0.3, g)  # ENU yaw-rate feedforward, level: body z
    assert w == pytest.approx((0.0, 0.0, 0.3), abs=1e-15)
    big = (math.cos(1.0), math.sin(1.0), 0.0, 0.0)
    assert rate_setpoint(level, big, None, g)[0] == pytest.approx(math.radians(220.0))


def test_px4_and_ardupilot_mode_encodings():
    assert px4_custom_mode(6) == 393216 == PX4_OFFBOARD.custom_mode
    assert PX4_POSCTL.custom_mode == 196608
    assert PX4_HOLD.custom_mode == (4 << 16) | (3 << 24) == 50593792
    assert PX4_LAND.custom_mode == (4 << 16) | (6 << 24)
    assert px4_mode(6, 7) is PX4_OFFBOARD and px4_mode(4, 4) is None  # no missions
    assert ardupilot_mode(20).name == "GUIDED_NOGPS" and ardupilot_mode(20).custom_mode == 20
    assert ardupilot_mode(9).name == "LAND" and not ardupilot_mode(9).armable
    assert ardupilot_mode(3) is None


def test_param_store_validates_and_encodes_like_the_autopilots():
    store = ParamStore(px4_specs(0.5))
    assert store.get("COM_OF_LOSS_T") == 1.0 and store.get("COM_OBL_RC_ACT") == 0
    assert not store.set("COM_OBL_RC_ACT", 9) and not store.set("COM_OBL_RC_ACT", 1.5)
    assert not store.set("THR_MDL_FAC", math.nan) and not store.set("NO_SUCH", 1.0)
    assert store.set("COM_OBL_RC_ACT", 4) and store.get("COM_OBL_RC_ACT") == 4
    # PX4 sends an INT32's bytes in the float field; ArduPilot casts
    wire = encode_value(4, "i", SimPersonality.PX4)
    assert struct.unpack("<i", struct.pack("<f", wire))[0] == 4 and wire != 4.0
    assert decode_value(wire, "i", SimPersonality.PX4) == 4
    assert encode_value(8, "i", SimPersonality.ARDUPILOT) == 8.0
    ap = ParamStore(ardupilot_specs(0.5))
    assert ap.get("GUID_TIMEOUT") == 3.0 and ap.get("GUID_OPTIONS") == 0


def _fly(plant: Plant, ap: Autopilot, seconds: float, sp=None, every: int = 4) -> None:
    for i in range(round(seconds / plant.dt_s)):
        t = plant.t_s
        if sp is not None and i % every == 0:
            ap.submit(sp, t)
        s = plant.state
        est = Estimate(tuple(s.p_enu), tuple(s.v_enu), tuple(s.q_enu_flu), tuple(s.w_flu))
        plant.step(ap.step(t, est, plant.landed, plant.crashed))


def _autopilot(vehicle, plant) -> Autopilot:
    s = plant.state
    est = Estimate(tuple(s.p_enu), tuple(s.v_enu), tuple(s.q_enu_flu), tuple(s.w_flu))
    params = ParamStore(px4_specs(0.5))
    ap = Autopilot(vehicle, SimPersonality.PX4, params, plant.dt_s, initial=est)
    params.force("MPC_THR_HOVER", ap.true_hover_thrust())
    return ap


def test_offboard_position_setpoint_is_reached_with_px4_cascade(vehicle):
    plant = Plant(vehicle)
    ap = _autopilot(vehicle, plant)
    assert ap.hover_thrust == pytest.approx(vehicle.mass_kg * 9.81 / vehicle.max_thrust_n)
    target = PositionTarget(p_enu_m=(1.0, 2.0, 3.0), yaw_enu_rad=0.5)
    _fly(plant, ap, 0.1, target)
    assert ap.set_mode(PX4_OFFBOARD, plant.t_s).code == 0
    assert ap.arm(plant.t_s).code == 0
    _fly(plant, ap, 12.0, target)
    s = plant.state
    np.testing.assert_allclose(s.p_enu, [1.0, 2.0, 3.0], atol=0.03)
    assert quat.yaw_of(tuple(s.q_enu_flu)) == pytest.approx(0.5, abs=0.01)
    assert np.linalg.norm(s.v_enu) < 0.02
