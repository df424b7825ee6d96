"""ArduCopter's attitude and body-rate inputs: both steer an attitude target it integrates.

ArduCopter's GUIDED_NOGPS hands a SET_ATTITUDE_TARGET to ``AC_AttitudeControl``
(ArduCopter/mode_guided.cpp, ``angle_control_run``; libraries/AC_AttitudeControl/
AC_AttitudeControl.cpp): a quaternion to ``input_quaternion``, body rates without one to
``input_rate_bf_roll_pitch_yaw``. With ATC_RATE_FF_ENAB 1 (its default) neither reaches the
rate loop directly. ArduPilot keeps an attitude target ``q_t`` and a target rate ``w_t``:

1. the target is turned by the previous ``w_t`` (``update_attitude_target``);
2. ``w_t`` follows the input through ``attitude_command_model`` (ArduPilot master since
   2026, the SITL's 4.8.0-dev: ``input_quaternion``, ``input_rate_bf_roll_pitch_yaw_rads``;
   AP_Math control.cpp ``shape_pos_vel_accel``), per body axis with ``k = 1 / tc`` and the
   jerk limit ``j = ATC_ACC_*_MAX / tc`` (:func:`_command_model`): the correction rate
   ``c = sqrt_controller(e, k, ATC_ACC_*_MAX) + sqrt_controller_accel(...) / k`` on the
   angle error ``e`` (``k e - (w_t - w_in)`` while closing in), the acceleration asked
   ``k (w_in + c - w_t)`` within +-ATC_ACC_*_MAX and reached at most at the jerk ``j``,
   then ``w_t += a dt``. A quaternion input is an angle error ``e`` (the rotation vector
   from ``q_t`` to the input) with ``w_in = 0`` and ``tc`` = ATC_INPUT_TC in roll and
   pitch, so the target is two first orders of ATC_INPUT_TC behind it (a ramp lags by
   2 ATC_INPUT_TC = 0.30 s: the SITL's ATT.DesRoll lags fly's quaternion by 0.305 s);
   the input is turned on by its fed-forward body rate every tick until the next one
   arrives. A rate input is ``w_in`` with ``e = 0``; ``tc`` is ten loop periods there and in
   yaw (25 ms at 400 Hz: the Acro rate time constants ``_rate_rp_tc``, ``_rate_y_tc`` are 0
   in GUIDED), so the target rate lags a rate input by about 34 ms;
3. the rate loop's setpoint is ``sqrt_controller(e, P) + R(q^-1 q_t) w_t``
   (``attitude_controller_run_quat``): the error ``e`` from the attitude ``q`` to the
   target split into the thrust-vector tilt and the heading (``thrust_heading_rotation_
   angles``), the heading error held within 45 deg by dragging the target along
   (AC_ATTITUDE_YAW_MAX_ERROR_ANGLE), each axis through the angle P gains
   ATC_ANG_{RLL,PIT,YAW}_P, linear up to ``D / P^2`` and a square root beyond, with ``D``
   half the axis' acceleration limit within [40, 720] deg/s^2 (roll, pitch) and
   [10, 120] deg/s^2 (yaw) (``update_ang_vel_target_from_att_error``); plus the target
   rate rotated into the body;
So the quaternion input reaches the vehicle through a second-order shaper of ATC_INPUT_TC
(0.15 s) before the angle loop, and a rate input that the vehicle lags is pulled back to
where its integral says the vehicle should be: ArduPilot adds an integral of the rate
error to whatever the companion's law does; a large heading error is corrected at most
as fast as the square root allows (1.75 rad/s at 45 deg with the defaults). With
ATC_RATE_FF_ENAB 0 the target is the input quaternion, or turns by the input rate, and
no rate is fed forward. While landed ArduCopter
relaxes the target to the attitude (``zero_throttle_and_relax_ac``): :meth:`relaxed`.

Frames: world ENU, body FLU, as the rest of the cascade (quaternions ``q_enu_flu``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from . import quat
from .attitude_control import AttitudeGains
from .quat import Quat, Vec

ZERO3: Vec = (0.0, 0.0, 0.0)
#: AC_AttitudeControl.h: the heading error held at most (AC_ATTITUDE_YAW_MAX_ERROR_ANGLE)
YAW_MAX_ERROR_RAD = math.radians(45.0)
#: the angle controller's deceleration bounds [rad/s^2], roll/pitch and yaw
#: (AC_ATTITUDE_ACCEL_{RP,Y}_CONTROLLER_{MIN,MAX}_RADSS)
RP_DECEL_RAD_S2 = (math.radians(40.0), math.radians(720.0))
Y_DECEL_RAD_S2 = (math.radians(10.0), math.radians(120.0))


@dataclass(frozen=True, slots=True)
class InputShaping:
    """ArduCopter's input settings: angular acceleration limits [rad/s^2] per body axis
    (ATC_ACC_R_MAX, ATC_ACC_P_MAX, ATC_ACC_Y_MAX; 0 = none), the quaternion input's time
    constant ATC_INPUT_TC [s] and ATC_RATE_FF_ENAB."""

    accel_max_rad_s2: Vec = (math.radians(1100.0), math.radians(1100.0), math.radians(270.0))
    input_tc_s: float = 0.15
    feedforward: bool = True


@dataclass(frozen=True, slots=True)
class AttitudeTarget:
    """What ArduCopter keeps between inputs: the attitude target ``q_target_enu_flu``, its
    rate ``w_target_flu_rad_s`` [rad/s] and acceleration ``a_target_flu_rad_s2``
    [rad/s^2] (body FLU), and the last quaternion input ``q_input_enu_flu`` as received and
    as turned on by its fed-forward rate since (``q_desired_enu_flu``)."""

    q_target_enu_flu: Quat
    w_target_flu_rad_s: Vec = ZERO3
    a_target_flu_rad_s2: Vec = ZERO3
    q_input_enu_flu: Quat | None = None
    q_desired_enu_flu: Quat | None = None

    @classmethod
    def relaxed(cls, q_enu_flu: Quat) -> AttitudeTarget:
        """The target moved to the attitude, rates zeroed (``reset_target_and_rate``)."""
        return cls(q_enu_flu)

    def rate_input(
        self, w_input_flu_rad_s: Vec, q_enu_flu: Quat, gains: AttitudeGains,
        shaping: InputShaping, dt_s: float,
    ) -> tuple[AttitudeTarget, Vec]:  # fmt: skip
        """A body-rate input (``input_rate_bf_roll_pitch_yaw_rads``): the next target and
        the rate loop's setpoint FLU [rad/s]."""
        if not shaping.feedforward:
            q_next = _turn(self.q_target_enu_flu, w_input_flu_rad_s, dt_s)
            q_next, w_sp = _correction(q_next, q_enu_flu, gains, shaping, dt_s)
            return AttitudeTarget(q_next), w_sp
        q_t = _turn(self.q_target_enu_flu, self.w_target_flu_rad_s, dt_s)
        args = (q_enu_flu, gains, shaping, dt_s)
        return self._shaped(q_t, ZERO3, w_input_flu_rad_s, ZERO3, *args)  # Acro's tc: 0

    def quaternion_input(
        self, q_input_enu_flu: Quat, w_ff_flu_rad_s: Vec, q_enu_flu: Quat,
        gains: AttitudeGains, shaping: InputShaping, dt_s: float,
    ) -> tuple[AttitudeTarget, Vec]:  # fmt: skip
        """A quaternion input with its fed-forward body rate (``input_quaternion``): the
        next target and the rate loop's setpoint FLU [rad/s]. A quaternion equal to the
        last one is taken as the same input (kept turning by its rate): the cascade is
        stepped every tick, not per message."""
        if not shaping.feedforward:
            q_next, w_sp = _correction(q_input_enu_flu, q_enu_flu, gains, shaping, dt_s)
            return AttitudeTarget(q_next, w_ff_flu_rad_s), w_sp
        desired = self.q_desired_enu_flu
        if desired is None or self.q_input_enu_flu != q_input_enu_flu:  # a new input
            desired = q_input_enu_flu
        q_t = _turn(self.q_target_enu_flu, self.w_target_flu_rad_s, dt_s)
        error = _rotation_vector(quat.mul(quat.conj(q_t), desired))
        tc = shaping.input_tc_s
        tcs = (tc, tc, 0.0)  # yaw: _rate_y_tc, 0 in GUIDED
        nxt, w_sp = self._shaped(q_t, error, ZERO3, tcs, q_enu_flu, gains, shaping, dt_s)
        turned = _turn(desired, w_ff_flu_rad_s, dt_s)
        return replace(nxt, q_input_enu_flu=q_input_enu_flu, q_desired_enu_flu=turned), w_sp

    def _shaped(
        self, q_t: Quat, error: Vec, w_input: Vec, tcs: Vec, q_enu_flu: Quat,
        gains: AttitudeGains, shaping: InputShaping, dt_s: float,
    ) -> tuple[AttitudeTarget, Vec]:  # fmt: skip
        """Steps 2-3 of the module docstring from the turned target ``q_t`` (step 1): its
        rate shaped towards the angle ``error`` [rad] and rate ``w_input`` [rad/s] per body
        axis with the time constants ``tcs`` [s] (0: ten loop periods), and the rate loop's
        setpoint."""
        w_o, a_o = self.w_target_flu_rad_s, self.a_target_flu_rad_s2
        a_max = shaping.accel_max_rad_s2
        shaped = [
            _command_model(error[k], w_input[k], w_o[k], a_o[k], a_max[k], tcs[k], dt_s)
            for k in range(3)
        ]
        w_t = (shaped[0][0], shaped[1][0], shaped[2][0])
        a_t = (shaped[0][1], shaped[1][1], shaped[2][1])
        q_t, correction = _correction(q_t, q_enu_flu, gains, shaping, dt_s)
        ff = quat.rotate(quat.mul(quat.conj(q_enu_flu), q_t), w_t)
        w_sp = (correction[0] + ff[0], correction[1] + ff[1], correction[2] + ff[2])
        return AttitudeTarget(q_t, w_t, a_t), w_sp


