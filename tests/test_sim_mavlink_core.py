"""The MAVLink vehicle core in-process (no sockets, simulated time only, deterministic):
commands and acks, streams and SET_MESSAGE_INTERVAL, parameters, frames of the
telemetry against known states, setpoint semantics, failsafe timing, robustness."""

from __future__ import annotations

import math
import os
import struct

import numpy as np
import pytest

os.environ["MAVLINK20"] = "1"

from mcopter_offboard.config import ScenarioConfig, load_vehicle_file
from mcopter_sim.mavlink import VehicleCore
from mcopter_sim.mavlink.dialect import mavlink as M

GCS = (255, 190)


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle_file("configs/paper_quad.yaml").vehicle


def scenario(**initial) -> ScenarioConfig:
    return ScenarioConfig.model_validate(
        {
            "name": "t",
            "duration_s": 10.0,
            "initial": initial,
            "trajectory": {"kind": "hover", "position_m": [0.0, 0.0, 1.0]},
        }
    )


class Link:
    """A client talking to a core through packed MAVLink 2 frames."""

    def __init__(self, core: VehicleCore, src=GCS) -> None:
        self.core = core
        self.tx = M.MAVLink(None, srcSystem=src[0], srcComponent=src[1])
        self.rx = M.MAVLink(None)
        self.inbox: list = []

    def send(self, msg) -> int:
        frame = bytes(msg.pack(self.tx))
        self.tx.seq = (self.tx.seq + 1) % 256  # as MAVLink.send: a sequence number per frame
        return self.core.receive(frame)

    def pump(self) -> list:
        for frame in self.core.take_output():
            assert frame[0] == 0xFD  # MAVLink 2 on every frame
            msg = self.rx.parse_char(frame)
            assert msg is not None and msg.get_type() != "BAD_DATA"
            self.inbox.append(msg)
        out, self.inbox = self.inbox, []
        return out

    def run(self, seconds: float, every=None, period_s: float = 0.004) -> list:
        """Advance; ``every()`` -> a message to send each ``period_s``; all messages out."""
        got = []
        steps = round(period_s / self.core.dt_s)
        for i in range(round(seconds / self.core.dt_s)):
            if every is not None and i % steps == 0:
                self.send(every())
            self.core.step()
            got += self.pump()
        return got

    def command(self, cmd: int, *params: float, target=(1, 1), use_int=False):
        p = [float(x) for x in params] + [0.0] * (7 - len(params))
        if use_int:
            msg = self.tx.command_int_encode(
                *target, 0, cmd, 0, 0, *p[:4], int(p[4]), int(p[5]), p[6]
            )
        else:
            msg = self.tx.command_long_encode(*target, cmd, 0, *p)
        self.send(msg)
        return self.pump()

    def ack(self, cmd: int, *params: float, **kw):
        acks = [m for m in self.command(cmd, *params, **kw) if m.get_type() == "COMMAND_ACK"]
        return acks

    def attitude(self, q=(1.0, 0.0, 0.0, 0.0), thrust=0.5, mask=7, rates=(0.0, 0.0, 0.0)):
        return self.tx.set_attitude_target_encode(0, 1, 1, mask, list(q), *rates, thrust)

    def param(self, name: str):
        self.send(self.tx.param_request_read_encode(1, 1, name.encode(), -1))
        return [m for m in self.pump() if m.get_type() == "PARAM_VALUE"]


def of(msgs, kind):
    return [m for m in msgs if m.get_type() == kind]


def hover_u(core) -> float:
    return core.autopilot.true_hover_thrust()


# -- heartbeat, commands --------------------------------------------------------------
def test_heartbeat_px4_and_ardupilot(vehicle):
    for personality, autopilot, mode in (("px4", 12, 196608), ("ardupilot", 3, 0)):
        link = Link(VehicleCore(vehicle, personality=personality))
        hb = of(link.run(3.0), "HEARTBEAT")
        assert len(hb) == 4  # t = 0, 1, 2, 3 s
        h = hb[-1]
        assert (h.type, h.autopilot, h.custom_mode) == (M.MAV_TYPE_QUADROTOR, autopilot, mode)
        assert h.base_mode & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        assert not h.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED
        assert h.system_status == M.MAV_STATE_STANDBY and h.mavlink_version == 3
        assert h.get_srcSystem() == 1 and h.get_srcComponent() == 1


