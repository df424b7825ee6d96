"""``mcopter-sim --firmware``: the real firmware's behaviours (sim/autopilot/firmware.py), each
pinned with the number the autopilot's source or the SITL in ../shared/firmware gives.
In-process (no sockets), simulated time only."""

from __future__ import annotations

import itertools
import math
import os
import struct

import numpy as np
import pytest

os.environ["MAVLINK20"] = "1"

from test_sim_mavlink_core import Link, of, scenario  # the core tests' client

from mcopter_offboard.config import load_vehicle_file
from mcopter_offboard.offboard.vehicle.event_replay import RequestEvent, current_sequence
from mcopter_offboard.offboard.vehicle.events import (
    EventCatalog,
    describe_event_message,
    frame_payload,
)
from mcopter_sim.autopilot.firmware import (
    ESTIMATE_ERRORS,
    EstimateError,
    inverse_thrust_curve,
    thrust_curve,
)
from mcopter_sim.autopilot.modes import SimPersonality
from mcopter_sim.mavlink import VehicleCore
from mcopter_sim.mavlink.dialect import mavlink as M

ARM, SET_MODE, MSG_INTERVAL = 400, 176, 511
PX4_OFFBOARD = (1, 6, 0)
AP_GUIDED_NOGPS = (1, 20, 0)
EVENTS_JSON = "../shared/firmware/px4-sih/events/all_events.json"


@pytest.fixture(scope="module")
def sih():
    return load_vehicle_file("configs/px4_sih_quadx.yaml").vehicle


@pytest.fixture(scope="module")
def paper():
    return load_vehicle_file("configs/paper_quad.yaml").vehicle


@pytest.fixture(scope="module")
def sitl():
    return load_vehicle_file("configs/arducopter_sitl_quad.yaml").vehicle


def px4(vehicle, **initial) -> Link:
    return Link(VehicleCore(vehicle, scenario(**initial), firmware=True))


def ardupilot(vehicle, **initial) -> Link:
    core = VehicleCore(
        vehicle,
        scenario(**initial),
        personality="ardupilot",
        firmware=True,
        params={"GUID_OPTIONS": 8},
    )
    return Link(core)


def events(msgs) -> list[int]:
    """The PX4 event ids of the EVENT (id 410) frames among ``msgs``."""
    return [int.from_bytes(bytes(m.get_msgbuf())[10:14], "little") for m in of(msgs, "UNKNOWN_410")]


# -- PX4 ---------------------------------------------------------------------------------------
def test_px4_state_streams_carry_the_estimators_125_hz(sih):
    """A 4 ms ODOMETRY request is ACCEPTED, yet EKF2 publishes every 8 ms (EKF2.cpp, the
    stream sends updated topics only: ODOMETRY.hpp): 125 per second, stamps 8 ms apart."""
    link = px4(sih)
    ack = link.ack(MSG_INTERVAL, M.MAVLINK_MSG_ID_ODOMETRY, 4000)[0]
    assert ack.result == M.MAV_RESULT_ACCEPTED
    odo = of(link.run(2.0), "ODOMETRY")
    per_s = [m for m in odo if 1.0 <= m.time_usec * 1e-6 < 2.0]
    assert len(per_s) == 125
    steps = {b.time_usec - a.time_usec for a, b in itertools.pairwise(odo)}
    assert steps == {8000}
    # without --firmware the same request gives 250 per second
    plain = Link(VehicleCore(sih, scenario()))
    plain.ack(MSG_INTERVAL, M.MAVLINK_MSG_ID_ODOMETRY, 4000)
    assert len([m for m in of(plain.run(1.0), "ODOMETRY") if m.time_usec >= 4000]) >= 249