def _correction(
    q_target: Quat, q_body: Quat, gains: AttitudeGains, shaping: InputShaping, dt_s: float
) -> tuple[Quat, Vec]:
    """The (possibly moved) target and the angle loop's body rate FLU [rad/s] towards it."""
    q_target, error = _thrust_heading_error(q_target, q_body)
    return q_target, _angle_correction(error, gains.p, shaping.accel_max_rad_s2, dt_s)


def _thrust_heading_error(q_target: Quat, q_body: Quat) -> tuple[Quat, Vec]:
    """The body-frame error [rad] from ``q_body`` to ``q_target``: the rotation that tilts
    the thrust axis onto the target's (x, y), then the heading left (z), held within
    YAW_MAX_ERROR_RAD by moving the target (``thrust_heading_rotation_angles``); returns
    the (possibly moved) target and the error."""
    z_body, z_target = quat.dcm_z(q_body), quat.dcm_z(q_target)
    cross = (
        z_body[1] * z_target[2] - z_body[2] * z_target[1],
        z_body[2] * z_target[0] - z_body[0] * z_target[2],
        z_body[0] * z_target[1] - z_body[1] * z_target[0],
    )
    dot = z_body[0] * z_target[0] + z_body[1] * z_target[1] + z_body[2] * z_target[2]
    angle = math.acos(min(max(dot, -1.0), 1.0))
    norm = math.sqrt(cross[0] ** 2 + cross[1] ** 2 + cross[2] ** 2)
    axis = quat.rotate(quat.conj(q_body), cross) if norm > 1e-9 and angle > 0.0 else ZERO3
    s = math.sin(0.5 * angle) / norm if norm > 1e-9 else 0.0
    tilt = (math.cos(0.5 * angle), axis[0] * s, axis[1] * s, axis[2] * s)
    heading = quat.mul(quat.conj(tilt), quat.mul(quat.conj(q_body), q_target))
    e_z = _rotation_vector(heading)[2]
    if abs(e_z) > YAW_MAX_ERROR_RAD:
        e_z = math.copysign(YAW_MAX_ERROR_RAD, e_z)
        half = 0.5 * e_z
        q_target = quat.mul(quat.mul(q_body, tilt), (math.cos(half), 0.0, 0.0, math.sin(half)))
    e_tilt = _rotation_vector(tilt)
    return q_target, (e_tilt[0], e_tilt[1], e_z)