def test_every_command_is_acked_to_its_sender(vehicle):
    link = Link(VehicleCore(vehicle), src=(42, 7))
    for cmd, params in (
        (M.MAV_CMD_SET_MESSAGE_INTERVAL, (M.MAVLINK_MSG_ID_ATTITUDE, 20000)),
        (M.MAV_CMD_GET_MESSAGE_INTERVAL, (M.MAVLINK_MSG_ID_ATTITUDE,)),
        (M.MAV_CMD_REQUEST_MESSAGE, (M.MAVLINK_MSG_ID_AUTOPILOT_VERSION,)),
        (M.MAV_CMD_COMPONENT_ARM_DISARM, (0,)),
        (M.MAV_CMD_DO_SET_MODE, (1, 4, 3)),
        (M.MAV_CMD_NAV_LAND, ()),
        (M.MAV_CMD_DO_REPOSITION, ()),
    ):
        for use_int in (False, True):
            acks = link.ack(cmd, *params, use_int=use_int)
            assert len(acks) == 1
            a = acks[0]
            assert (a.command, a.target_system, a.target_component) == (cmd, 42, 7)
    assert link.ack(M.MAV_CMD_DO_REPOSITION)[0].result == M.MAV_RESULT_UNSUPPORTED
    # PX4 NACKs a command for another system or component with FAILED
    for target in ((2, 1), (1, 5), (0, 1)):
        a = link.ack(M.MAV_CMD_COMPONENT_ARM_DISARM, 1, target=target)
        assert a[0].result == M.MAV_RESULT_FAILED
    assert link.core.counters.wrong_target == 3 and not link.core.autopilot.armed


def test_arm_nan_params_force_codes_and_prearm(vehicle):
    link = Link(VehicleCore(vehicle))
    nan = math.nan
    # MAVSDK's arm: params 2-7 NaN
    assert link.ack(400, 1, nan, nan, nan, nan, nan, nan)[0].result == M.MAV_RESULT_ACCEPTED
    assert link.core.autopilot.armed
    assert link.ack(400, 0, nan)[0].result == M.MAV_RESULT_ACCEPTED
    assert link.ack(400, nan)[0].result == M.MAV_RESULT_DENIED
    assert link.ack(400, 0.5)[0].result == M.MAV_RESULT_DENIED
    # OFFBOARD without a setpoint stream: refused, as is arming in AUTO.LAND
    assert link.ack(176, 1, 6, 0)[0].result == M.MAV_RESULT_TEMPORARILY_REJECTED
    assert link.ack(176, 1, 4, 6)[0].result == M.MAV_RESULT_ACCEPTED
    assert link.ack(400, 1)[0].result == M.MAV_RESULT_TEMPORARILY_REJECTED
    assert link.ack(400, 1, 21196)[0].result == M.MAV_RESULT_ACCEPTED  # forced
    link.ack(400, 0, 21196)
    # ArduPilot: force arm 2989, failures are FAILED
    ap = Link(VehicleCore(vehicle, personality="ardupilot"))
    assert ap.ack(176, 1, 9)[0].result == M.MAV_RESULT_ACCEPTED  # LAND
    assert ap.ack(400, 1)[0].result == M.MAV_RESULT_FAILED
    assert ap.ack(400, 1, 2989)[0].result == M.MAV_RESULT_ACCEPTED
    assert ap.ack(176, 1, 3)[0].result == M.MAV_RESULT_FAILED  # AUTO: not simulated


def test_disarm_refused_in_the_air(vehicle):
    link = Link(VehicleCore(vehicle, scenario(position_m=[0.0, 0.0, 5.0])))
    link.ack(400, 1, 21196)
    link.run(0.2)
    assert not link.core.plant.landed
    assert link.ack(400, 0)[0].result == M.MAV_RESULT_TEMPORARILY_REJECTED
    assert link.ack(400, 0, 21196)[0].result == M.MAV_RESULT_ACCEPTED


