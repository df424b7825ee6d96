"""MAVSDK (the ``mavsdk`` 4.x package: C++ MAVSDK through ctypes) against the simulator over
UDP on 127.0.0.1: discovery, position / attitude telemetry, health, arm, offboard."""

from __future__ import annotations

import math
import os
import time

import pytest
from mavclient import free_udp_port
from mavsdk import ComponentType, Configuration, Mavsdk
from mavsdk.plugins.action import Action
from mavsdk.plugins.offboard import Attitude, Offboard
from mavsdk.plugins.telemetry import FlightMode, Telemetry

from mcopter_offboard.config import load_vehicle_file
from mcopter_sim.mavlink import SimServer, VehicleCore

os.environ["MAVLINK20"] = "1"


def wait_for(predicate, timeout_s: float):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    return predicate()


def test_mavsdk_discovers_reads_telemetry_arms_and_flies_offboard():
    vehicle = load_vehicle_file("configs/paper_quad.yaml").vehicle
    core = VehicleCore(vehicle)
    port = free_udp_port()
    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    server = SimServer(core, f"udpout:127.0.0.1:{port}")
    try:
        assert int(sdk.add_any_connection(f"udpin://127.0.0.1:{port}")) == 0  # SUCCESS
        server.start()
        system = sdk.first_autopilot(10.0)
        assert system is not None and system.is_connected()
        assert system.get_system_id() == 1 and 1 in system.component_ids()
        telemetry, action, offboard = Telemetry(system), Action(system), Offboard(system)
        # position: the home of PX4 SITL, on the ground; attitude: level, nose east
        assert wait_for(lambda: math.isfinite(telemetry.position().latitude_deg), 5.0)
        pos = telemetry.position()
        assert pos.latitude_deg == pytest.approx(47.397742, abs=1e-7)
        assert pos.longitude_deg == pytest.approx(8.545594, abs=1e-7)
        assert pos.absolute_altitude_m == pytest.approx(488.0, abs=0.01)
        assert pos.relative_altitude_m == pytest.approx(0.0, abs=0.01)
        # each stream arrives on its own: wait for the first quaternion too (NaN until then)
        assert wait_for(lambda: math.isfinite(telemetry.attitude_quaternion().w), 5.0)
        q = telemetry.attitude_quaternion()
        c = math.cos(math.pi / 4)
        assert (q.w, q.x, q.y, q.z) == pytest.approx((c, 0.0, 0.0, c), abs=1e-6)

        def healthy() -> bool:  # the flags come from several messages: wait for them all
            h = telemetry.health()
            return (
                h.is_armable
                and h.is_local_position_ok
                and h.is_global_position_ok
                and (h.is_home_position_ok and h.is_gyrometer_calibration_ok)
            )

        assert wait_for(healthy, 5.0), telemetry.health()
        assert telemetry.flight_mode() == FlightMode.POSCTL and not telemetry.armed()
        action.arm()  # raises ActionError unless the vehicle accepts
        assert wait_for(telemetry.armed, 3.0)
        offboard.set_attitude(Attitude(0.0, 0.0, 90.0, 0.6))  # yaw 90 deg NED = east
        offboard.start()  # raises OffboardError on COMMAND_DENIED
        assert wait_for(lambda: telemetry.flight_mode() == FlightMode.OFFBOARD, 3.0)
        assert offboard.is_active()
        climbed = wait_for(lambda: telemetry.position().relative_altitude_m > 0.5, 5.0)
        assert climbed, telemetry.position()
        assert core.autopilot.mode.name == "OFFBOARD" and core.counters.internal == 0
        offboard.stop()  # MAVSDK switches to Hold
        assert wait_for(lambda: telemetry.flight_mode() == FlightMode.HOLD, 3.0)
        assert core.counters.bad_frames == 0 and core.counters.wrong_target == 0
    finally:
        server.stop()
        sdk.destroy()
    assert server.error is None