def _angle_correction(error: Vec, p: Vec, accel_max: Vec, dt_s: float) -> Vec:
    """``update_ang_vel_target_from_att_error``: per axis ``sqrt_controller(e, P, D)``."""
    out = []
    for k, (e, gain, a) in enumerate(zip(error, p, accel_max, strict=True)):
        lo, hi = Y_DECEL_RAD_S2 if k == 2 else RP_DECEL_RAD_S2
        decel = min(max(0.5 * a, lo), hi) if a > 0.0 else 0.0
        out.append(sqrt_controller(e, gain, decel, dt_s))
    return (out[0], out[1], out[2])


def sqrt_controller(error: float, p: float, decel: float, dt_s: float) -> float:
    """ArduPilot's ``sqrt_controller`` (libraries/AP_Math/control.cpp): ``p error`` up to
    ``decel / p^2``, then ``sqrt(2 decel (|error| - decel / 2 p^2))``; never more than
    removes the error in one step."""
    if decel <= 0.0:
        rate = error * p
    elif p == 0.0:
        rate = math.copysign(math.sqrt(2.0 * decel * abs(error)), error)
    else:
        linear = decel / (p * p)
        if abs(error) > linear:
            rate = math.copysign(math.sqrt(2.0 * decel * (abs(error) - 0.5 * linear)), error)
        else:
            rate = error * p
    if dt_s > 0.0:
        return min(max(rate, -abs(error) / dt_s), abs(error) / dt_s)
    return rate


