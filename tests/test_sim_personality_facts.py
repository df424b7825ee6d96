"""Protocol facts the simulator and fly keep in two copies on purpose (so that each checks
the other), pinned here to the autopilot's published values (docs/mavlink_sim.md, "Facts
kept twice")."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pymavlink import mavutil

from mcopter_offboard.config import load_vehicle_file
from mcopter_offboard.offboard.output.actuators import px4_torque_per_unit
from mcopter_offboard.offboard.vehicle import autopilot as fly_modes
from mcopter_sim.autopilot import modes as sim_modes
from mcopter_sim.autopilot.allocation import ControlAllocator
from mcopter_sim.autopilot.firmware import inverse_thrust_curve


@pytest.mark.parametrize(("path", "layout"), [
    ("configs/paper_quad.yaml", "plus"),
    ("configs/arducopter_sitl_quad.yaml", "plus"),
    ("configs/px4_sih_quadx.yaml", "x"),
])  # fmt: skip
def test_px4_torque_normalisation_both_copies_against_px4s_closed_form(path, layout):
    """ControlAllocationPseudoInverse::updateControlAllocationMatrixScale (PX4
    src/modules/control_allocator/ControlAllocation/ControlAllocationPseudoInverse.cpp):
    roll/pitch scale sqrt(|col|^2 / (nonzero / 2)), yaw the column's maximum. For a "+"
    quad of arm d one unit is sqrt(2) d F_max (paper quad: 15.3613 N m), for an X quad of
    offsets a 2 sqrt(2) a F_max (SIH: 2.8284 N m); yaw n (c / b) F_max."""
    vehicle = load_vehicle_file(path).vehicle
    f_max = vehicle.thrust_coefficient * vehicle.omega_max_rad_s**2
    kappa = vehicle.drag_coefficient / vehicle.thrust_coefficient
    if layout == "plus":
        d = float(np.linalg.norm(vehicle.rotors[0].position_m))
        roll = math.sqrt(2.0) * d * f_max
    else:
        a = abs(vehicle.rotors[0].position_m[0])
        roll = 2.0 * math.sqrt(2.0) * a * f_max
    closed = np.array([roll, roll, 4 * kappa * f_max])
    np.testing.assert_allclose(
        ControlAllocator.from_vehicle(vehicle).torque_per_unit_nm, closed, rtol=1e-9
    )
    np.testing.assert_allclose(px4_torque_per_unit(vehicle), closed, rtol=1e-9)
    if path.endswith("paper_quad.yaml"):
        assert closed[0] == pytest.approx(15.3613, abs=1e-4)
        assert closed[2] == pytest.approx(0.36936, abs=1e-5)


def test_mode_numbers_of_both_copies_are_pymavlinks():
    """PX4 custom_mode main << 16 | sub << 24 (px4_custom_mode.h) and ArduCopter's mode
    numbers (ArduCopter/mode.h), as pymavlink publishes them (mavutil.px4_map,
    mavutil.mode_mapping_acm): the simulator's table and fly's."""
    px4 = {name: (main, sub) for name, (_, main, sub) in mavutil.px4_map.items()}
    expect = {
        "POSCTL": px4["POSCTL"],
        "AUTO.TAKEOFF": px4["TAKEOFF"],
        "AUTO.LOITER": px4["LOITER"],
        "AUTO.RTL": px4["RTL"],
        "AUTO.LAND": px4["LAND"],
        "OFFBOARD": px4["OFFBOARD"],
    }
    sim = {
        m.name: ((m.custom_mode >> 16) & 0xFF, m.custom_mode >> 24)
        for m in sim_modes.PX4_MODES.values()
    }
    assert sim == expect
    assert fly_modes.PX4_MAIN_MODES[px4["OFFBOARD"][0]] == "OFFBOARD"
    assert fly_modes.PX4_MAIN_MODES[px4["POSCTL"][0]] == "POSCTL"
    for name, (main, sub) in expect.items():
        if name.startswith("AUTO."):
            assert fly_modes.PX4_AUTO_SUB_MODES[sub] == name[5:]
            assert main == mavutil.PX4_CUSTOM_MAIN_MODE_AUTO
    acm = mavutil.mode_mapping_acm
    for number, mode in sim_modes.ARDUPILOT_MODES.items():
        assert acm[number] == mode.name
    for number, name in fly_modes.ARDUPILOT_COPTER_MODES.items():
        assert acm[number] == name
    assert acm[fly_modes.ARDUPILOT_GUIDED_NOGPS] == "GUIDED_NOGPS"


def test_thr_mdl_fac_inversion_is_px4s_formula():
    """FunctionMotors::updateValues (PX4 src/lib/mixer_module/functions/FunctionMotors.hpp):
    out = (-(1 - f) + sqrt((1 - f)^2 + 4 f t)) / (2 f), so that (1 - f) out + f out^2 = t;
    ArduPilot's AP_Motors_Thrust_Linearization::apply_thrust_curve_and_volt_scaling is the
    same with f = MOT_THST_EXPO (0.65: t = 0.39 -> 0.5508, the SITL's hover command 0.551)."""
    for f in (0.0, 0.3, 0.65, 1.0):
        for t in np.linspace(0.0, 1.0, 11):
            out = inverse_thrust_curve(float(t), f)
            assert (1.0 - f) * out + f * out * out == pytest.approx(t, abs=1e-12)
    assert inverse_thrust_curve(0.39, 0.65) == pytest.approx(0.5508, abs=1e-4)
