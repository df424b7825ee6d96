"""Offboard building blocks with numbers: thrust model, hover-thrust estimate, timesync,
state assembly, setpoint encoding, safety checks, mission schema and plan."""

from __future__ import annotations

import math
import statistics
import time
from pathlib import Path

import numpy as np
import pytest

from mcopter_offboard import frames
from mcopter_offboard.config import ConfigError
from mcopter_offboard.config.mission import MissionConfig, load_mission
from mcopter_offboard.control.interface import Setpoint, VehicleState
from mcopter_offboard.offboard import errors
from mcopter_offboard.offboard.link.mav import mavlink
from mcopter_offboard.offboard.link.timesync import Timesync, TimesyncSample
from mcopter_offboard.offboard.mission.ground import GroundSequence
from mcopter_offboard.offboard.mission.plan import Plan
from mcopter_offboard.offboard.mission.safety import SafetyMonitor, clamp_into_fence
from mcopter_offboard.offboard.output.limits import OutputLimits, setpoint_is_finite
from mcopter_offboard.offboard.output.outputs import (
    MASK_IGNORE_ATTITUDE,
    MASK_IGNORE_RATES,
    AttitudeOutput,
    attitude_error_flu,
    clip_tilt,
    decelerated_correction,
)
from mcopter_offboard.offboard.output.setpoints import SetpointStream
from mcopter_offboard.offboard.output.thrust import HoverThrustEstimator, ThrustModel
from mcopter_offboard.offboard.phase import Event, Kind, Phase, PhaseMachine
from mcopter_offboard.offboard.vehicle.autopilot import ardupilot_angle_decel_rad_s2
from mcopter_offboard.offboard.vehicle.exchange import Exchange
from mcopter_offboard.offboard.vehicle.state import ODOMETRY, PAIR, StateAssembler, tilt_cos, yaw_of
from mcopter_offboard.offboard.vehicle.view import PendingCommand, VehicleView

ROOT = Path(__file__).resolve().parents[1]
MAV = mavlink.MAVLink(None, srcSystem=255, srcComponent=191)


def _mission(**over: object) -> MissionConfig:
    data: dict = {
        "name": "unit",
        "trajectory": {"kind": "hover", "position_m": [1.0, 0.5, 1.5]},
        "trajectory_duration_s": 3.0,
        "safety": {"geofence": {"min_m": [-2, -2, -1], "max_m": [3, 3, 3]}},
    }
    data.update(over)
    return MissionConfig.model_validate(data)


def _decode(msg: object) -> object:
    buf = msg.pack(MAV)
    return mavlink.MAVLink(None).decode(bytearray(buf))


# -- thrust model ------------------------------------------------------------------------------
def test_thrust_model_is_linear_in_force() -> None:
    """Both autopilots linearise their motors: u = T / T_max, clipped, NaN -> 0."""
    model = ThrustModel(100.0)
    for u in np.linspace(0.0, 1.0, 41):
        assert model.normalise(model.newtons(u)) == pytest.approx(u, abs=1e-12)
    assert ThrustModel(80.0).normalise(20.0) == pytest.approx(0.25)
    # paper quad: hover 48.069 N of 96.552 N max -> u = 0.497856
    assert ThrustModel(96.552).normalise(4.9 * 9.81) == pytest.approx(0.497856, abs=1e-6)
    assert model.normalise(250.0) == 1.0 and model.normalise(-3.0) == 0.0
    assert model.normalise(float("nan")) == 0.0
    with pytest.raises(ValueError):
        ThrustModel(0.0)


def test_hover_estimator_learns_a_weak_motor_set() -> None:
    """The vehicle makes only 80 % of the modelled thrust: k -> 0.8 within 2 %, hover thrust
    rises accordingly."""
    model = ThrustModel(96.552)
    est = HoverThrustEstimator(model, 4.9, 9.81)
    rng = np.random.default_rng(0)
    k_true, m, g, dt = 0.8, 4.9, 9.81, 0.004
    v, t = 0.0, 0.0
    for i in range(2500):
        thrust_cmd = m * g * (1.0 + 0.2 * math.sin(0.5 * i * dt))  # some manoeuvring
        a = k_true * thrust_cmd / m - g
        v += a * dt
        t += dt
        est.update(t, v + rng.normal(0.0, 0.002), thrust_cmd, 1.0, airborne=True)
    assert est.scale == pytest.approx(k_true, rel=0.02)
    assert est.hover_thrust == pytest.approx(model.normalise(m * g / k_true), rel=0.02)
    assert est.corrected_thrust_n(40.0) == pytest.approx(40.0 / est.scale)


def test_hover_estimator_ignores_the_ground() -> None:
    est = HoverThrustEstimator(ThrustModel(96.552), 4.9, 9.81)
    for i in range(500):
        est.update(i * 0.004, 0.0, 20.0, 1.0, airborne=False)
    assert est.scale == 1.0 and est.updates == 0


# -- timesync ----------------------------------------------------------------------------------
def test_timesync_recovers_a_constant_offset() -> None:
    ts = Timesync()
    offset = 1234.5678
    t = 10.0
    for i in range(8):
        tc1, ts1 = ts.request(t)
        assert tc1 == 0
        rtt = 0.002 + 0.001 * (i % 3)
        vehicle_ns = int((t + rtt / 2 + offset) * 1e9)
        assert ts.on_timesync(vehicle_ns, ts1, t + rtt) is None
        t += 0.5
    assert ts.synced
    assert ts.offset_s == pytest.approx(offset, abs=1e-6)
    assert ts.rtt_s == pytest.approx(0.002, abs=1e-6)
    # a sample stamped 30 ms before the vehicle's "now", received 10 ms ago: 30 ms old
    now = 20.0
    assert ts.sample_age_s(now, now - 0.010, now + offset - 0.030) == pytest.approx(0.030)


