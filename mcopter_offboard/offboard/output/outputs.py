"""A controller :class:`~mcopter_offboard.control.interface.Setpoint` as a MAVLink message.

Output modes (``--output``):

- ``attitude``: SET_ATTITUDE_TARGET, type_mask 7 (body rates ignored): the law's desired
  attitude ``q_ned_frd`` + normalised thrust. PX4 and ArduPilot (GUIDED_NOGPS). The
  autopilot's own attitude loop follows it; with ``offboard.attitude_lead`` the setpoint is
  shaped so that the autopilot's proportional loop commands the rates form's body rates
  (:func:`lead_attitude`; off by default: it fights an autopilot whose attitude loop lags).
- ``rates``: SET_ATTITUDE_TARGET, type_mask 128 (attitude ignored): body rates FRD +
  normalised thrust. The rate command is the law's rate feedforward plus a proportional
  attitude loop, ``w = w_ff + K e`` with ``e`` the rotation vector of ``q^-1 q_d`` (body
  FLU) and K the autopilot's own attitude P gains (PX4 MC_*_P, ArduPilot ATC_ANG_*_P, read
  from the vehicle) unless ``offboard.attitude_gain`` sets them: the same attitude response
  as the attitude form, so one outer-loop design serves both. Where the autopilot's own
  angle loop decelerates (ArduPilot: ``sqrt_controller`` at half ATC_ACC_*_MAX), ``K e``
  takes the same shape (:func:`decelerated_correction`): ArduPilot integrates a rate input
  into its attitude target and slews its rate target at ATC_ACC_*_MAX, so a linear
  correction of a large error (the 95 deg heading error of the SITL's boot heading
  against a mission's yaw 0) asks for more than it can stop and rings. Clipped to the
  rate limit.
- ``thrust_torque`` and ``rotors``: see :mod:`~mcopter_offboard.offboard.output.actuators`.

The thrust sent by ``attitude`` and ``rates`` is the law's own collective thrust (not what
the rotor allocation leaves of it), normalised by the thrust model; with
``angle_boost_compensation`` (ArduPilot's ATC_ANGLE_BOOST, which divides the thrust by the
cosine of the measured tilt, AC_AttitudeControl_Multi::get_throttle_boosted) it is
multiplied by that cosine first, so the vehicle produces the law's thrust along body z.
The commanded tilt is clipped to ``safety.max_tilt_deg`` keeping the heading.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ... import frames
from ...config import AutopilotInterfaceConfig
from ...control.interface import Setpoint
from ..vehicle.autopilot import Personality, ardupilot_angle_decel_rad_s2
from ..vehicle.state import level_attitude, tilt_cos
from .thrust import ThrustModel

#: SET_ATTITUDE_TARGET type_mask bits.
MASK_IGNORE_RATES = 0b0000_0111
MASK_IGNORE_ATTITUDE = 0b1000_0000
NO_CONTROLS = np.full(8, np.nan)


@dataclass(frozen=True, slots=True)
class SentOutput:
    """What one cycle sent, for the log: normalised thrust, attitude, body rates (FLU),
    actuator controls (8 values, NaN where unused)."""

    thrust_norm: float
    q_enu_flu: np.ndarray
    w_flu: np.ndarray
    controls: np.ndarray


class Output(Protocol):
    """One output mode: builds the message of each kind of cycle."""

    mode: str
    #: whether the autopilot stabilises attitude (an open-loop level hold is possible)
    stabilised: bool

    def setpoint(
        self, sp: Setpoint, thrust_n: float, q_enu_flu: np.ndarray, time_ms: int
    ) -> tuple[object, SentOutput]:
        """The message for a controller setpoint with the safety-clipped thrust [N]."""

    def idle(self, yaw_enu_rad: float, time_ms: int) -> tuple[object, SentOutput]:
        """On the ground before take-off and after touchdown: level, no thrust."""

    def level_hold(
        self, yaw_enu_rad: float, thrust_norm: float, time_ms: int
    ) -> tuple[object, SentOutput]:
        """Open-loop hold without state: level attitude (or zero rates) and hover thrust."""


def clip_tilt(q_enu_flu: np.ndarray, max_tilt_rad: float) -> tuple[np.ndarray, bool]:
    """Limit the tilt of an attitude to ``max_tilt_rad`` keeping its heading.

    ``q = q_t q_h`` with ``q_t`` the smallest world rotation taking +z to the body z axis
    and ``q_h`` a pure heading; the tilt angle of ``q_t`` is reduced. Returns (q, clipped).
    """
    q = np.asarray(q_enu_flu, dtype=float)
    zx, zy, zz = frames.body_z(q.tolist())
    tilt = math.acos(min(max(zz, -1.0), 1.0))
    if tilt <= max_tilt_rad:
        return q, False
    ax, ay = -zy, zx  # e3 x zb
    n = math.hypot(ax, ay)
    if n < 1e-9:  # upside down: any horizontal axis
        ax, ay, n = 1.0, 0.0, 1.0
    ax, ay = ax / n, ay / n
    s, c = math.sin(tilt / 2), math.cos(tilt / 2)
    q_h = frames.quat_multiply(np.array([c, -s * ax, -s * ay, 0.0]), q)  # q_t^-1 q
    s2, c2 = math.sin(max_tilt_rad / 2), math.cos(max_tilt_rad / 2)
    return frames.quat_multiply(np.array([c2, s2 * ax, s2 * ay, 0.0]), q_h), True


def attitude_error_flu(q_enu_flu: np.ndarray, q_enu_flu_d: np.ndarray) -> np.ndarray:
    """Rotation vector [rad] of ``q^-1 q_d`` (body FLU): the rotation still to be made."""
    q_e = frames.quat_multiply(frames.quat_conjugate(q_enu_flu), q_enu_flu_d)
    if q_e[0] < 0:
        q_e = -q_e
    w, x, y, z = q_e.tolist()
    s = math.sqrt(x * x + y * y + z * z)
    k = 2.0 if s < 1e-12 else 2.0 * math.atan2(s, w) / s
    return np.array([k * x, k * y, k * z])


def decelerated_correction(error: np.ndarray, gain: np.ndarray, decel: np.ndarray) -> np.ndarray:
    """Per axis ``gain e`` up to ``decel / gain^2``, then ``sqrt(2 decel (|e| - decel /
    (2 gain^2)))`` [rad/s]: the rate that stops at the error with deceleration ``decel``
    [rad/s^2] (ArduPilot's AP_Math ``sqrt_controller``; 0: linear)."""
    out = gain * error
    for k in range(3):
        d, g, e = float(decel[k]), float(gain[k]), float(error[k])
        if d > 0.0 and g > 0.0 and abs(e) > d / (g * g):
            out[k] = math.copysign(math.sqrt(2.0 * d * (abs(e) - 0.5 * d / (g * g))), e)
    return out


#: ArduPilot's angle boost is limited to 1 / 0.1 (get_throttle_boosted)
MIN_BOOST_COS = 0.1
#: largest attitude step a lead setpoint asks for: sin(half angle) (60 deg)
MAX_LEAD_SIN_HALF = 0.5


def lead_attitude(q_enu_flu: np.ndarray, w_flu: np.ndarray, p_gain: np.ndarray) -> np.ndarray:
    """The attitude setpoint for which a proportional attitude loop commands ``w_flu``.

    PX4's (and, near the setpoint, ArduPilot's) attitude controller commands the body rates
    ``w = P 2 imag(q^-1 q_sp)``; so ``q_sp = q (sqrt(1 - |v|^2), v)`` with ``v = w / (2 P)``
    makes it command ``w``: the law's rate feedforward plus its own attitude gain, through
    an interface that only takes attitudes. ``|v|`` is limited to 0.5 (60 deg).
    """
    v = np.asarray(w_flu, dtype=float) / (2.0 * np.asarray(p_gain, dtype=float))
    n = float(np.linalg.norm(v))
    if n > MAX_LEAD_SIN_HALF:
        v *= MAX_LEAD_SIN_HALF / n
        n = MAX_LEAD_SIN_HALF
    q_rel = np.concatenate([[math.sqrt(1.0 - n * n)], v])
    return frames.quat_multiply(q_enu_flu, q_rel)


class AttitudeOutput:
    """SET_ATTITUDE_TARGET in attitude (type_mask 7) or rates (type_mask 128) form."""

    stabilised = True

    def __init__(
        self,
        mode: str,
        mav: object,
        target: tuple[int, int],
        thrust_model: ThrustModel,
        *,
        max_tilt_rad: float,
        max_rate_rad_s: float,
        attitude_gain: tuple[float, float, float] | None,
        autopilot_p: tuple[float, float, float] | None = None,
        attitude_decel_rad_s2: np.ndarray | None = None,
        angle_boost_compensation: bool = False,
    ) -> None:
        """``attitude_gain``: the rates form's attitude gains (FLU x, y, z) [1/s] (None:
        the attitude form without lead, which closes no loop);
        ``autopilot_p``: the autopilot's attitude P gains, given: the attitude form leads
        (see :func:`lead_attitude`); ``attitude_decel_rad_s2``: the autopilot angle loop's
        deceleration per axis, given: the rates form's correction takes its shape
        (:func:`decelerated_correction`); ``angle_boost_compensation``: undo the
        autopilot's tilt boost of the thrust."""
        if mode not in ("attitude", "rates"):
            raise ValueError(f"AttitudeOutput does not encode {mode!r}")
        self.mode = mode
        self.thrust_model = thrust_model
        self._mav = mav
        self._target = target
        self._max_tilt = max_tilt_rad
        self._max_rate = max_rate_rad_s
        self._k_att = None if attitude_gain is None else np.asarray(attitude_gain, dtype=float)
        self._p_autopilot = None if autopilot_p is None else np.asarray(autopilot_p, dtype=float)
        self._decel = np.zeros(3) if attitude_decel_rad_s2 is None else attitude_decel_rad_s2
        self._boost = angle_boost_compensation

    def setpoint(
        self, sp: Setpoint, thrust_n: float, q_enu_flu: np.ndarray, time_ms: int
    ) -> tuple[object, SentOutput]:
        return self._encode(time_ms, self.command(sp, thrust_n, q_enu_flu))

    def command(self, sp: Setpoint, thrust_n: float, q_enu_flu: np.ndarray) -> SentOutput:
        """What :meth:`setpoint` sends, without the message: the attitude (or body rates)
        and normalised thrust an autopilot is asked for (the in-process stage of
        ``simulate --output`` hands it to the simulator's cascade)."""
        u = self.thrust_model.normalise(thrust_n)
        if self._boost:
            u *= max(tilt_cos(q_enu_flu), MIN_BOOST_COS)
        return self.target(sp.q_enu_flu_d, sp.w_flu_d, u, q_enu_flu)

    def idle(self, yaw_enu_rad: float, time_ms: int) -> tuple[object, SentOutput]:
        return self.attitude_target(time_ms, level_attitude(yaw_enu_rad), np.zeros(3), 0.0, None)

    def level_hold(
        self, yaw_enu_rad: float, thrust_norm: float, time_ms: int
    ) -> tuple[object, SentOutput]:
        q = level_attitude(yaw_enu_rad)
        return self.attitude_target(time_ms, q, np.zeros(3), thrust_norm, None)

    def attitude_target(
        self,
        time_ms: int,
        q_enu_flu_d: np.ndarray,
        w_flu_d: np.ndarray,
        thrust_norm: float,
        q_enu_flu: np.ndarray | None,
    ) -> tuple[object, SentOutput]:
        """SET_ATTITUDE_TARGET from a desired attitude, rate feedforward, thrust in [0, 1];
        ``q_enu_flu`` (measured) closes the attitude loop of the rates form (None: open)."""
        return self._encode(time_ms, self.target(q_enu_flu_d, w_flu_d, thrust_norm, q_enu_flu))

    def target(
        self,
        q_enu_flu_d: np.ndarray,
        w_flu_d: np.ndarray,
        thrust_norm: float,
        q_enu_flu: np.ndarray | None,
    ) -> SentOutput:
        """The target of :meth:`attitude_target` in ENU / FLU: the tilt-clipped attitude
        (attitude form, led if configured) or the body rates (rates form), thrust in [0, 1]."""
        q_d, _ = clip_tilt(q_enu_flu_d, self._max_tilt)
        u = float(min(max(thrust_norm, 0.0), 1.0))
        w_cmd = np.asarray(w_flu_d, dtype=float)
        if q_enu_flu is not None and self._k_att is not None:
            error = attitude_error_flu(q_enu_flu, q_d)
            w_cmd = w_cmd + decelerated_correction(error, self._k_att, self._decel)
        lim = self._max_rate
        w_cmd = np.array([min(max(c, -lim), lim) for c in w_cmd.tolist()])
        if self.mode == "attitude":
            if self._p_autopilot is not None and q_enu_flu is not None:
                q_d, _ = clip_tilt(
                    lead_attitude(q_enu_flu, w_cmd, self._p_autopilot), self._max_tilt
                )
            w_cmd = np.zeros(3)
        return SentOutput(u, q_d, w_cmd, NO_CONTROLS)

    def _encode(self, time_ms: int, sent: SentOutput) -> tuple[object, SentOutput]:
        """SET_ATTITUDE_TARGET of ``sent`` (NED / FRD), type_mask of the form."""
        mask = MASK_IGNORE_RATES if self.mode == "attitude" else MASK_IGNORE_ATTITUDE
        q_ned_frd = frames.q_ned_frd_from_enu_flu(sent.q_enu_flu)
        w_frd = frames.flu_to_frd(sent.w_flu)
        msg = self._mav.set_attitude_target_encode(
            time_ms & 0xFFFFFFFF,
            self._target[0],
            self._target[1],
            mask,
            [float(c) for c in q_ned_frd],
            float(w_frd[0]),
            float(w_frd[1]),
            float(w_frd[2]),
            sent.thrust_norm,
        )
        return msg, sent


def configured_attitude_output(
    mode: str,
    mav: object,
    target: tuple[int, int],
    thrust_model: ThrustModel,
    *,
    interface: AutopilotInterfaceConfig,
    personality: Personality,
    read_param: Callable[[str, float], float],
    max_tilt_rad: float,
    max_rate_rad_s: float,
    angle_boost_compensation: bool = False,
) -> AttitudeOutput:
    """The attitude or rates output as ``fly`` configures it (and ``simulate --output``):
    the vehicle file's ``attitude_gain`` / ``attitude_lead``, else the autopilot's own
    attitude P gains where the output needs them (rates; attitude with lead) and, for the
    rates form on an autopilot whose angle loop decelerates (ArduPilot), that
    deceleration. ``read_param(name, default)``: the vehicle's value, or ``default``."""

    def read(names: tuple[str, str, str], defaults: tuple[float, float, float]) -> tuple:
        return tuple(read_param(n, d) for n, d in zip(names, defaults, strict=True))

    rates = mode == "rates"
    lead = not rates and interface.attitude_lead
    autopilot_p = None
    if lead or (rates and interface.attitude_gain is None):
        autopilot_p = read(personality.attitude_p_params, personality.attitude_p_defaults)
    decel = None
    if rates and personality.attitude_accel_params is not None:
        accel = read(personality.attitude_accel_params, personality.attitude_accel_defaults)
        decel = ardupilot_angle_decel_rad_s2(accel)
    return AttitudeOutput(
        mode,
        mav,
        target,
        thrust_model,
        max_tilt_rad=max_tilt_rad,
        max_rate_rad_s=max_rate_rad_s,
        attitude_gain=interface.attitude_gain or autopilot_p,
        autopilot_p=autopilot_p if lead else None,
        attitude_decel_rad_s2=decel,
        angle_boost_compensation=angle_boost_compensation,
    )
