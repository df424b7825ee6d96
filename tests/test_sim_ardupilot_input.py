"""ArduCopter's attitude and body-rate inputs (sim/autopilot/ardupilot_input.py) against
the arithmetic of AC_AttitudeControl's input_rate_bf_roll_pitch_yaw, input_quaternion and
attitude_controller_run_quat."""

from __future__ import annotations

import math

import pytest

from mcopter_sim.autopilot.ardupilot_input import (
    AttitudeTarget,
    InputShaping,
    _turn,
    sqrt_controller,
)
from mcopter_sim.autopilot.attitude_control import AttitudeGains

GAINS = AttitudeGains(p=(4.5, 4.5, 4.5), yaw_weight=1.0)
SHAPING = InputShaping()  # ATC_ACC_R_MAX 1100 deg/s^2, ATC_INPUT_TC 0.15 s, FF_ENAB 1
LEVEL = (1.0, 0.0, 0.0, 0.0)
DT = 0.0025  # ArduCopter's 400 Hz loop [s]


def _roll(q) -> float:
    w, x, y, z = q
    return math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))


def _run(step, seconds, follow: bool):
    """Apply ``step(target, q)`` for ``seconds``; the vehicle stays level or follows."""
    target, q = AttitudeTarget.relaxed(LEVEL), LEVEL
    w_sp = (0.0, 0.0, 0.0)
    for _ in range(round(seconds / DT)):
        target, w_sp = step(target, q)
        if follow:
            q = _turn(q, w_sp, DT)
    return target, w_sp, q


def _rates(w):
    return lambda target, q: target.rate_input(w, q, GAINS, SHAPING, DT)


#: attitude_command_model's time constant for a rate input in GUIDED: ten loop periods [s]
RATE_TC_S = 10 * DT
#: its jerk limit [rad/s^3]: ATC_ACC_R_MAX / RATE_TC_S
JERK = math.radians(1100.0) / RATE_TC_S


def test_first_tick_is_limited_by_the_angular_jerk():
    """attitude_command_model from rest: the acceleration rises at most JERK dt per tick, so
    the first target rate is JERK dt^2 (4.8 mrad/s), not the input (the slew of the older
    input_shaping_ang_vel gave ATC_ACC_R_MAX dt = 48 mrad/s)."""
    target, w_sp = AttitudeTarget.relaxed(LEVEL).rate_input((1.0, 0, 0), LEVEL, GAINS, SHAPING, DT)
    assert target.a_target_flu_rad_s2[0] == pytest.approx(JERK * DT)
    assert target.w_target_flu_rad_s[0] == pytest.approx(JERK * DT * DT)
    assert w_sp[0] == pytest.approx(JERK * DT * DT)  # no angle error yet: feedforward only


def test_a_vehicle_that_does_not_turn_is_pulled_towards_the_integrated_rate_input():
    """Level vehicle, 0.5 rad/s roll input for 0.2 s: the target rate has reached the input
    (first order of RATE_TC_S behind a jerk ramp), the target rolled by the input's
    integral 30-40 ms late, and the setpoint is that angle times ATC_ANG_RLL_P on top of
    the fed-forward rate."""
    w_in, seconds = 0.5, 0.2
    target, w_sp, _ = _run(_rates((w_in, 0.0, 0.0)), seconds, follow=False)
    angle = _roll(target.q_target_enu_flu)
    assert target.w_target_flu_rad_s[0] == pytest.approx(w_in, rel=0.01)
    assert 0.030 < seconds - angle / w_in < 0.040  # 34 ms: RATE_TC_S and the jerk ramp
    assert w_sp[0] == pytest.approx(w_in + 4.5 * angle, rel=0.02)  # 0.87 rad/s
    assert abs(w_sp[1]) < 1e-9 and abs(w_sp[2]) < 1e-9


def test_a_vehicle_that_follows_gets_the_rate_input_back():
    """The vehicle turns as asked: the setpoint returns to the input, and the roll is the
    input's integral less the command model's 34 ms lag."""
    _, w_sp, q = _run(_rates((0.3, -0.2, 0.1)), 0.5, follow=True)
    assert w_sp == pytest.approx((0.3, -0.2, 0.1), abs=1e-3)
    assert _roll(q) == pytest.approx(0.3 * (0.5 - 0.034), abs=0.003)


def test_a_quaternion_input_is_shaped_by_atc_input_tc():
    """A 0.1 rad roll step: the target approaches it as two first orders of ATC_INPUT_TC
    in series, 1 - (1 + t / tc) exp(-t / tc) (0.264 at tc, 0.908 at 4 tc), a little later
    for the jerk-limited start; the vehicle that follows the setpoint is on the target."""
    q_in = (math.cos(0.05), math.sin(0.05), 0.0, 0.0)

    def step(target, q):
        return target.quaternion_input(q_in, (0.0, 0.0, 0.0), q, GAINS, SHAPING, DT)

    for seconds, lo, hi in ((0.15, 0.020, 0.0264), (0.6, 0.088, 0.0908)):
        target, _, q = _run(step, seconds, follow=True)
        assert lo < _roll(target.q_target_enu_flu) < hi
        assert _roll(q) == pytest.approx(_roll(target.q_target_enu_flu), abs=1e-3)