def test_timesync_answers_the_vehicle_and_ignores_foreign_answers() -> None:
    ts = Timesync()
    assert ts.on_timesync(0, 777, 2.0) == (2_000_000_000, 777)
    assert ts.on_timesync(5, 123456, 2.0) is None  # not our request
    assert ts.offset_s is None


def test_timesync_keeps_slow_round_trips_for_the_latency_but_not_for_the_clock() -> None:
    """A 0.7 s round trip is beyond the clock's 0.5 s limit but counts for the link latency;
    a 1.2 s one (beyond ROUND_TRIP_MAX_S) counts for neither; only the last 5 are kept."""
    ts = Timesync()
    for i, rtt in enumerate([0.7, 1.2, 0.002, 0.003, 0.004, 0.005, 0.006]):
        _, ts1 = ts.request(10.0 + i)
        ts.on_timesync(5_000_000_000, ts1, 10.0 + i + rtt)
    assert list(ts.round_trips_s) == pytest.approx([0.002, 0.003, 0.004, 0.005, 0.006])
    ts = Timesync()
    _, ts1 = ts.request(10.0)
    ts.on_timesync(5_000_000_000, ts1, 10.7)
    assert list(ts.round_trips_s) == pytest.approx([0.7]) and ts.offset_s is None


def test_timesync_lockstep_clock_is_not_synchronised() -> None:
    """A simulator clock running 4x the wall: skew ~3, so ages fall back to receipt time."""
    ts = Timesync()
    for i in range(10):
        t = 1.0 + 0.5 * i
        ts.add_sample(TimesyncSample(t, 0.001, 3.0 * t))
    assert not ts.synced and ts.skew == pytest.approx(3.0)
    assert ts.sample_age_s(10.0, 9.95, 1.0e6) == pytest.approx(0.05)


def _exchange_with_clock(vehicle_rate: float, state_delay_s: float) -> tuple[Exchange, float]:
    """An exchange fed 8 s of TIMESYNC round trips (2 ms, at 2 Hz) and 125 Hz state samples
    of a vehicle whose clock runs at the wall's rate until t = 7 s and at ``vehicle_rate``
    after it, the states arriving ``state_delay_s`` after their stamp; returns it and the
    companion time [s] of the last receipt (7.49 s: before the next round trip)."""
    ex = Exchange(None, None, None, None, Timesync())  # type: ignore[arg-type]
    offset = 100.0

    def vehicle(t: float) -> float:
        return offset + t if t <= 7.0 else offset + 7.0 + vehicle_rate * (t - 7.0)

    for i in range(15):  # round trips at 0 .. 7 s
        t = 0.5 * i
        ex.timesync.add_sample(TimesyncSample(t + 0.002, 0.002, vehicle(t + 0.001) - t - 0.001))
        ex.timesync.round_trips_s.append(0.002)
    t = 0.0
    while t < 7.49:
        ex._receipts.append((t + state_delay_s, vehicle(t)))
        t += 0.008
    ex.update_latency()  # what the exchange does on each round trip
    return ex, t


def test_link_latency_ignores_a_lockstep_clock_that_stalls_between_round_trips() -> None:
    """docs/reliability.md "mixed": after 7 s of real time the lockstep clock slows to 0.7x
    (setpoints lost). Ages measured with the old offset grow to 0.15 s within the 0.5 s
    before the next round trip shows the clocks apart; the estimate uses only receipts the
    last synchronised round trip checked, and stays at the 2 ms link."""
    ex, _ = _exchange_with_clock(vehicle_rate=0.7, state_delay_s=0.0005)
    stale = [rx + ex.timesync.offset_s - stamp for rx, stamp in list(ex._receipts)[-32:]]
    assert statistics.median(stale) > 0.05  # what the estimate read before
    assert ex.link_latency_s() < 0.005


def test_link_latency_sees_a_one_way_state_delay() -> None:
    """A 50 ms vehicle -> companion delay on a real-time clock: the checked receipt ages say
    so (50 ms + half the 2 ms round trip), beyond the 30 ms monitor limit."""
    ex, _ = _exchange_with_clock(vehicle_rate=1.0, state_delay_s=0.050)
    assert ex.link_latency_s() == pytest.approx(0.051, abs=0.002)


# -- state -------------------------------------------------------------------------------------
def _odometry(child_frame: int, v: tuple[float, float, float], q_ned_frd: np.ndarray) -> object:
    nan21 = [math.nan] * 21
    msg = MAV.odometry_encode(
        2_500_000, mavlink.MAV_FRAME_LOCAL_NED, child_frame, 1.0, 2.0, -3.0,
        [float(c) for c in q_ned_frd], *v, 0.1, 0.2, 0.3, nan21, nan21,
    )  # fmt: skip
    return _decode(msg)