def test_px4_refusals_are_events_and_statustext_only_to_a_gcs(sih):
    """Disarmed, OFFBOARD without setpoints is ACCEPTED (as SIH does) and no failsafe acts;
    the arm is TEMPORARILY_REJECTED with the EVENT commander_arm_denied_resolve_failures
    (id 1<<24 | 133277) only, no STATUSTEXT until a MAV_TYPE_GCS heartbeat was heard
    (STATUSTEXT.hpp)."""
    link = px4(sih)
    link.run(0.1)
    assert link.ack(SET_MODE, *PX4_OFFBOARD)[0].result == M.MAV_RESULT_ACCEPTED
    link.run(2.0)
    assert link.core.autopilot.mode.name == "OFFBOARD"
    msgs = link.command(ARM, 1) + link.run(0.002)  # the EVENT goes out with the step
    assert of(msgs, "COMMAND_ACK")[0].result == M.MAV_RESULT_TEMPORARILY_REJECTED
    assert events(msgs) == [(1 << 24) | 133277]
    assert of(msgs, "STATUSTEXT") == []
    if os.path.exists(EVENTS_JSON):  # decoded with PX4's own metadata
        text = describe_event_message(of(msgs, "UNKNOWN_410")[0], EventCatalog.load(EVENTS_JSON))
        assert text == (
            "critical: [px4/commander_arm_denied_resolve_failures] "
            "Arming denied: Resolve system health failures first"
        )
    link.send(link.tx.heartbeat_encode(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0))
    msgs = link.command(ARM, 1) + link.run(0.002)
    assert [m.text for m in of(msgs, "STATUSTEXT")] == ["Arming denied: no offboard signal"]
    assert len(events(msgs)) == 1
    # armed, a lost stream is the offboard failsafe as before
    link.run(0.1, lambda: link.attitude(thrust=0.0))
    assert link.ack(ARM, 1)[0].result == M.MAV_RESULT_ACCEPTED
    link.run(1.1)
    assert link.core.autopilot.mode.name == "AUTO.LOITER"


def _px4_land(link: Link, hover: float) -> float:
    """Arm in OFFBOARD, climb 1 s, descend to the ground, cut the thrust; the time [s]."""
    link.run(0.2, lambda: link.attitude(thrust=0.0))
    link.ack(SET_MODE, *PX4_OFFBOARD)
    assert link.ack(ARM, 1)[0].result == M.MAV_RESULT_ACCEPTED
    link.run(1.0, lambda: link.attitude(thrust=hover * 1.3))
    assert not link.core.plant.landed
    link.run(0.6, lambda: link.attitude(thrust=hover * 0.85))
    for _ in range(400):
        link.run(0.05, lambda: link.attitude(thrust=hover * 0.85))
        if link.core.plant.landed:
            break
    assert link.core.plant.landed
    return link.core.t_s


def test_px4_disarm_refused_until_the_land_detector_says_landed(sih):
    """Three stages of LNDMC_TRIG_TIME / 3 x 3 (no distance sensor) = 3 s after touchdown
    with low thrust: disarm TEMPORARILY_REJECTED with EVENT commander_disarm_denied_not_landed
    at +2.8 s, ACCEPTED at +3.1 s (SIH ULog: +1, +2, +3 s)."""
    link = px4(sih)
    hover = link.core.autopilot.true_hover_thrust()
    t_down = _px4_land(link, hover)
    assert link.core.autopilot.commander.land_detector.landed is False  # touched, not yet detected
    link.run(2.8 - (link.core.t_s - t_down), lambda: link.attitude(thrust=0.0))
    msgs = link.command(ARM, 0) + link.run(0.002)
    assert of(msgs, "COMMAND_ACK")[0].result == M.MAV_RESULT_TEMPORARILY_REJECTED
    assert events(msgs) == [(1 << 24) | 9091509]
    ext = of(link.run(0.3, lambda: link.attitude(thrust=0.0)), "EXTENDED_SYS_STATE")
    assert ext[-1].landed_state == M.MAV_LANDED_STATE_ON_GROUND
    assert link.ack(ARM, 0)[0].result == M.MAV_RESULT_ACCEPTED