def test_a_turning_quaternion_input_is_followed_two_input_time_constants_late():
    """A quaternion input rolling at 0.5 rad/s for 2 s: the target (and the vehicle that
    follows it) is 2 ATC_INPUT_TC = 0.30 s behind, as ArduCopter SITL's ATT.DesRoll is
    behind fly's quaternion (0.305 s, docs/firmware.md)."""
    rate, target, q = 0.5, AttitudeTarget.relaxed(LEVEL), LEVEL
    for i in range(1, round(2.0 / DT) + 1):
        half = 0.5 * rate * i * DT
        q_in = (math.cos(half), math.sin(half), 0.0, 0.0)
        target, w_sp = target.quaternion_input(q_in, (0.0, 0.0, 0.0), q, GAINS, SHAPING, DT)
        q = _turn(q, w_sp, DT)
    assert (2.0 * rate - _roll(target.q_target_enu_flu)) / rate == pytest.approx(0.30, abs=0.005)
    assert (2.0 * rate - _roll(q)) / rate == pytest.approx(0.30, abs=0.01)


def test_a_quaternion_input_is_turned_on_by_its_rate_until_the_next_one():
    """The same quaternion with a fed-forward roll rate of 0.4 rad/s, held 0.5 s: ArduCopter
    turns the input it holds by that rate every tick (input_quaternion), so the target
    heads for 0.2 rad; a new quaternion replaces the turned one."""
    target, q = AttitudeTarget.relaxed(LEVEL), LEVEL
    for _ in range(round(0.5 / DT)):
        target, w_sp = target.quaternion_input(LEVEL, (0.4, 0.0, 0.0), q, GAINS, SHAPING, DT)
        q = _turn(q, w_sp, DT)
    assert _roll(target.q_desired_enu_flu) == pytest.approx(0.2, abs=1e-6)
    assert target.q_input_enu_flu == LEVEL
    fresh = (math.cos(0.05), math.sin(0.05), 0.0, 0.0)
    target, _ = target.quaternion_input(fresh, (0.0, 0.0, 0.0), q, GAINS, SHAPING, DT)
    assert target.q_desired_enu_flu == fresh


def test_without_feedforward_the_target_is_the_input():
    shaping = InputShaping(feedforward=False)
    target, w_sp = AttitudeTarget.relaxed(LEVEL).rate_input((1.0, 0, 0), LEVEL, GAINS, shaping, DT)
    assert target.w_target_flu_rad_s == (0.0, 0.0, 0.0)
    assert w_sp[0] == pytest.approx(4.5 * 1.0 * DT, rel=1e-6)  # P times the target's turn
    q_in = (math.cos(0.05), math.sin(0.05), 0.0, 0.0)
    target, w_sp = target.quaternion_input(q_in, (0.0, 0.0, 0.0), LEVEL, GAINS, shaping, DT)
    assert target.q_target_enu_flu == q_in
    assert w_sp[0] == pytest.approx(4.5 * 0.1, rel=1e-3)


def test_relaxed_target_is_the_attitude():
    q = (math.cos(0.1), math.sin(0.1), 0.0, 0.0)
    target = AttitudeTarget.relaxed(q)
    assert target.q_target_enu_flu == q and target.w_target_flu_rad_s == (0.0, 0.0, 0.0)
    _, w_sp = target.rate_input((0.0, 0.0, 0.0), q, GAINS, SHAPING, DT)
    assert w_sp == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)


def test_sqrt_controller_is_linear_then_a_square_root():
    """AP_Math sqrt_controller: P 4.5, deceleration 2.094 rad/s^2 (yaw: ATC_ACC_Y_MAX 270
    deg/s^2 halved, within [10, 120] deg/s^2): linear to 0.103 rad, 1.75 rad/s at 45 deg
    instead of 3.53 for P alone; never more than the error in one step."""
    decel = math.radians(120.0)
    assert sqrt_controller(0.05, 4.5, decel, 0.0) == pytest.approx(0.225)
    at_45 = sqrt_controller(math.radians(45.0), 4.5, decel, 0.0)
    assert at_45 == pytest.approx(math.sqrt(2 * decel * (math.radians(45) - decel / 40.5)))
    assert 1.7 < at_45 < 1.8
    assert sqrt_controller(-math.radians(45.0), 4.5, decel, 0.0) == pytest.approx(-at_45)
    assert sqrt_controller(1e-4, 1000.0, 0.0, DT) == pytest.approx(1e-4 / DT)  # not 0.1


def test_a_heading_error_beyond_45_deg_drags_the_target():
    """A 95 deg heading step (the SITL boots at heading 353 deg, a mission asks yaw 0): the
    target is held 45 deg ahead of the vehicle and the yaw rate asked is the square root's
    1.75 rad/s, not 4.5 x 1.66 rad."""
    yaw = math.radians(95.0)
    q_in = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
    shaping = InputShaping(feedforward=False)
    target, w_sp = AttitudeTarget.relaxed(LEVEL).quaternion_input(
        q_in, (0.0, 0.0, 0.0), LEVEL, GAINS, shaping, DT
    )
    w, _, _, z = target.q_target_enu_flu
    assert 2.0 * math.atan2(z, w) == pytest.approx(math.radians(45.0), abs=1e-9)
    assert w_sp[2] == pytest.approx(sqrt_controller(math.radians(45.0), 4.5, math.radians(120), DT))
    assert abs(w_sp[0]) < 1e-9 and abs(w_sp[1]) < 1e-9