def test_odometry_ned_to_enu() -> None:
    q_ned_frd = frames.q_ned_frd_from_enu_flu(np.array([1.0, 0, 0, 0]))  # level, facing east
    s = StateAssembler().on_message(
        _odometry(mavlink.MAV_FRAME_LOCAL_NED, (0.5, -1.0, 2.0), q_ned_frd), 7.0
    )
    assert s.source == ODOMETRY and s.stamp_s == pytest.approx(2.5) and s.rx_mono_s == 7.0
    np.testing.assert_allclose(s.state.p_enu, [2.0, 1.0, 3.0], atol=1e-6)  # north 1 east 2 up 3
    np.testing.assert_allclose(s.state.v_enu, [-1.0, 0.5, -2.0], atol=1e-6)
    np.testing.assert_allclose(s.state.w_flu, [0.1, -0.2, -0.3], atol=1e-6)
    np.testing.assert_allclose(s.state.q_enu_flu, [1, 0, 0, 0], atol=1e-6)


def test_odometry_body_velocity_is_rotated() -> None:
    """Facing east, 1 m/s forward in BODY_FRD is 1 m/s east."""
    q_ned_frd = frames.q_ned_frd_from_enu_flu(np.array([1.0, 0, 0, 0]))
    s = StateAssembler().on_message(
        _odometry(mavlink.MAV_FRAME_BODY_FRD, (1.0, 0.0, 0.0), q_ned_frd), 0.0
    )
    np.testing.assert_allclose(s.state.v_enu, [1.0, 0.0, 0.0], atol=1e-6)


def test_non_finite_or_non_unit_state_is_rejected() -> None:
    asm = StateAssembler()
    q = np.array([1.0, 0, 0, 0])
    bad = _odometry(mavlink.MAV_FRAME_LOCAL_NED, (math.nan, 0.0, 0.0), q)
    assert asm.on_message(bad, 0.0) is None
    assert asm.on_message(_odometry(mavlink.MAV_FRAME_LOCAL_NED, (0, 0, 0), 2 * q), 0.0) is None
    assert asm.rejected == 2 and asm.latest is None


def test_attitude_plus_local_position_pair() -> None:
    asm = StateAssembler()
    att = _decode(MAV.attitude_quaternion_encode(1500, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5))
    assert asm.on_message(att, 1.0) is None  # no position yet
    pos = _decode(MAV.local_position_ned_encode(1480, 1.0, 0.0, -2.0, 0.0, 0.0, -0.1))
    assert asm.on_message(pos, 1.1) is None
    s = asm.on_message(att, 1.2)
    assert s.source == PAIR and s.stamp_s == pytest.approx(1.48)
    assert s.oldest_rx_mono_s == pytest.approx(1.1) and s.rx_mono_s == pytest.approx(1.2)
    np.testing.assert_allclose(s.state.p_enu, [0.0, 1.0, 2.0], atol=1e-6)
    np.testing.assert_allclose(s.state.w_flu, [0.0, 0.0, -0.5], atol=1e-6)


def test_a_repeated_state_is_no_fresh_sample_and_lets_the_state_age() -> None:
    """The same ODOMETRY again (a duplicate, or what a lockstep simulator re-sends when we
    re-send) gives no sample and leaves the receipt time of the first: before, a vehicle
    that had stopped its ODOMETRY stayed "fresh" for 30 s of re-sends (exit 6, not 5)."""
    asm = StateAssembler()
    odo = _odometry(mavlink.MAV_FRAME_LOCAL_NED, (0.0, 0.0, 0.0), np.array([1.0, 0, 0, 0]))
    first = asm.on_message(odo, 1.0)
    assert first is not None and asm.on_message(odo, 1.5) is None
    assert asm.repeats == 1 and asm.rejected == 0 and asm.latest.rx_mono_s == pytest.approx(1.0)
    # a pair: a new attitude with the same position is a new sample; the same again is not
    pos = _decode(MAV.local_position_ned_encode(1480, 1.0, 0.0, -2.0, 0.0, 0.0, -0.1))
    att = _decode(MAV.attitude_quaternion_encode(1500, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5))
    att2 = _decode(MAV.attitude_quaternion_encode(1510, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5))
    pair = StateAssembler()
    pair.on_message(pos, 1.0)
    assert pair.on_message(att, 1.1) is not None and pair.on_message(att2, 1.2) is not None
    assert pair.on_message(att2, 1.3) is None and pair.repeats == 1


def test_tilt_and_yaw_of_attitudes() -> None:
    q = np.array([math.cos(0.3), math.sin(0.3), 0.0, 0.0])  # 0.6 rad roll
    assert tilt_cos(q) == pytest.approx(math.cos(0.6))
    q_yaw = np.array([math.cos(0.4), 0.0, 0.0, math.sin(0.4)])
    assert yaw_of(q_yaw) == pytest.approx(0.8)


# -- outputs -----------------------------------------------------------------------------------
def _encoder(mode: str) -> AttitudeOutput:
    return AttitudeOutput(
        mode, MAV, (1, 1), ThrustModel(96.552),
        max_tilt_rad=math.radians(30), max_rate_rad_s=4.0, attitude_gain=(6.5, 6.5, 2.8),
    )  # fmt: skip


def _sp(q: np.ndarray, thrust: float = 48.069) -> Setpoint:
    return Setpoint(np.full(4, 635.0), thrust, np.zeros(3), q, np.array([0.1, 0.0, 0.0]))