def test_px4_takeoff_detected_at_lift_off(sih):
    """The land detector leaves 'landed' as soon as the vehicle leaves the ground."""
    link = px4(sih)
    hover = link.core.autopilot.true_hover_thrust()
    link.run(0.2, lambda: link.attitude(thrust=0.0))
    link.ack(SET_MODE, *PX4_OFFBOARD)
    link.ack(ARM, 1)
    assert link.core.autopilot.landed
    link.run(0.3, lambda: link.attitude(thrust=hover * 1.3))
    assert not link.core.plant.landed and not link.core.autopilot.landed


@pytest.mark.parametrize("thr_mdl_fac", [0.0, 0.5])
def test_px4_thrust_input_linear_when_thr_mdl_fac_matches_the_motor(paper, thr_mdl_fac):
    """FunctionMotors::updateValues inverts (1-f) c + f c^2: with SIM_THR_CURVE = THR_MDL_FAC
    (SIH: both 0) the collective force is u T_max."""
    core = VehicleCore(
        paper,
        scenario(position_m=[0.0, 0.0, 20.0]),
        firmware=True,
        params={"THR_MDL_FAC": thr_mdl_fac, "SIM_THR_CURVE": thr_mdl_fac},
    )
    link = Link(core)
    link.run(0.1, lambda: link.attitude(thrust=0.6))
    link.ack(SET_MODE, *PX4_OFFBOARD)
    link.ack(ARM, 1)
    link.run(0.5, lambda: link.attitude(thrust=0.6))
    f, _ = core.plant.wrench_flu()
    assert f[2] / paper.max_thrust_n == pytest.approx(0.6, rel=2e-3)


def test_px4_thr_mdl_fac_the_motor_lacks_bends_the_thrust(sih):
    """THR_MDL_FAC 0.5 on SIH's linear motor (SIM_THR_CURVE 0): a rotor's 0.5 becomes
    (-(1-f) + sqrt((1-f)^2 + 4 f 0.5)) / 2f = 0.618 of its force, 0.25 -> 0.366."""
    core = VehicleCore(sih, scenario(), firmware=True, params={"THR_MDL_FAC": 0.5})
    fraction = core.autopilot.cascade.motor_force_fraction
    assert fraction(0.5) == pytest.approx(0.6180340, abs=1e-6)
    assert fraction(0.25) == pytest.approx(0.3660254, abs=1e-6)
    assert (fraction(0.0), fraction(1.0)) == (0.0, 1.0)
    assert thrust_curve(inverse_thrust_curve(0.3, 0.65), 0.65) == pytest.approx(0.3)


# -- ArduPilot ---------------------------------------------------------------------------------
def _ap_armed(link: Link, thrust: float) -> None:
    link.run(0.1)
    assert link.ack(SET_MODE, *AP_GUIDED_NOGPS)[0].result == M.MAV_RESULT_ACCEPTED
    link.run(0.1, lambda: link.attitude(thrust=thrust))
    assert link.ack(ARM, 1)[0].result == M.MAV_RESULT_ACCEPTED


def test_ardupilot_arming_delay_then_spool_up(sitl):
    """ARMING_DELAY_SEC 2 s of stopped motors after the ACK, then MOT_SPOOL_TIME 0.5 s of
    ramp (SITL: lift-off 3.06 s after the ACK with fly). High up: the rotor force only."""
    link = ardupilot(sitl, position_m=[0.0, 0.0, 200.0])
    _ap_armed(link, 0.6)
    t_arm = link.core.t_s
    thrust = []
    for _ in range(300):
        link.run(0.01, lambda: link.attitude(thrust=0.6))
        thrust.append((link.core.t_s - t_arm, link.core.plant.wrench_flu()[0][2]))
    full = 0.6 * sitl.max_thrust_n
    assert max(f for t, f in thrust if t < 1.99) == 0.0
    assert 0.3 * full < next(f for t, f in thrust if t >= 2.25) < 0.7 * full
    after = [f for t, f in thrust if t >= 2.52]
    assert after == pytest.approx([full] * len(after), rel=1e-3)