def _command_model(
    error: float, w_input: float, w: float, a: float, a_max: float, tc: float, dt_s: float
) -> tuple[float, float]:
    """``attitude_command_model`` on one axis (``shape_angle_vel_accel`` ->
    ``shape_pos_vel_accel``): the target rate ``w`` [rad/s] and acceleration ``a``
    [rad/s^2] one step on towards the angle ``error`` [rad] and the rate ``w_input``, with
    ``k = 1 / tc`` (ten loop periods where ``tc`` is 0), the acceleration within
    +-``a_max`` (1800 deg/s^2 where 0) and the jerk ``a_max / tc``."""
    a_max = a_max if a_max > 0.0 else math.radians(1800.0)
    tc = tc if tc > 0.0 else 10.0 * dt_s
    k, jerk = 1.0 / tc, a_max / tc
    closing = w - w_input
    correction = sqrt_controller(error, k, a_max, dt_s)
    correction += _sqrt_controller_accel(error, correction, closing, k, a_max) / k
    wanted = min(max((w_input + correction - w) * k, -a_max), a_max)
    a = a + min(max(wanted - a, -jerk * dt_s), jerk * dt_s)
    return w + a * dt_s, a


def _sqrt_controller_accel(error: float, rate: float, closing: float, p: float, d: float) -> float:
    """ArduPilot's ``sqrt_controller_accel``: the rate of change of ``sqrt_controller``'s
    output ``rate`` while the error closes at ``closing`` (0 when moving away): ``-p
    closing`` in its linear region, ``-(d / |rate|) closing`` beyond."""
    if not rate * closing > 0.0:
        return 0.0
    if abs(error) <= d / (p * p):
        return -p * closing
    return -(d / abs(rate)) * closing


def _turn(q: Quat, w_flu_rad_s: Vec, dt_s: float) -> Quat:
    """``q exp(w dt / 2)``: ``q`` turned by the body rate ``w`` for ``dt_s``."""
    wx, wy, wz = (c * dt_s for c in w_flu_rad_s)
    angle = math.sqrt(wx * wx + wy * wy + wz * wz)
    if angle < 1e-12:
        return q
    s = math.sin(0.5 * angle) / angle
    return quat.normalized(quat.mul(q, (math.cos(0.5 * angle), wx * s, wy * s, wz * s)))


def _rotation_vector(q: Quat) -> Vec:
    """The rotation vector [rad] of ``q`` (the shorter way round: ``to_axis_angle``)."""
    w, x, y, z = quat.canonical(q)
    s = math.sqrt(x * x + y * y + z * z)
    if s < 1e-12:
        return (2.0 * x, 2.0 * y, 2.0 * z)
    angle = 2.0 * math.atan2(s, w)
    return (x * angle / s, y * angle / s, z * angle / s)