def test_attitude_output_message() -> None:
    yaw = np.array([math.cos(0.25), 0.0, 0.0, math.sin(0.25)])  # 0.5 rad ENU yaw
    msg, sent = _encoder("attitude").setpoint(_sp(yaw), 48.069, yaw, 1234)
    m = _decode(msg)
    assert m.type_mask == MASK_IGNORE_RATES == 7 and m.time_boot_ms == 1234
    assert (m.target_system, m.target_component) == (1, 1)
    np.testing.assert_allclose(m.q, frames.q_ned_frd_from_enu_flu(yaw), atol=1e-6)
    assert m.thrust == pytest.approx(0.497856, abs=1e-6)
    assert sent.thrust_norm == pytest.approx(m.thrust, abs=1e-7)


def test_rates_output_closes_the_attitude_loop_in_frd() -> None:
    """Desired 0.1 rad more roll (about FLU x) than measured: roll rate 0.1 ff + 6.5*0.1;
    a pitch error about FLU +y becomes a negative FRD pitch rate."""
    enc = _encoder("rates")
    q_meas = np.array([1.0, 0.0, 0.0, 0.0])
    q_d = np.array([math.cos(0.05), math.sin(0.05), 0.0, 0.0])
    m = _decode(enc.setpoint(_sp(q_d), 40.0, q_meas, 0)[0])
    assert m.type_mask == MASK_IGNORE_ATTITUDE == 128
    assert m.body_roll_rate == pytest.approx(0.1 + 6.5 * 0.1, rel=1e-5)
    q_d = np.array([math.cos(0.05), 0.0, math.sin(0.05), 0.0])
    m = _decode(enc.attitude_target(0, q_d, np.zeros(3), 0.5, q_meas)[0])
    assert m.body_pitch_rate == pytest.approx(-0.65, rel=1e-5)
    q_d = np.array([math.cos(0.35), math.sin(0.35), 0.0, 0.0])  # 0.7 rad roll: tilt-clipped
    m = _decode(enc.attitude_target(0, q_d, np.zeros(3), 0.5, q_meas)[0])
    assert m.body_roll_rate == pytest.approx(6.5 * math.radians(30), rel=1e-5)
    q_d = np.array([math.cos(1.0), 0.0, 0.0, math.sin(1.0)])  # 2 rad yaw: 5.6 -> 4 rad/s
    m = _decode(enc.attitude_target(0, q_d, np.zeros(3), 0.5, q_meas)[0])
    assert m.body_yaw_rate == pytest.approx(-4.0)  # FLU +z is FRD -z


def test_rates_correction_decelerates_like_ardupilots_angle_loop() -> None:
    """ArduPilot (ATC_ACC_Y_MAX 270 deg/s^2 -> 2.09 rad/s^2 after its [10, 120] deg/s^2
    bound): a 95 deg heading error asks sqrt(2 D (e - D / 2 P^2)) = 2.60 rad/s, not 4.5 x
    1.66 = 7.5 (which its slew-limited, integrated target overshoots); below D / P^2 =
    0.103 rad the correction stays P e; a linear loop (PX4: no deceleration) is unchanged."""
    decel = ardupilot_angle_decel_rad_s2((1100.0, 1100.0, 270.0))
    np.testing.assert_allclose(np.degrees(decel), [550.0, 550.0, 120.0])
    gain = np.array([4.5, 4.5, 4.5])
    e = np.array([0.05, -0.05, math.radians(95.0)])
    w = decelerated_correction(e, gain, decel)
    assert w[0] == pytest.approx(0.225) and w[1] == pytest.approx(-0.225)
    d = decel[2]
    assert w[2] == pytest.approx(math.sqrt(2 * d * (e[2] - d / (2 * 4.5**2))))
    assert 2.55 < w[2] < 2.65
    assert decelerated_correction(-e, gain, decel)[2] == pytest.approx(-w[2])
    np.testing.assert_allclose(decelerated_correction(e, gain, np.zeros(3)), gain * e)
    enc = AttitudeOutput(
        "rates", MAV, (1, 1), ThrustModel(96.552), max_tilt_rad=math.radians(30),
        max_rate_rad_s=5.0, attitude_gain=(4.5, 4.5, 4.5), attitude_decel_rad_s2=decel,
    )  # fmt: skip
    yaw = math.radians(95.0)
    q_d = np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])
    m = _decode(enc.attitude_target(0, q_d, np.zeros(3), 0.5, np.array([1.0, 0, 0, 0]))[0])
    assert m.body_yaw_rate == pytest.approx(-w[2], rel=1e-5)  # FLU +z is FRD -z


def test_attitude_output_without_gains_closes_no_loop() -> None:
    """The attitude form without lead has no attitude gains (fly's default): it sends the
    law's attitude and no rates, whatever the measured attitude."""
    enc = AttitudeOutput(
        "attitude", MAV, (1, 1), ThrustModel(96.552), max_tilt_rad=math.radians(30),
        max_rate_rad_s=4.0, attitude_gain=None,
    )  # fmt: skip
    q_d = np.array([math.cos(0.05), math.sin(0.05), 0.0, 0.0])
    msg, sent = enc.setpoint(_sp(q_d), 48.069, np.array([1.0, 0.0, 0.0, 0.0]), 0)
    m = _decode(msg)
    np.testing.assert_allclose(m.q, frames.q_ned_frd_from_enu_flu(q_d), atol=1e-6)
    assert m.type_mask == MASK_IGNORE_RATES
    np.testing.assert_array_equal(sent.w_flu, np.zeros(3))