def test_ardupilot_thrust_linearised_and_angle_boost(sitl):
    """MOT_THST_EXPO 0.65 inverted on SITL's propExpo 0.65 motor: u = T / T_max; tilted 30
    deg, ATC_ANGLE_BOOST divides by cos 30 deg (get_throttle_boosted): 0.39 -> 0.4503."""
    link = ardupilot(sitl, position_m=[0.0, 0.0, 200.0])  # falls through the arming delay
    _ap_armed(link, 0.39)
    link.run(3.0, lambda: link.attitude(thrust=0.39))
    f, _ = link.core.plant.wrench_flu()
    assert f[2] / sitl.max_thrust_n == pytest.approx(0.39, rel=3e-3)
    q30 = (math.cos(math.radians(15.0)), math.sin(math.radians(15.0)), 0.0, 0.0)
    link.run(1.0, lambda: link.attitude(q=q30, thrust=0.39))
    f, _ = link.core.plant.wrench_flu()
    assert f[2] / sitl.max_thrust_n == pytest.approx(0.39 / math.cos(math.radians(30.0)), rel=0.01)


def test_ardupilot_odometry_refused_and_not_streamed(sitl):
    """No ap_message for ODOMETRY (GCS_Common.cpp): SET_MESSAGE_INTERVAL and REQUEST_MESSAGE
    DENIED, none sent; without --firmware both are ACCEPTED."""
    link = ardupilot(sitl)
    assert link.ack(MSG_INTERVAL, M.MAVLINK_MSG_ID_ODOMETRY, 10000)[0].result == M.MAV_RESULT_DENIED
    assert link.ack(512, M.MAVLINK_MSG_ID_ODOMETRY)[0].result == M.MAV_RESULT_DENIED
    assert of(link.run(1.0), "ODOMETRY") == []
    plain = Link(VehicleCore(sitl, scenario(), personality="ardupilot"))
    ack = plain.ack(MSG_INTERVAL, M.MAVLINK_MSG_ID_ODOMETRY, 10000)[0]
    assert ack.result == M.MAV_RESULT_ACCEPTED


def test_ardupilot_guided_nogps_ignores_position_targets(sitl):
    """mode_guided_nogps.cpp runs angle control only: a position target is ignored."""
    link = ardupilot(sitl)
    link.run(0.1)
    link.ack(SET_MODE, *AP_GUIDED_NOGPS)
    ignored = link.core.counters.ignored
    link.send(
        link.tx.set_position_target_local_ned_encode(
            0, 1, 1, M.MAV_FRAME_LOCAL_NED, 0b110111111000, 1.0, 0.0, -2.0, *[0.0] * 8
        )
    )
    assert link.core.counters.ignored == ignored + 1


def test_ardupilot_disarm_refused_until_landed_one_second(sitl):
    """land_detector.cpp: throttle at its lower limit and the 1 Hz-filtered acceleration
    below 1 m/s^2 for 1 s: the MAVLink disarm is FAILED 0.3 s after touchdown
    (AP_Arming_Copter::disarm), ACCEPTED 1.8 s after."""
    link = ardupilot(sitl)
    _ap_armed(link, 0.5)
    link.run(3.0, lambda: link.attitude(thrust=0.5))
    assert not link.core.plant.landed
    for _ in range(400):
        link.run(0.05, lambda: link.attitude(thrust=0.37))
        if link.core.plant.landed:
            break
    assert link.core.plant.landed
    link.run(0.3, lambda: link.attitude(thrust=0.0))
    assert link.ack(ARM, 0)[0].result == M.MAV_RESULT_FAILED
    link.run(1.5, lambda: link.attitude(thrust=0.0))  # the impact's 1 Hz-filtered accel, 1 s
    assert link.ack(ARM, 0)[0].result == M.MAV_RESULT_ACCEPTED