# -- streams ----------------------------------------------------------------------------
PX4_ONBOARD = {
    "ATTITUDE": 100,
    "ATTITUDE_QUATERNION": 50,
    "HIGHRES_IMU": 50,
    "LOCAL_POSITION_NED": 30,
    "ODOMETRY": 30,
    "GLOBAL_POSITION_INT": 50,
    "SYS_STATUS": 5,
    "EXTENDED_SYS_STATE": 5,
    "ATTITUDE_TARGET": 10,
    "SERVO_OUTPUT_RAW": 10,
    "TIMESYNC": 10,
    "SYSTEM_TIME": 1,
    "HEARTBEAT": 1,
}


def test_default_stream_rates_in_simulated_time(vehicle):
    link = Link(VehicleCore(vehicle))
    link.run(0.001)
    got = link.run(10.0)
    for name, rate in PX4_ONBOARD.items():
        assert len(of(got, name)) == pytest.approx(10 * rate, abs=1), name
    assert len(of(got, "HOME_POSITION")) == 5
    assert of(got, "ACTUATOR_OUTPUT_STATUS") == []


def test_set_message_interval_stop_restore_and_get(vehicle):
    link = Link(VehicleCore(vehicle))
    att = M.MAVLINK_MSG_ID_ATTITUDE
    assert link.ack(511, att, 2500)[0].result == M.MAV_RESULT_ACCEPTED  # 400 Hz
    assert len(of(link.run(2.0), "ATTITUDE")) == pytest.approx(800, abs=1)
    (mi,) = of(link.command(510, att), "MESSAGE_INTERVAL")
    assert (mi.message_id, mi.interval_us) == (att, 2500)
    link.ack(511, att, -1)
    assert of(link.run(1.0), "ATTITUDE") == []
    (mi,) = of(link.command(510, att), "MESSAGE_INTERVAL")
    assert mi.interval_us == -1
    link.ack(511, att, 0)
    assert len(of(link.run(2.0), "ATTITUDE")) == pytest.approx(200, abs=1)
    link.ack(511, M.MAVLINK_MSG_ID_ACTUATOR_OUTPUT_STATUS, 100000)
    assert len(of(link.run(1.0), "ACTUATOR_OUTPUT_STATUS")) == pytest.approx(10, abs=1)
    assert link.ack(511, M.MAVLINK_MSG_ID_HEARTBEAT, 100000)[0].result == M.MAV_RESULT_FAILED
    assert link.ack(511, 9999, 100000)[0].result == M.MAV_RESULT_FAILED
    assert link.ack(511, math.nan, 100000)[0].result == M.MAV_RESULT_DENIED
    assert link.ack(511, att, math.inf)[0].result == M.MAV_RESULT_DENIED