def test_attitude_error_is_the_rotation_vector() -> None:
    axis = np.array([1.0, 2.0, -2.0]) / 3.0
    angle = 0.7
    q_d = np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * axis])
    np.testing.assert_allclose(attitude_error_flu(np.array([1.0, 0, 0, 0]), q_d), angle * axis)


def test_tilt_clip_keeps_heading() -> None:
    yaw = 1.1
    q_yaw = np.array([math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)])
    q_roll = np.array([math.cos(0.5), math.sin(0.5), 0, 0])  # 1 rad roll in body
    q = frames.quat_multiply(q_yaw, q_roll)
    clipped, did = clip_tilt(q, math.radians(30))
    assert did
    assert math.degrees(math.acos(tilt_cos(clipped))) == pytest.approx(30.0)
    assert yaw_of(clipped) == pytest.approx(yaw, abs=1e-9)
    same, did = clip_tilt(q_yaw, math.radians(30))
    assert not did and np.array_equal(same, q_yaw)


# -- safety ------------------------------------------------------------------------------------
def _state(p=(0.0, 0.0, 1.0), q=(1.0, 0.0, 0.0, 0.0), w=(0.0, 0.0, 0.0)) -> VehicleState:
    return VehicleState(0.0, np.array(p), np.zeros(3), np.array(q), np.array(w))


def test_safety_limits() -> None:
    cfg = _mission().safety
    mon = SafetyMonitor(cfg)
    assert mon.check_state(_state()) is None
    tilt = math.radians(46)
    assert mon.check_state(_state(q=(math.cos(tilt / 2), math.sin(tilt / 2), 0, 0))).kind == "tilt"
    assert mon.check_state(_state(q=(math.cos(0.39), math.sin(0.39), 0, 0))) is None  # 44.7 deg
    assert mon.check_state(_state(w=(0, -5.1, 0))).kind == "rate"
    assert mon.check_state(_state(p=(0, 3.01, 1))).kind == "geofence"
    assert mon.check_age(0.099) is None and mon.check_age(0.101).kind == "stale"


def test_thrust_is_clipped_and_faults_only_when_it_persists() -> None:
    mon = OutputLimits(_mission().safety, 100.0)  # cap 95 N, 0.25 s
    level = _sp(np.array([1.0, 0, 0, 0]))
    assert mon.check(level, 50.0, 0.0) == (50.0, None)
    assert mon.check(level, 120.0, 1.0) == (95.0, None)
    assert mon.check(level, 120.0, 1.2) == (95.0, None)
    assert mon.check(level, 50.0, 1.21) == (
        50.0,
        None,
    )  # a break restarts the timer
    assert mon.check(level, 120.0, 1.3)[1] is None
    thrust, fault = mon.check(level, 120.0, 1.56)
    assert thrust == 95.0 and fault.kind == "thrust"


def test_nan_setpoint_and_fence_clamp() -> None:
    q = np.array([1.0, 0, 0, 0])
    assert setpoint_is_finite(_sp(q))
    assert not setpoint_is_finite(_sp(q, thrust=math.nan))
    thrust, fault = OutputLimits(_mission().safety, 100.0).check(_sp(q, thrust=math.nan), 1.0, 0.0)
    assert math.isnan(thrust) and str(fault) == "controller: non-finite setpoint"
    fence = _mission().safety.geofence
    np.testing.assert_allclose(clamp_into_fence([5.0, -0.5, -3.0], fence, 0.2), [2.8, -0.5, -0.8])


# -- mission schema and plan -------------------------------------------------------------------
def test_paper_square_mission_loads() -> None:
    m = load_mission(ROOT / "configs/missions/paper_square.yaml")
    assert m.trajectory.kind == "waypoints" and m.trajectory.segment_time_s == 4.0
    assert m.trajectory.points_m == ((0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1), (0, 0, 1))
    assert m.safety.max_state_age_s == 0.1 and m.trajectory_duration_s == 20.0


def test_bad_missions_name_file_key_and_reason(tmp_path: Path) -> None:
    bad = tmp_path / "m.yaml"
    bad.write_text(
        "name: x\ntrajectory: {kind: hover, position_m: [0, 0, 1]}\n"
        "safety: {geofence: {min_m: [-1, -1, -1], max_m: [1, 1, 2]}, max_tilt_deg: 120}\n"
    )
    with pytest.raises(ConfigError, match=r"m\.yaml: safety\.max_tilt_deg: .*less than 90"):
        load_mission(bad)
    bad.write_text(
        "name: x\ntrajectory: {kind: waypoints, points_m: [[0, 0, 1], [5, 0, 1]], "
        "segment_time_s: 2}\nsafety: {geofence: {min_m: [-1, -1, -1], max_m: [1, 1, 2]}}\n"
    )
    with pytest.raises(ConfigError, match=r"trajectory\.points_m\[1\].*outside safety\.geofence"):
        load_mission(bad)
    bad.write_text(
        "name: x\ntrajectory: {kind: circle, center_m: [0, 0, 1], radius_m: 0.5, period_s: 5}\n"
        "safety: {geofence: {min_m: [-1, -1, -1], max_m: [1, 1, 2]}}\n"
    )
    with pytest.raises(ConfigError, match="trajectory_duration_s: required for a circle"):
        load_mission(bad)
    bad.write_text("name: x\ntrajectory: {kind: hover, position_m: [0, 0, 1]}\nsafty: {}\n")
    with pytest.raises(ConfigError, match=r"safty: unknown key"):
        load_mission(bad)