def test_ardupilot_gcs_failsafe_lands_after_fs_gcs_timeout(sitl):
    """FS_GCS_ENABLE 5: no HEARTBEAT of MAV_GCS_SYSID 255 for FS_GCS_TIMEOUT 5 s -> LAND
    (custom mode 9) at 5 s, not at 4.9 s (events.cpp failsafe_gcs_check)."""
    link = ardupilot(sitl, position_m=[0.0, 0.0, 100.0])
    link.send(link.tx.param_set_encode(1, 1, b"FS_GCS_ENABLE", 5, M.MAV_PARAM_TYPE_INT8))
    _ap_armed(link, 0.39)
    link.send(link.tx.heartbeat_encode(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0))
    t_hb = link.core.t_s
    link.run(4.9 - (link.core.t_s - t_hb), lambda: link.attitude(thrust=0.39))
    assert link.core.autopilot.mode.custom_mode == 20
    link.run(0.2, lambda: link.attitude(thrust=0.39))
    assert link.core.autopilot.mode.custom_mode == 9


def test_estimator_velocity_error_statistics():
    """PX4 SIH's EKF2 velocity error: 0.25 m/s horizontally (docs/firmware.md: 0.2-0.6 m/s
    for seconds), smooth (derivative about 0.2 m/s^2 RMS at 125 Hz), same seed same series."""
    spec = ESTIMATE_ERRORS[SimPersonality.PX4]
    err = EstimateError(spec, 3)
    x = np.array([err.at(k * 0.008).copy() for k in range(1, 100_000)])[2000:]
    assert x.std(axis=0) == pytest.approx([0.25, 0.25, 0.05], rel=0.15)
    assert np.diff(x[:, 0]).std() / 0.008 < 0.3
    again = EstimateError(spec, 3)
    assert np.array_equal(again.at(0.008), EstimateError(spec, 3).at(0.008))


def test_sih_motor_lags_the_force_by_sim_mot_tau(paper):
    """SIH's motor is a first-order lag of the force (SIH_T_TAU 0.05 s): with the plant's
    rotor-speed lag off (configs/scenarios/px4_sih.yaml) and SIM_MOT_TAU 0.05, after a
    thrust step 0.5 -> 0.7 what is left of the step shrinks by 1/e every 0.05 s."""
    sc = scenario(position_m=[0.0, 0.0, 50.0]).model_copy(update={"motor_time_constant_s": 0.0})
    core = VehicleCore(paper, sc, firmware=True, params={"SIM_MOT_TAU": 0.05})
    link = Link(core)
    link.run(0.1, lambda: link.attitude(thrust=0.5))
    link.ack(SET_MODE, *PX4_OFFBOARD)
    link.ack(ARM, 1)
    link.run(0.5, lambda: link.attitude(thrust=0.5))
    assert core.plant.wrench_flu()[0][2] / paper.max_thrust_n == pytest.approx(0.5, rel=2e-3)
    left = []
    for _ in range(3):
        link.run(0.05, lambda: link.attitude(thrust=0.7))
        left.append(0.7 - core.plant.wrench_flu()[0][2] / paper.max_thrust_n)
    assert 0.07 < left[0] < 0.1  # 0.2 / e = 0.074, and the few ms before the setpoint acts
    assert left[1] / left[0] == pytest.approx(math.exp(-1.0), rel=0.03)
    assert left[2] / left[1] == pytest.approx(math.exp(-1.0), rel=0.03)


def _roll(q) -> float:
    w, x, y, z = q
    return math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))