def test_request_message_autopilot_version_and_home(vehicle):
    for personality, bytewise in (("px4", True), ("ardupilot", False)):
        link = Link(VehicleCore(vehicle, personality=personality))
        out = link.command(512, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
        assert [m.get_type() for m in out] == ["AUTOPILOT_VERSION", "COMMAND_ACK"]
        v = out[0]
        assert v.capabilities & M.MAV_PROTOCOL_CAPABILITY_MAVLINK2
        assert bool(v.capabilities & M.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE) == bytewise
        assert bool(v.capabilities & M.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST) != bytewise
        assert v.flight_sw_version >> 24 == (1 if bytewise else 4)
    out = link.command(512, M.MAVLINK_MSG_ID_HOME_POSITION)
    home = of(out, "HOME_POSITION")[0]
    assert (home.latitude, home.longitude, home.altitude) == (473977420, 85455940, 488000)
    assert link.ack(512, 9999)[0].result == M.MAV_RESULT_DENIED
    assert link.ack(520)[0].result == M.MAV_RESULT_ACCEPTED  # REQUEST_AUTOPILOT_CAPABILITIES


def test_timesync_answered_like_px4(vehicle):
    link = Link(VehicleCore(vehicle))
    link.run(0.5)
    link.send(link.tx.timesync_encode(0, 123456789))
    (ts,) = of(link.pump(), "TIMESYNC")
    assert ts.ts1 == 123456789 and ts.tc1 == round(link.core.t_s * 1e9) == 500_000_000
    link.send(link.tx.timesync_encode(5, 7))  # a reply to the vehicle's own request
    assert of(link.pump(), "TIMESYNC") == []
    own = of(link.run(0.2), "TIMESYNC")
    assert len(own) == 2 and all(m.tc1 == 0 and m.ts1 > 0 for m in own)


# -- parameters -------------------------------------------------------------------------
def test_param_list_read_set_px4(vehicle):
    core = VehicleCore(vehicle)
    link = Link(core)
    link.send(link.tx.param_request_list_encode(1, 1))
    values = of(link.pump(), "PARAM_VALUE")
    assert len(values) == len(core.params) == values[0].param_count
    assert sorted(v.param_index for v in values) == list(range(len(values)))
    by = {v.param_id: v for v in values}
    for name in ("COM_OF_LOSS_T", "COM_OBL_RC_ACT", "THR_MDL_FAC", "MPC_THR_HOVER"):
        assert name in by
    assert by["COM_OF_LOSS_T"].param_value == 1.0
    assert by["COM_OF_LOSS_T"].param_type == M.MAV_PARAM_TYPE_REAL32
    assert by["COM_OBL_RC_ACT"].param_type == M.MAV_PARAM_TYPE_INT32
    rel = vehicle.mass_kg * vehicle.gravity_m_s2 / vehicle.max_thrust_n
    assert by["MPC_THR_HOVER"].param_value == pytest.approx(rel, abs=1e-6)
    # THR_MDL_FAC describes the motors, which PX4 linearises: the hover thrust stays put
    link.send(link.tx.param_set_encode(1, 1, b"THR_MDL_FAC", 0.5, M.MAV_PARAM_TYPE_REAL32))
    assert of(link.pump(), "PARAM_VALUE")[0].param_value == 0.5
    link.run(0.002)
    assert link.param("MPC_THR_HOVER")[0].param_value == pytest.approx(rel, abs=1e-6)
    # INT32 bytewise, out of range refused (value echoed unchanged)
    wire = struct.unpack("<f", struct.pack("<i", 4))[0]
    link.send(link.tx.param_set_encode(1, 1, b"COM_OBL_RC_ACT", wire, M.MAV_PARAM_TYPE_INT32))
    v = of(link.pump(), "PARAM_VALUE")[0]
    assert struct.unpack("<i", struct.pack("<f", v.param_value))[0] == 4
    before = core.counters.range
    link.send(link.tx.param_set_encode(1, 1, b"COM_OF_LOSS_T", -3.0, M.MAV_PARAM_TYPE_REAL32))
    assert of(link.pump(), "PARAM_VALUE")[0].param_value == 1.0
    assert core.counters.range == before + 1
    err = link.param("SIM_ERR_RANGE")[0]
    assert struct.unpack("<i", struct.pack("<f", err.param_value))[0] == core.counters.range
    assert link.param("NO_SUCH_PARAM") == []


def test_param_ardupilot_c_cast(vehicle):
    link = Link(VehicleCore(vehicle, personality="ardupilot"))
    assert link.param("GUID_TIMEOUT")[0].param_value == 3.0
    link.send(link.tx.param_set_encode(1, 1, b"GUID_OPTIONS", 8.0, M.MAV_PARAM_TYPE_INT32))
    v = of(link.pump(), "PARAM_VALUE")[0]
    assert (v.param_id, v.param_value) == ("GUID_OPTIONS", 8.0)
    assert link.param("MOT_THST_EXPO")[0].param_value == pytest.approx(0.65)


# -- frames ------------------------------------------------------------------------------
def test_telemetry_frames_against_a_known_state(vehicle):
    yaw_enu = math.radians(30.0)  # nose 30 deg north of east = heading 60 deg (NED)
    core = VehicleCore(
        vehicle, scenario(position_m=[1.0, 2.0, 0.0], yaw_rad=yaw_enu, on_ground=True)
    )
    link = Link(core)
    got = link.run(0.2)
    att = of(got, "ATTITUDE")[-1]
    assert att.yaw == pytest.approx(math.radians(60.0), abs=1e-6)
    assert abs(att.roll) < 1e-9 and abs(att.pitch) < 1e-9
    q = of(got, "ATTITUDE_QUATERNION")[-1]
    c, s = math.cos(math.radians(30.0)), math.sin(math.radians(30.0))
    assert [q.q1, q.q2, q.q3, q.q4] == pytest.approx([c, 0, 0, s], abs=1e-6)
    lp = of(got, "LOCAL_POSITION_NED")[-1]
    assert (lp.x, lp.y, lp.z) == pytest.approx((2.0, 1.0, 0.0), abs=1e-6)
    od = of(got, "ODOMETRY")[-1]
    assert (od.frame_id, od.child_frame_id) == (M.MAV_FRAME_LOCAL_NED, M.MAV_FRAME_LOCAL_NED)
    assert (od.x, od.y, od.z) == pytest.approx((2.0, 1.0, 0.0), abs=1e-6)
    assert list(od.q) == pytest.approx([c, 0, 0, s], abs=1e-6)
    imu = of(got, "HIGHRES_IMU")[-1]  # resting on the ground: the reaction points up
    assert (imu.xacc, imu.yacc, imu.zacc) == pytest.approx((0, 0, -9.81), abs=1e-6)
    gp = of(got, "GLOBAL_POSITION_INT")[-1]
    assert gp.hdg == 6000 and gp.relative_alt == 0 and gp.alt == 488000
    assert gp.lat == round((47.397742 + math.degrees(2.0 / 6371000.0)) * 1e7)
    assert of(got, "EXTENDED_SYS_STATE")[-1].landed_state == M.MAV_LANDED_STATE_ON_GROUND


def test_attitude_setpoint_frames_in_flight(vehicle):
    """Nose 5 deg down (NED pitch -5 deg) with yaw 0 (north) flies north: +x NED, +y ENU."""
    core = VehicleCore(vehicle, scenario(position_m=[0.0, 0.0, 10.0], yaw_rad=math.pi / 2))
    link = Link(core)
    th = math.radians(-5.0) / 2
    q_pitch = (math.cos(th), 0.0, math.sin(th), 0.0)
    sp = lambda: link.attitude(q_pitch, thrust=hover_u(core) / math.cos(2 * th))  # noqa: E731
    link.run(0.1, sp)
    link.ack(176, 1, 6, 0)
    link.ack(400, 1)
    got = link.run(3.0, sp)
    att = of(got, "ATTITUDE")[-1]
    assert att.pitch == pytest.approx(math.radians(-5.0), abs=math.radians(0.2))
    assert abs(att.roll) < math.radians(0.2) and abs(att.yaw) < math.radians(0.5)
    lp = of(got, "LOCAL_POSITION_NED")[-1]
    # vertical: still the 0.98 m/s of the 0.1 s fall before arming (T cos 5 deg = m g)
    assert lp.vx > 1.5 and abs(lp.vy) < 0.05 and lp.vz == pytest.approx(0.981, abs=0.05)
    assert core.plant.state.v_enu[1] == pytest.approx(lp.vx, abs=0.05)
    tgt = of(got, "ATTITUDE_TARGET")[-1]
    assert list(tgt.q) == pytest.approx(list(q_pitch), abs=1e-6)


# -- setpoints, thrust, failsafe ----------------------------------------------------------
def test_thrust_input_is_linear_in_force_whatever_thr_mdl_fac(vehicle):
    """PX4 inverts THR_MDL_FAC on the motors (FunctionMotors::updateValues): u = T / T_max."""
    core = VehicleCore(vehicle, scenario(position_m=[0.0, 0.0, 20.0]))
    link = Link(core)
    link.send(link.tx.param_set_encode(1, 1, b"THR_MDL_FAC", 0.5, M.MAV_PARAM_TYPE_REAL32))
    link.run(0.1, lambda: link.attitude(thrust=0.6))
    link.ack(176, 1, 6, 0)
    link.ack(400, 1)
    link.run(0.5, lambda: link.attitude(thrust=0.6))
    force, _ = core.plant.wrench_flu()
    assert force[2] == pytest.approx(vehicle.max_thrust_n * 0.6, rel=1e-3)


def test_rotor_speed_message_is_exact(vehicle):
    core = VehicleCore(vehicle, scenario(position_m=[0.0, 0.0, 20.0]))
    link = Link(core)
    wmax = vehicle.omega_max_rad_s
    ctl = [0.8, 0.7, 0.8, 0.7, 0, 0, 0, 0]
    sp = lambda: link.tx.set_actuator_control_target_encode(0, 1, 1, 1, ctl)  # noqa: E731
    link.run(0.1, sp)
    link.ack(176, 1, 6, 0)
    link.ack(400, 1)
    link.ack(511, M.MAVLINK_MSG_ID_ACTUATOR_OUTPUT_STATUS, 10000)
    got = link.run(0.2, sp)
    expect = np.float32(ctl[:4]).astype(float) * wmax
    np.testing.assert_allclose(core.plant.state.omega_rad_s, expect, rtol=0, atol=1e-9)
    aos = of(got, "ACTUATOR_OUTPUT_STATUS")[-1]
    assert aos.active == 4
    np.testing.assert_allclose(aos.actuator[:4], expect, rtol=1e-6)
    pwm = of(got, "SERVO_OUTPUT_RAW")[-1]
    assert (pwm.servo1_raw, pwm.servo2_raw) == (1800, 1700)


def test_thrust_torque_message_is_exact(vehicle):
    core = VehicleCore(vehicle, scenario(position_m=[0.0, 0.0, 20.0]))
    link = Link(core)
    ctl = [0.02, -0.01, 0.1, 0.55, 0, 0, 0, 0]  # roll, pitch, yaw FRD, thrust
    sp = lambda: link.tx.set_actuator_control_target_encode(0, 0, 1, 1, ctl)  # noqa: E731
    link.run(0.1, sp)
    link.ack(176, 1, 6, 0)
    link.ack(400, 1)
    link.run(0.01, sp)
    # rotor forces and drag torques only (no gyroscopic term: body rates set to 0)
    force, torque = core.plant.rotors.wrench_flu(core.plant.state.omega_rad_s, np.zeros(3))
    tau = core.autopilot.cascade.alloc.torque_per_unit_nm
    c = np.float32(ctl[:4]).astype(float)
    assert force[2] == pytest.approx(c[3] * vehicle.max_thrust_n, rel=1e-9)
    # FRD roll, pitch, yaw -> FLU roll, -pitch, -yaw (no gyroscopic torque: w = 0 at start)
    expect = np.array([c[0], -c[1], -c[2]]) * tau
    np.testing.assert_allclose(torque, expect, rtol=1e-6, atol=1e-6)


def test_offboard_loss_failsafe_timing_and_fallback(vehicle):
    core = VehicleCore(vehicle, scenario(position_m=[0.0, 0.0, 2.0]))
    link = Link(core)
    link.send(link.tx.param_set_encode(1, 1, b"COM_FAIL_ACT_T", 2.0, M.MAV_PARAM_TYPE_REAL32))
    sp = lambda: link.attitude(thrust=hover_u(core))  # noqa: E731
    link.run(0.05, sp)
    assert link.ack(176, 1, 6, 0)[0].result == M.MAV_RESULT_ACCEPTED
    link.ack(400, 1)
    link.run(1.0, sp)
    t_last = core.autopilot.commander.setpoint_t
    seen = None
    while seen is None and core.t_s < t_last + 2.0:
        core.step()
        for m in link.pump():
            if m.get_type() == "STATUSTEXT" and "Failsafe activated" in m.text:
                seen = core.t_s
    # detected at the step starting when the gap reaches COM_OF_LOSS_T, sent at its end
    assert seen - t_last == pytest.approx(1.0 + core.dt_s, abs=1e-9)
    hb = of(link.run(1.0), "HEARTBEAT")[-1]
    assert hb.custom_mode == (4 << 16) | (3 << 24) and hb.system_status == M.MAV_STATE_CRITICAL
    got = link.run(2.0)  # COM_FAIL_ACT_T = 2 s after the failsafe: AUTO.LAND
    assert of(got, "HEARTBEAT")[-1].custom_mode == (4 << 16) | (6 << 24)
    got = link.run(6.0)  # 1 m down at MPC_LAND_SPEED 0.7 m/s, COM_DISARM_LAND 2 s
    assert core.plant.landed and not core.autopilot.armed and not core.plant.crashed
    assert of(got, "HEARTBEAT")[-1].base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED == 0
    texts = [m.text for m in got if m.get_type() == "STATUSTEXT"]
    assert "Landing detected" in texts and "Disarmed by landing" in texts


def test_ardupilot_thrust_is_a_climb_rate_unless_guid_options_bit3(vehicle):
    core = VehicleCore(vehicle, scenario(position_m=[0.0, 0.0, 5.0]), personality="ardupilot")
    link = Link(core)
    assert link.ack(176, 1, 20)[0].result == M.MAV_RESULT_ACCEPTED  # GUIDED_NOGPS
    link.ack(400, 1)
    got = link.run(6.0, lambda: link.attitude(thrust=0.75))
    # 0.75 -> (0.75 - 0.5) * 2 * WPNAV_SPEED_UP (250 cm/s) = 1.25 m/s up (the velocity PI,
    # exact now that the thrust input is linear, overshoots by 17 % and settles slowly)
    assert of(got, "LOCAL_POSITION_NED")[-1].vz == pytest.approx(-1.25, abs=0.05)
    got = link.run(3.0, lambda: link.attitude(thrust=0.5))
    assert abs(of(got, "LOCAL_POSITION_NED")[-1].vz) < 0.05
    # GUID_TIMEOUT (set to 1 s): no target -> level, climb rate 0
    link.send(link.tx.param_set_encode(1, 1, b"GUID_TIMEOUT", 1.0, M.MAV_PARAM_TYPE_REAL32))
    got = link.run(5.0, lambda: link.attitude(thrust=0.25))  # descending 0.75 m/s
    assert of(got, "LOCAL_POSITION_NED")[-1].vz == pytest.approx(0.75, abs=0.05)
    got = link.run(0.9)
    assert of(got, "LOCAL_POSITION_NED")[-1].vz == pytest.approx(0.75, abs=0.05)
    got = link.run(3.1)
    assert abs(of(got, "LOCAL_POSITION_NED")[-1].vz) < 0.05
    # bit 3: thrust is thrust (linear in force: ArduPilot linearises MOT_THST_EXPO itself)
    link.send(link.tx.param_set_encode(1, 1, b"GUID_OPTIONS", 8.0, M.MAV_PARAM_TYPE_INT32))
    u = hover_u(core)
    got = link.run(2.0, lambda: link.attitude(thrust=u))
    assert abs(of(got, "LOCAL_POSITION_NED")[-1].vz) < 0.05
    force, _ = core.plant.wrench_flu()
    assert force[2] == pytest.approx(vehicle.mass_kg * vehicle.gravity_m_s2, rel=0.02)
    # ArduPilot ignores setpoints outside GUIDED
    link.ack(176, 1, 9)
    before = core.counters.ignored
    link.send(link.attitude(thrust=0.5))
    assert core.counters.ignored == before + 1


def test_takeoff_and_land_commands(vehicle):
    core = VehicleCore(vehicle)
    link = Link(core)
    assert link.ack(22, 0, 0, 0, math.nan, 0, 0, math.nan)[0].result == (
        M.MAV_RESULT_TEMPORARILY_REJECTED  # disarmed
    )
    link.ack(400, 1)
    # PX4: NaN altitude = home + MIS_TAKEOFF_ALT (2.5 m); AUTO.TAKEOFF, then AUTO.LOITER
    assert link.ack(22, 0, 0, 0, math.nan, 0, 0, math.nan)[0].result == M.MAV_RESULT_ACCEPTED
    got = link.run(1.0)
    assert of(got, "HEARTBEAT")[-1].custom_mode == (4 << 16) | (2 << 24)
    assert of(got, "EXTENDED_SYS_STATE")[-1].landed_state == M.MAV_LANDED_STATE_TAKEOFF
    got = link.run(3.0)
    assert of(got, "HEARTBEAT")[-1].custom_mode == (4 << 16) | (3 << 24)
    assert -of(got, "LOCAL_POSITION_NED")[-1].z == pytest.approx(2.5, abs=0.2)
    assert link.ack(21)[0].result == M.MAV_RESULT_ACCEPTED
    got = link.run(1.0)
    assert of(got, "HEARTBEAT")[-1].custom_mode == (4 << 16) | (6 << 24)
    assert of(got, "LOCAL_POSITION_NED")[-1].vz == pytest.approx(0.7, abs=0.1)  # MPC_LAND_SPEED
    got = link.run(6.0)
    assert core.plant.landed and not core.autopilot.armed and not core.plant.crashed
    # ArduPilot: take-off in GUIDED to param7 m above home
    ap = VehicleCore(vehicle, personality="ardupilot")
    link = Link(ap)
    assert link.ack(22, 0, 0, 0, 0, 0, 0, 2.0)[0].result == M.MAV_RESULT_FAILED  # disarmed
    link.ack(176, 1, 4)
    link.ack(400, 1)
    assert link.ack(22, 0, 0, 0, 0, 0, 0, 2.0)[0].result == M.MAV_RESULT_ACCEPTED
    got = link.run(5.0)
    assert -of(got, "LOCAL_POSITION_NED")[-1].z == pytest.approx(2.0, abs=0.1)
    assert of(got, "HEARTBEAT")[-1].custom_mode == 4


def test_position_target_local_ned(vehicle):
    core = VehicleCore(vehicle, scenario(position_m=[0.0, 0.0, 2.0]))
    link = Link(core)
    mask = 0b110111111000  # position only
    sp = lambda: link.tx.set_position_target_local_ned_encode(  # noqa: E731
        0, 1, 1, M.MAV_FRAME_LOCAL_NED, mask, 1.0, -1.0, -3.0, 0, 0, 0, 0, 0, 0, 0, 0
    )
    link.run(0.1, sp, period_s=0.02)
    link.ack(176, 1, 6, 0)
    link.ack(400, 1)
    got = link.run(10.0, sp, period_s=0.02)
    lp = of(got, "LOCAL_POSITION_NED")[-1]
    assert (lp.x, lp.y, lp.z) == pytest.approx((1.0, -1.0, -3.0), abs=0.05)
    np.testing.assert_allclose(core.plant.state.p_enu, [-1.0, 1.0, 3.0], atol=0.05)
    pt = of(got, "POSITION_TARGET_LOCAL_NED")[-1]
    assert (pt.x, pt.y, pt.z) == pytest.approx((1.0, -1.0, -3.0), abs=1e-6)


# -- robustness ---------------------------------------------------------------------------
def test_garbage_bad_frames_and_bad_values_are_counted_not_fatal(vehicle):
    core = VehicleCore(vehicle)
    link = Link(core)
    rng = np.random.default_rng(1)
    good = bytes(link.attitude(thrust=0.5).pack(link.tx))
    bad_crc = bytearray(good)
    bad_crc[-1] ^= 0xFF
    unknown = bytearray(good)
    unknown[7:10] = (0xF0, 0xFF, 0x00)  # msgid 65520: not in the dialect
    c = core.counters
    assert core.receive(bytes(rng.integers(0, 256, 300, dtype=np.uint8).tobytes()) + good) >= 0
    assert core.receive(bytes(bad_crc)) == 0 and c.crc >= 1
    assert core.receive(good[:15]) == 0 and c.truncated >= 1
    assert core.receive(bytes(unknown)) == 0 and c.unknown >= 1
    assert link.send(link.attitude(thrust=0.5)) == 1  # the parser recovered
    assert core.receive(good) == 0 and c.duplicate == 1  # the same frame again: no step
    nan = link.attitude(q=(math.nan, 0, 0, 0), thrust=0.5)
    assert link.send(nan) == 0 and c.nonfinite == 1
    assert link.send(link.attitude(thrust=math.inf)) == 0 and c.nonfinite == 2
    assert (
        link.send(link.tx.set_attitude_target_encode(0, 7, 1, 7, [1, 0, 0, 0], 0, 0, 0, 0.5)) == 0
    )
    assert c.wrong_target == 1
    assert link.send(link.attitude(thrust=1.5)) == 1 and c.range == 1  # clipped to 1
    link.pump()
    for _ in range(200):  # a storm of random datagrams
        core.receive(bytes(rng.integers(0, 256, int(rng.integers(1, 280)), dtype=np.uint8)))
    assert link.ack(511, M.MAVLINK_MSG_ID_ATTITUDE, 10000)[0].result == M.MAV_RESULT_ACCEPTED
    assert of(link.run(1.0), "HEARTBEAT")
    assert c.internal == 0 and c.bad_frames >= 3
    texts = [m.text for m in link.pump()]
    assert texts == []  # each kind is announced once, not per frame