def test_plan_phases_and_reference() -> None:
    m = _mission(takeoff={"climb_speed_m_s": 0.5, "transit_speed_m_s": 0.5, "settle_s": 1.0})
    plan = Plan(m, np.array([0.0, 0.0, 0.0]), t0_s=100.0)
    # climb 1.5 m at 0.5 m/s = 3 s; transit 1.118 m -> 2.236 s; settle 1 s; hover 3 s
    phase, ref = plan.reference(101.5)
    assert phase == Phase.TAKEOFF and ref.p_enu[2] == pytest.approx(0.75)
    assert plan.trajectory_t0_s == pytest.approx(100 + 3 + math.sqrt(1.25) / 0.5 + 1.0)
    phase, ref = plan.reference(plan.trajectory_t0_s + 1.0)
    assert phase == Phase.TRAJECTORY
    np.testing.assert_allclose(ref.p_enu, [1.0, 0.5, 1.5])
    phase, ref = plan.reference(plan.trajectory_t0_s + 3.0 + 100.0)
    assert phase == Phase.LAND
    np.testing.assert_allclose(ref.p_enu, [1.0, 0.5, -0.2])  # aims below the ground
    plan.hold_then_land(
        plan.trajectory_t0_s + 1.0, np.array([0.9, 0.5, 1.4]), 2.0, Phase.FAULT_LAND
    )
    assert plan.reference(plan.trajectory_t0_s + 2.0)[0] == Phase.HOLD
    phase, ref = plan.reference(plan.trajectory_t0_s + 3.0 + 1.4 / 0.4 / 2)
    assert phase == Phase.FAULT_LAND and 0.0 < ref.p_enu[2] < 1.4


# -- actuator outputs ---------------------------------------------------------------------------
def test_px4_torque_normalisation_of_the_paper_quad() -> None:
    """Roll/pitch: rotors 2 and 4 share the roll torque, pinv entries 1/(2 d F_max), PX4 scale
    sqrt(2 m^2 / 1) -> one unit = sqrt(2) d F_max = 15.36 N m; yaw: 4 c/b F_max = 0.369 N m."""
    from mcopter_offboard.config import load_vehicle_file
    from mcopter_offboard.offboard.output.actuators import px4_torque_per_unit

    v = load_vehicle_file(ROOT / "configs/paper_quad.yaml").vehicle
    f_max = v.thrust_coefficient * v.omega_max_rad_s**2
    tau = px4_torque_per_unit(v)
    assert tau[0] == pytest.approx(math.sqrt(2) * 0.45 * f_max, rel=1e-9)
    assert tau[1] == pytest.approx(tau[0])
    assert tau[2] == pytest.approx(4 * v.drag_coefficient / v.thrust_coefficient * f_max)


def test_actuator_messages() -> None:
    from mcopter_offboard.config import load_vehicle_file
    from mcopter_offboard.offboard.output.actuators import ActuatorOutput

    v = load_vehicle_file(ROOT / "configs/paper_quad.yaml").vehicle
    model = ThrustModel(v.max_thrust_n)
    tt = ActuatorOutput("thrust_torque", MAV, (1, 1), v, model)
    sp = Setpoint(
        np.array([600.0, 650.0, 700.0, 650.0]), 48.069, np.array([1.0, -2.0, 0.1]),
        np.array([1.0, 0, 0, 0]), np.zeros(3),
    )  # fmt: skip
    m = _decode(tt.setpoint(sp, 48.069, sp.q_enu_flu_d, 5)[0])
    assert m.group_mlx == 0 and m.time_usec == 5000
    per = tt.torque_per_unit_nm
    np.testing.assert_allclose(
        m.controls[:3], [1.0 / per[0], 2.0 / per[1], -0.1 / per[2]], rtol=1e-6
    )
    assert m.controls[3] == pytest.approx(0.497856, abs=1e-6)
    rot = ActuatorOutput("rotors", MAV, (1, 1), v, model)
    m = _decode(rot.setpoint(sp, 48.069, sp.q_enu_flu_d, 0)[0])
    assert m.group_mlx == 1
    np.testing.assert_allclose(m.controls[:4], sp.rotor_speeds_rad_s / 900.0, rtol=1e-6)
    assert list(m.controls[4:]) == [0.0] * 4
    # thrust clipped to a quarter: speeds scale by sqrt(1/4)
    m = _decode(rot.setpoint(sp, 48.069 / 4, sp.q_enu_flu_d, 0)[0])
    np.testing.assert_allclose(m.controls[:4], sp.rotor_speeds_rad_s / 1800.0, rtol=1e-6)
    assert not rot.stabilised and not tt.stabilised


def test_plan_waits_for_a_scheduled_trajectory_start() -> None:
    m = _mission(takeoff={"climb_speed_m_s": 0.5, "settle_s": 1.0})
    plan = Plan(m, np.array([1.0, 0.5, 0.0]), t0_s=2.0, trajectory_start_s=10.0)
    assert plan.trajectory_t0_s == pytest.approx(10.0)  # climb 3 s, then hover until 10 s
    assert plan.reference(9.9)[0] == Phase.SETTLE
    late = Plan(m, np.array([1.0, 0.5, 0.0]), t0_s=2.0, trajectory_start_s=4.0)
    assert late.trajectory_t0_s == pytest.approx(2.0 + 3.0 + 1.0)  # the settle is kept