def test_ardupilot_rate_input_is_integrated_into_an_attitude_target(sitl):
    """GUIDED_NOGPS body rates reach input_rate_bf_roll_pitch_yaw (mode_guided.cpp): the
    rate integrates into ArduPilot's attitude target, which the angle P ATC_ANG_RLL_P 4.5
    holds; relaxed to the attitude on the ground. Without --firmware the rates go straight
    to the rate loop and the target is the attitude itself."""
    rates_only = 128  # ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE
    link = ardupilot(sitl)
    _ap_armed(link, 0.0)
    link.run(0.5, lambda: link.attitude(thrust=0.0, mask=rates_only, rates=(0.3, 0.0, 0.0)))
    ap = link.core.autopilot
    # relaxed while landed
    assert ap.landed and ap.cascade.q_enu_flu_sp == ap.commander.est.q_enu_flu
    assert link.param("ATC_ANG_RLL_P")[0].param_value == pytest.approx(4.5)
    for firmware in (True, False):
        core = VehicleCore(
            sitl,
            scenario(position_m=[0.0, 0.0, 200.0]),
            personality="ardupilot",
            firmware=firmware,
            params={"GUID_OPTIONS": 8},
        )
        air = Link(core)
        _ap_armed(air, 0.39)

        def send(rates, mask=rates_only, air=air):
            return lambda: air.attitude(thrust=0.39, mask=mask, rates=rates)

        air.run(3.0, send((0.0, 0.0, 0.0), mask=7))
        roll0 = _roll(core.autopilot.commander.est.q_enu_flu)
        air.run(0.5, send((0.3, 0.0, 0.0)))
        air.run(1.0, send((0.0, 0.0, 0.0)))
        ap = core.autopilot
        if firmware:
            # 0.3 rad/s for 0.5 s: the ATC_ACC_R_MAX slew loses on the way up what it
            # gains on the way down
            assert _roll(ap.cascade.q_enu_flu_sp) - roll0 == pytest.approx(0.15, abs=1e-3)
            roll_sp = _roll(ap.cascade.q_enu_flu_sp)
            assert _roll(ap.commander.est.q_enu_flu) == pytest.approx(roll_sp, abs=0.005)
        else:
            assert ap.cascade.q_enu_flu_sp == ap.commander.est.q_enu_flu


def _event_sequences(msgs) -> list[int]:
    """The sequence numbers of the EVENT (410) frames among ``msgs``."""
    return [int.from_bytes(bytes(m.get_msgbuf())[18:20], "little") for m in of(msgs, "UNKNOWN_410")]


def test_px4_events_protocol_current_sequence_and_replay(sih):
    """mavlink_events.cpp: CURRENT_EVENT_SEQUENCE every 3 s (RESET while none was sent, then
    the latest sequence); REQUEST_EVENT is answered per sequence with the EVENT still held
    or RESPONSE_EVENT_ERROR (UNAVAILABLE, oldest available after it). Decoded with fly's
    own event_replay helpers: each side's copy of the layouts checks the other's."""
    link = px4(sih)
    msgs = link.run(3.1)
    currents = [current_sequence(m) for m in of(msgs, "UNKNOWN_411")]
    assert len(currents) == 2 and all(flags == 1 for _, flags in currents)  # t 0 and 3 s
    assert link.ack(SET_MODE, *PX4_OFFBOARD)[0].result == M.MAV_RESULT_ACCEPTED
    sent = []
    for _ in range(3):  # three refusals without setpoints: events 0, 1, 2
        sent += link.command(ARM, 1) + link.run(0.01)
    assert _event_sequences(sent) == [0, 1, 2]
    msgs = link.run(3.0)
    assert [current_sequence(m) for m in of(msgs, "UNKNOWN_411")] == [(2, 0)]
    link.send(RequestEvent(1, 3, 1, 1))
    replies = link.pump() + link.run(0.002)
    assert _event_sequences(replies) == [1, 2]
    errors_ = [
        struct.unpack("<HHBBB", frame_payload(bytes(m.get_msgbuf()), 7, 77, "RESPONSE_EVENT_ERROR"))
        for m in of(replies, "UNKNOWN_413")
    ]  # MAVLink 2 drops the payload's trailing zeros: frame_payload pads them back
    # sequence 3 never sent; the nearest held after it, wrapping (get_oldest_sequence_after):
    # 0; to us; UNAVAILABLE
    assert errors_ == [(3, 0, 255, 190, 0)]
    link.send(RequestEvent(0, 0, 2, 1))  # addressed to system 2: ignored
    assert of(link.pump() + link.run(0.002), "UNKNOWN_410") == []
