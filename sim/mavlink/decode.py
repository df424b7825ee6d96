"""Setpoint messages -> autopilot setpoints (NED/FRD -> ENU/FLU via frames), with the
acceptance rules of PX4's ``mavlink_receiver.cpp`` and ArduCopter's ``GCS_MAVLink_Copter.cpp``.

Each decoder returns a :class:`Decoded`: ``status`` is ``"ok"`` (use ``setpoint``),
``"reinit"`` (ArduPilot: an ill-formed target makes GUIDED hold position), ``"ignored"``
(well-formed but nothing to follow, e.g. every field masked), ``"nonfinite"`` (NaN/Inf in
a used field: dropped) or ``"range"`` (unsupported frame / group, zero quaternion: dropped).
``clipped`` counts values limited to their range (thrust, normalised controls).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from mcopter_offboard import frames
from mcopter_offboard.config import VehicleConfig

from ..autopilot import quat
from ..autopilot.commander import GUID_OPTIONS_THRUST
from ..autopilot.modes import SimPersonality
from ..autopilot.position_control import NAN, NAN3, PositionTarget
from ..autopilot.setpoints import (
    ActuatorSetpoint,
    AttitudeSetpoint,
    ClientSetpoint,
    RotorSetpoint,
)
from .dialect import mavlink

if TYPE_CHECKING:
    from ..autopilot.params import ParamStore

M = mavlink
#: SET_ACTUATOR_CONTROL_TARGET groups: 0 = PX4 flight controls, 1 = rotor speeds (sim).
GROUP_CONTROLS, GROUP_ROTORS = 0, 1


@dataclass(frozen=True, slots=True)
class Decoded:
    status: str
    setpoint: ClientSetpoint | None = None
    clipped: int = 0


def _finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)


def _clip(x: float, lo: float, hi: float) -> tuple[float, int]:
    if x < lo:
        return lo, 1
    if x > hi:
        return hi, 1
    return x, 0


def attitude_target(
    msg: mavlink.MAVLink_message, personality: SimPersonality, params: ParamStore
) -> Decoded:
    """SET_ATTITUDE_TARGET (q is q_ned_frd, body rates FRD, thrust normalised)."""
    if personality is SimPersonality.PX4:
        return _attitude_px4(msg)
    return _attitude_ardupilot(msg, params)


def _q_enu_flu(q_ned_frd: list[float]) -> quat.Quat:
    q = np.asarray(q_ned_frd, dtype=float)
    q = q / np.linalg.norm(q)
    return tuple(float(c) for c in frames.q_enu_flu_from_ned_frd(q))  # type: ignore[return-value]


def _attitude_px4(msg: mavlink.MAVLink_message) -> Decoded:
    mask = msg.type_mask
    use_att = not mask & M.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE
    use_rates = not (mask & M.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE) and not (
        mask & M.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE
    )
    use_yaw = not mask & M.ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE
    use_thrust = not mask & M.ATTITUDE_TARGET_TYPEMASK_THROTTLE_IGNORE
    if not use_att and not use_rates:
        return Decoded("ignored")
    used = []
    if use_att:
        used += list(msg.q)
    if use_rates or (use_att and use_yaw):
        used += [msg.body_yaw_rate] if use_yaw else []
    if use_rates:
        used += [msg.body_roll_rate, msg.body_pitch_rate]
    if use_thrust:
        used.append(msg.thrust)
    if not _finite(*used):
        return Decoded("nonfinite")
    thrust, clipped = _clip(msg.thrust, 0.0, 1.0) if use_thrust else (0.0, 0)
    if use_att:
        if sum(c * c for c in msg.q) < 1e-12:
            return Decoded("range")
        yaw_ff = -msg.body_yaw_rate if use_yaw else None  # NED yaw rate -> ENU
        sp = AttitudeSetpoint(_q_enu_flu(msg.q), yaw_rate_enu_rad_s=yaw_ff, thrust_norm=thrust)
        return Decoded("ok", sp, clipped)
    yaw_rate = msg.body_yaw_rate if use_yaw else 0.0
    w_flu = frames.frd_to_flu(np.array([msg.body_roll_rate, msg.body_pitch_rate, yaw_rate]))
    sp = AttitudeSetpoint(None, w_flu_rad_s=tuple(float(c) for c in w_flu), thrust_norm=thrust)
    return Decoded("ok", sp, clipped)


def _attitude_ardupilot(msg: mavlink.MAVLink_message, params: ParamStore) -> Decoded:
    mask = msg.type_mask
    if mask & M.ATTITUDE_TARGET_TYPEMASK_THROTTLE_IGNORE:
        return Decoded("reinit")
    if not _finite(msg.thrust):
        return Decoded("nonfinite")
    q = None
    if not mask & M.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE:
        if not _finite(*msg.q):
            return Decoded("nonfinite")
        if not quat.is_unit(tuple(msg.q)):
            return Decoded("reinit")
        q = _q_enu_flu(msg.q)
    ignore = [
        bool(mask & M.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE),
        bool(mask & M.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE),
        bool(mask & M.ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE),
    ]
    rates = None
    if not any(ignore):
        raw = [msg.body_roll_rate, msg.body_pitch_rate, msg.body_yaw_rate]
        if not _finite(*raw):
            return Decoded("nonfinite")
        rates = tuple(float(c) for c in frames.frd_to_flu(np.array(raw)))
    elif not all(ignore):
        return Decoded("reinit")
    if q is None and rates is None:
        rates = (0.0, 0.0, 0.0)
    if int(params.get("GUID_OPTIONS")) & GUID_OPTIONS_THRUST:
        thrust, clipped = _clip(msg.thrust, -1.0, 1.0)
        return Decoded("ok", AttitudeSetpoint(q, w_flu_rad_s=rates, thrust_norm=thrust), clipped)
    t, clipped = _clip(msg.thrust, 0.0, 1.0)
    if t == 0.5:
        climb = 0.0
    elif t > 0.5:
        climb = (t - 0.5) * 2.0 * params.get("WPNAV_SPEED_UP") / 100.0
    else:
        climb = (0.5 - t) * 2.0 * -params.get("WPNAV_SPEED_DN") / 100.0
    sp = AttitudeSetpoint(q, w_flu_rad_s=rates, thrust_norm=None, climb_rate_m_s=climb)
    return Decoded("ok", sp, clipped)


def _ned_vec(
    mask: int, bits: tuple[int, int, int], values: tuple[float, float, float]
) -> tuple[quat.Vec, bool]:
    """An NED vector with NaN on masked axes, as ENU; and whether any axis is used."""
    ned = [NAN if mask & b else float(v) for b, v in zip(bits, values, strict=True)]
    return tuple(float(c) for c in frames.ned_to_enu(np.array(ned))), any(  # type: ignore[return-value]
        not mask & b for b in bits
    )


def position_target(
    msg: mavlink.MAVLink_message, personality: SimPersonality, q_enu_flu: quat.Quat, p_enu: quat.Vec
) -> Decoded:
    """SET_POSITION_TARGET_LOCAL_NED (frames LOCAL_NED, BODY_NED; ArduPilot also *_OFFSET)."""
    mask = msg.type_mask
    pos_bits = (
        M.POSITION_TARGET_TYPEMASK_X_IGNORE,
        M.POSITION_TARGET_TYPEMASK_Y_IGNORE,
        M.POSITION_TARGET_TYPEMASK_Z_IGNORE,
    )
    vel_bits = (
        M.POSITION_TARGET_TYPEMASK_VX_IGNORE,
        M.POSITION_TARGET_TYPEMASK_VY_IGNORE,
        M.POSITION_TARGET_TYPEMASK_VZ_IGNORE,
    )
    acc_bits = (
        M.POSITION_TARGET_TYPEMASK_AX_IGNORE,
        M.POSITION_TARGET_TYPEMASK_AY_IGNORE,
        M.POSITION_TARGET_TYPEMASK_AZ_IGNORE,
    )
    frame = msg.coordinate_frame
    px4 = personality is SimPersonality.PX4
    allowed = (
        (M.MAV_FRAME_LOCAL_NED, M.MAV_FRAME_BODY_NED)
        if px4
        else (
            M.MAV_FRAME_LOCAL_NED,
            M.MAV_FRAME_LOCAL_OFFSET_NED,
            M.MAV_FRAME_BODY_NED,
            M.MAV_FRAME_BODY_OFFSET_NED,
        )
    )
    if frame not in allowed:
        return Decoded("range" if px4 else "reinit")
    force = bool(mask & M.POSITION_TARGET_TYPEMASK_FORCE_SET)
    p, use_p = _ned_vec(mask, pos_bits, (msg.x, msg.y, msg.z))
    v, use_v = _ned_vec(mask, vel_bits, (msg.vx, msg.vy, msg.vz))
    a, use_a = _ned_vec(mask, acc_bits, (msg.afx, msg.afy, msg.afz))
    use_yaw = not mask & M.POSITION_TARGET_TYPEMASK_YAW_IGNORE
    use_yaw_rate = not mask & M.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
    used = [c for c in (*p, *v, *a) if c == c]
    used += [msg.yaw] if use_yaw else []
    used += [msg.yaw_rate] if use_yaw_rate else []
    if not _finite(*used):
        return Decoded("nonfinite")
    if force and use_a:
        return Decoded("range" if px4 else "reinit")
    body = frame in (M.MAV_FRAME_BODY_NED, M.MAV_FRAME_BODY_OFFSET_NED)
    offset = frame in (
        M.MAV_FRAME_LOCAL_OFFSET_NED,
        M.MAV_FRAME_BODY_NED,
        M.MAV_FRAME_BODY_OFFSET_NED,
    )
    yaw_now = quat.yaw_of(q_enu_flu)
    if body:
        # PX4 rotates by the full attitude (body FRD); ArduPilot by the heading only
        rot = q_enu_flu if px4 else quat.from_yaw(yaw_now)
        v = _body_to_world(rot, v)
        a = _body_to_world(rot, a)
        p = NAN3 if px4 else _body_to_world(rot, p)
        use_p = use_p and not px4
    if offset and not px4 and use_p:
        p = tuple(float(c) + float(o) if c == c else c for c, o in zip(p, p_enu, strict=True))
    yaw = float(frames.yaw_enu_from_ned(msg.yaw)) if use_yaw else NAN
    if use_yaw and body and not px4:
        yaw = yaw_now + (-msg.yaw)
    yaw_rate = -msg.yaw_rate if use_yaw_rate else NAN
    if not (use_p or use_v or use_a):
        return Decoded("ignored" if px4 else "reinit")
    if not px4:
        if use_v and any(abs(c) > 1000.0 for c in v if c == c):
            return Decoded("reinit")
        if use_p and use_a and not use_v:
            return Decoded("reinit")
    target = PositionTarget(
        p_enu_m=p, v_enu_m_s=v, a_enu_m_s2=a, yaw_enu_rad=yaw, yaw_rate_enu_rad_s=yaw_rate
    )
    return Decoded("ok", target)


def _body_to_world(q: quat.Quat, v_enu_like: tuple) -> tuple:
    """A vector given in body FRD (decoded as if NED) -> world ENU, NaN axes kept NaN."""
    # _ned_vec decoded the body FRD vector with the NED->ENU swap; undo it to get FRD
    frd = frames.enu_to_ned(np.array(v_enu_like, dtype=float))
    if not np.isfinite(frd).any():
        return v_enu_like
    mask = ~np.isfinite(frd)
    flu = frames.frd_to_flu(np.where(mask, 0.0, frd))
    world = quat.rotate(q, tuple(float(c) for c in flu))
    return tuple(float(c) for c in world)


def actuator_control_target(msg: mavlink.MAVLink_message, vehicle: VehicleConfig) -> Decoded:
    """SET_ACTUATOR_CONTROL_TARGET: group 0 normalised torque FRD + thrust (PX4 <= 1.13);
    group 1 rotor speeds ``omega_i = controls[i] * omega_max`` (simulator extension)."""
    controls = list(msg.controls)
    if msg.group_mlx == GROUP_CONTROLS:
        if not _finite(*controls[:4]):
            return Decoded("nonfinite")
        clipped = 0
        c = []
        for x in controls[:3]:
            y, k = _clip(x, -1.0, 1.0)
            c.append(y)
            clipped += k
        thrust, k = _clip(controls[3], 0.0, 1.0)
        torque = tuple(float(x) for x in frames.frd_to_flu(np.array(c)))
        return Decoded("ok", ActuatorSetpoint(torque, thrust), clipped + k)  # type: ignore[arg-type]
    if msg.group_mlx == GROUP_ROTORS:
        n = vehicle.n_rotors
        if n > 8:
            return Decoded("range")
        if not _finite(*controls[:n]):
            return Decoded("nonfinite")
        lo = vehicle.omega_min_rad_s / vehicle.omega_max_rad_s
        clipped = 0
        omega = []
        for x in controls[:n]:
            y, k = _clip(x, lo, 1.0)
            omega.append(y * vehicle.omega_max_rad_s)
            clipped += k
        return Decoded("ok", RotorSetpoint(tuple(omega)), clipped)
    return Decoded("range")