def test_lead_attitude_makes_a_p_loop_command_the_wanted_rates() -> None:
    """PX4's attitude loop commands w = P 2 imag(q^-1 q_sp): with the lead setpoint that is
    exactly the wanted rate; big requests are limited to a 60 deg step."""
    from mcopter_offboard.offboard.output.outputs import lead_attitude

    rng = np.random.default_rng(7)
    p_gain = np.array([6.5, 6.5, 2.8])
    for _ in range(20):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        w = rng.uniform(-1.2, 1.2, size=3)  # |w / 2P| < 0.5: no limiting
        q_sp = lead_attitude(q, w, p_gain)
        q_e = frames.quat_multiply(frames.quat_conjugate(q), q_sp)
        np.testing.assert_allclose(p_gain * 2.0 * q_e[1:], w, atol=1e-12)
        assert q_e[0] > 0
    q_e = frames.quat_multiply(
        [1, 0, 0, 0], lead_attitude(np.array([1.0, 0, 0, 0]), [50, 0, 0], p_gain)
    )
    assert q_e[1] == pytest.approx(0.5)


def test_attitude_output_with_lead() -> None:
    enc = AttitudeOutput(
        "attitude", MAV, (1, 1), ThrustModel(96.552), max_tilt_rad=math.radians(45),
        max_rate_rad_s=5.0, attitude_gain=(20.0, 20.0, 3.0), autopilot_p=(6.5, 6.5, 2.8),
    )  # fmt: skip
    q_meas = np.array([1.0, 0.0, 0.0, 0.0])
    q_d = np.array([math.cos(0.025), math.sin(0.025), 0.0, 0.0])  # 0.05 rad more roll
    m = _decode(enc.attitude_target(0, q_d, np.zeros(3), 0.5, q_meas)[0])
    sent = frames.q_enu_flu_from_ned_frd(np.array(m.q))
    # the autopilot's 6.5 x 2 imag(q_e) is then 20 x 0.05 rad/s = 1 rad/s
    assert 6.5 * 2 * sent[1] == pytest.approx(20 * 0.05, rel=1e-3)
    assert m.type_mask == MASK_IGNORE_RATES


def test_flight_recorder_columns() -> None:
    from mcopter_offboard.offboard.log.flightlog import FlightRecorder

    rec = FlightRecorder(capacity=2)
    rec.add({"a": 1.0, "v": np.array([1.0, 2.0, 3.0])})
    rec.add({"a": 2.0})
    rec.add({"a": 3.0, "v": np.array([4.0, 5.0, 6.0]), "b": True, "bad": np.zeros(7)})
    rec.add({"bad": np.zeros(2), "v": np.zeros(4)})  # wrong shapes are left NaN
    cols = rec.arrays()
    assert len(rec) == 4
    np.testing.assert_array_equal(cols["a"], [1.0, 2.0, 3.0, np.nan])
    np.testing.assert_array_equal(cols["v"][[0, 2]], [[1, 2, 3], [4, 5, 6]])
    assert np.isnan(cols["v"][1]).all() and np.isnan(cols["v"][3]).all()
    np.testing.assert_array_equal(cols["b"], [np.nan, np.nan, 1.0, np.nan])
    assert cols["bad"].shape == (4, 7) and np.isnan(cols["bad"][3]).all()


def test_diagnostics_of_any_numeric_shape_are_logged() -> None:
    """A law's diagnostics dataclass (e.g. motor_sta's z1, z2 as tuples) becomes diag_ columns."""
    from dataclasses import dataclass

    from mcopter_offboard.offboard.log.flightlog import FlightRecorder

    @dataclass(frozen=True)
    class Diag:
        z1: tuple[float, ...]
        z2: np.ndarray
        thrust_n: float
        label: str

    rec = FlightRecorder()
    for k in range(3):
        row: dict = {}
        rec.add_diagnostics(Diag((k, 1.0, 2.0, 3.0, 4.0, 5.0), np.full(2, k), 9.5, "x"), row)
        rec.add(row)
    cols = rec.arrays()
    assert cols["diag_z1"].shape == (3, 6) and cols["diag_z1"][2, 0] == 2.0
    assert cols["diag_z2"].shape == (3, 2) and cols["diag_thrust_n"].tolist() == [9.5] * 3
    assert "diag_label" not in cols


def test_a_log_that_cannot_be_written_is_reported_not_raised(tmp_path: Path) -> None:
    """A full disk or a log directory gone mid-flight: one line, the flight's own result kept."""
    from mcopter_offboard.offboard.mission.flight import FlightResult, FlyOptions
    from mcopter_offboard.offboard.mission.session import _save

    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    said: list[str] = []
    options = FlyOptions(log_dir=blocker / "log", echo=said.append)
    result = FlightResult(0, "landed", "landed and disarmed", {"t": np.zeros(3)}, {})
    _save(None, result, options)  # type: ignore[arg-type] (a result with rows needs no flight)
    assert len(said) == 1 and said[0].startswith(f"could not write the flight log to {blocker}")
    _save(None, result, FlyOptions(log_dir=tmp_path / "ok", echo=said.append))  # type: ignore[arg-type]
    assert (tmp_path / "ok" / "flight.npz").exists() and len(said) == 1


# -- flight status and the ground sequence --------------------------------------------------------
def test_an_unconfirmed_disarm_is_exit_7_unless_the_result_is_already_worse() -> None:
    machine = PhaseMachine(phase=Phase.DISARM)
    assert machine.handle(Event(Kind.DISARM_UNCONFIRMED))
    assert (machine.phase, machine.exit_code, machine.outcome) == (
        Phase.DONE,
        errors.EXIT_NOT_DISARMED,
        "not_disarmed",
    )
    assert machine.message == "the vehicle did not confirm the disarm"
    machine = PhaseMachine(
        phase=Phase.DISARM, exit_code=errors.EXIT_SIGINT, outcome="interrupted", message="SIGINT"
    )
    machine.handle(Event(Kind.DISARM_UNCONFIRMED))
    assert (machine.exit_code, machine.outcome) == (errors.EXIT_SIGINT, "interrupted")
    assert machine.message == "SIGINT; the vehicle did not confirm the disarm"


class _GroundExchange:
    """The part of an Exchange a ground sequence uses; disarm commands are only counted."""

    def __init__(self) -> None:
        self.view = VehicleView(base_mode=mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        self.disarms = 0

    def disarm(self, now: float) -> PendingCommand:
        self.disarms += 1
        return PendingCommand(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, (0.0, 0.0), 0.5, 3)


class _IdleStream:
    def __init__(self) -> None:
        self.idles = 0

    def idle(self) -> None:
        self.idles += 1


def test_calling_the_flight_off_armed_streams_idle_until_disarmed() -> None:
    """No blocking wait in the loop: the abort goes through DISARM, its result kept."""
    status, exchange, stream = PhaseMachine(phase=Phase.ARM), _GroundExchange(), _IdleStream()
    ground = GroundSequence(exchange, stream, prestream_s=1.0)
    assert status.handle(ground.abort(errors.EXIT_SETUP, "refused", "vehicle refused to arm"))
    assert status.phase == Phase.DISARM and exchange.disarms == 1
    assert ground.disarm_cycle(time.monotonic(), status.phase_since_mono_s) is None
    assert status.phase == Phase.DISARM and stream.idles == 1
    exchange.view.base_mode = 0
    status.handle(ground.disarm_cycle(time.monotonic(), status.phase_since_mono_s))
    assert status.phase == Phase.DONE
    assert (status.exit_code, status.outcome, status.message) == (
        errors.EXIT_SETUP,
        "refused",
        "vehicle refused to arm",
    )
    disarmed = PhaseMachine(phase=Phase.ARM)
    exchange.view.base_mode = 0
    disarmed.handle(GroundSequence(exchange, stream, prestream_s=1.0).abort(2, "stale", "stale"))
    assert disarmed.phase == Phase.STOPPED and exchange.disarms == 1


def test_flight_status_results_and_notes() -> None:
    status = PhaseMachine(phase=Phase.TRAJECTORY)
    for kind in ("tilt", "rate"):  # the first fault's result is kept
        text = f"{kind}: held, then landed"
        status.handle(Event(Kind.FAULT, code=4, outcome=f"fault_{kind}", text=text, fault=kind))
    assert (status.exit_code, status.outcome, status.message) == (
        errors.EXIT_FAULT_LANDED,
        "fault_tilt",
        "tilt: held, then landed",
    )
    assert status.faults == ["tilt", "rate"] and status.phase == Phase.TRAJECTORY
    status.handle(Event(Kind.AUTOPILOT_LANDS, text="state stayed stale"))
    assert status.phase == Phase.AUTOPILOT_LAND
    status.handle(
        Event(Kind.AUTOPILOT_WAIT_OVER, text="the vehicle had not disarmed when we stopped waiting")
    )
    assert status.phase == Phase.DONE
    assert (status.exit_code, status.outcome) == (errors.EXIT_AUTOPILOT_LAND, "autopilot_land")
    assert status.message == (
        "state stayed stale: landing handed to the autopilot; "
        "the vehicle had not disarmed when we stopped waiting"
    )


def test_setpoint_stream_tells_its_output_mode() -> None:
    model = ThrustModel(100.0)
    hover = HoverThrustEstimator(model, 4.9, 9.81)
    stream = SetpointStream(None, _encoder("rates"), hover, 0.0)
    assert (stream.mode, stream.stabilised) == ("rates", True)


def test_mode_numbers_from_pymavlink_are_the_autopilots_published_ones() -> None:
    """PX4 px4_custom_mode.h: main OFFBOARD 6, AUTO 4, AUTO sub modes RTL 5, LAND 6;
    ArduPilot Copter mode.h: GUIDED_NOGPS 20, LAND 9, RTL 6 (the tables come from
    pymavlink's mavutil.px4_map and mode_mapping_acm)."""
    from mcopter_offboard.offboard.vehicle import autopilot as ap

    assert (ap.PX4_OFFBOARD, ap.PX4_AUTO, ap.PX4_AUTO_RTL, ap.PX4_AUTO_LAND) == (6, 4, 5, 6)
    assert (ap.ARDUPILOT_GUIDED_NOGPS, ap.ARDUPILOT_LAND, ap.ARDUPILOT_RTL) == (20, 9, 6)
    assert ap.PX4.mode_name(6 << 16) == "OFFBOARD"
    assert ap.PX4.mode_name((4 << 16) | (6 << 24)) == "AUTO.LAND"
    assert ap.PX4.is_landing((4 << 16) | (5 << 24)) and not ap.PX4.is_landing(4 << 16)
    assert ap.ARDUPILOT.mode_name(20) == "GUIDED_NOGPS" and ap.ARDUPILOT.is_landing(9)
    assert ap.ARDUPILOT.offboard_mode_params == (1.0, 20.0, 0.0)
