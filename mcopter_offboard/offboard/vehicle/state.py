"""Vehicle state from MAVLink telemetry, in the controller's frames (ENU / FLU).

Two sources, chosen by what the vehicle sends:

- ``ODOMETRY`` (preferred: one atomic sample of pose, velocity and body rates). Pose in
  LOCAL_NED; velocity in the frame its ``child_frame_id`` names (PX4 sends LOCAL_NED;
  BODY_FRD is rotated with the sample's attitude); rates in body FRD.
- ``ATTITUDE_QUATERNION`` (attitude, body rates) + ``LOCAL_POSITION_NED`` (position,
  velocity): a sample is made on each attitude message with the newest position; its
  stamp is the older of the two.

Every conversion goes through :mod:`mcopter_offboard.frames`. A message with a non-finite
value or a quaternion far from unit norm is counted in ``rejected`` and gives no sample:
the state then ages, and the safety monitor acts on its age.

Plausibility (limits: :class:`~mcopter_offboard.config.mission.PlausibilityConfig`): a
sample is compared with the last accepted one and rejected (counted in ``rejected`` and
``implausible``, no sample) if its stamp goes backwards, or runs ahead by more than
``max_time_jump_s`` beyond the time between the two receipts, or its position moved more
than ``max_speed_m_s`` x stamp interval + ``position_margin_m``, or its attitude turned more
than ``max_rotation_rate_rad_s`` x stamp interval + ``attitude_margin_deg``. One forged or
corrupted frame thus changes nothing. After ``max_rejected`` rejections in a row the newest
sample is accepted as the new reference (an estimator reset is real: the autopilot flies on
it too) with ``reanchored`` saying why; the control step treats that as a fault.

Repeats: a message that says again what the last accepted sample said (ODOMETRY with the same
``time_usec``; ATTITUDE_QUATERNION with the same ``time_boot_ms`` paired with the same
position) gives no sample and is counted in ``repeats``: a duplicated datagram, or the
newest state a lockstep simulator sends again on each of our re-sends, is not fresh (it
refreshed the sample's receipt time, so a vehicle that stopped its ODOMETRY never went
stale while our watchdog re-sent and mcopter-sim answered with its last ODOMETRY).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ... import frames
from ...config.mission import PlausibilityConfig
from ...control.interface import VehicleState
from ...control.reference import yaw_of as yaw_of  # the heading of q_enu_flu, re-exported
from ..link.mav import mavlink

ODOMETRY = "ODOMETRY"
PAIR = "ATTITUDE_QUATERNION+LOCAL_POSITION_NED"

_FRAME_LOCAL_NED = mavlink.MAV_FRAME_LOCAL_NED
_FRAME_BODY_FRD = mavlink.MAV_FRAME_BODY_FRD
_FRAME_LOCAL_FRD = mavlink.MAV_FRAME_LOCAL_FRD


@dataclass(frozen=True, slots=True)
class StateSample:
    """One state sample.

    ``state.t_s`` = ``stamp_s``, the vehicle clock at the measurement [s]; ``rx_mono_s`` the
    companion monotonic time the triggering message was read [s]; ``oldest_rx_mono_s`` the
    receipt time of its oldest part; ``source`` ODOMETRY or PAIR; ``seq`` counts samples;
    ``reanchored``: not empty when this sample was accepted only after
    ``max_rejected`` implausible ones in a row (why they were rejected).
    """

    state: VehicleState
    stamp_s: float
    rx_mono_s: float
    oldest_rx_mono_s: float
    source: str
    seq: int
    reanchored: str = ""


def _finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)


def _unit_quat(q: tuple[float, ...]) -> np.ndarray | None:
    values = [float(c) for c in q]
    if len(values) != 4 or not all(math.isfinite(c) for c in values):
        return None
    n = math.sqrt(sum(c * c for c in values))
    if abs(n - 1.0) > 0.05:
        return None
    return np.array([c / n for c in values])


class StateAssembler:
    """Turns telemetry messages into :class:`StateSample` values (ENU/FLU)."""

    def __init__(self, plausibility: PlausibilityConfig | None = None) -> None:
        self.limits = plausibility if plausibility is not None else PlausibilityConfig()
        self._margin_rad = math.radians(self.limits.attitude_margin_deg)
        self.source: str | None = None
        self.latest: StateSample | None = None
        self.samples = 0
        self.rejected = 0
        #: of ``rejected``: implausible samples (time, position or attitude jumps)
        self.implausible = 0
        #: implausible samples since the last accepted one (the ``max_rejected``-th is accepted)
        self.consecutive_implausible = 0
        #: why the last implausible sample was rejected
        self.last_implausible = ""
        #: messages that repeated the last accepted sample (module docstring)
        self.repeats = 0
        self._position: tuple[float, float, np.ndarray, np.ndarray] | None = None
        self._latest_key: tuple | None = None

    def on_message(self, msg: object, rx_mono_s: float) -> StateSample | None:
        """Feed one message; returns a new sample when this message completes one."""
        kind = msg.get_type()
        if kind == "ODOMETRY":
            return self._odometry(msg, rx_mono_s)
        if kind == "LOCAL_POSITION_NED":
            self._local_position(msg, rx_mono_s)
            return None
        if kind == "ATTITUDE_QUATERNION" and self.source != ODOMETRY:
            return self._attitude(msg, rx_mono_s)
        return None

    # -- sources ----------------------------------------------------------------------------
    def _odometry(self, m: object, rx: float) -> StateSample | None:
        q_ned_frd = _unit_quat(tuple(m.q))
        values = (m.x, m.y, m.z, m.vx, m.vy, m.vz, m.rollspeed, m.pitchspeed, m.yawspeed)
        if (
            q_ned_frd is None
            or not _finite(*values)
            or m.frame_id not in (_FRAME_LOCAL_NED, _FRAME_LOCAL_FRD)
        ):
            self.rejected += 1
            return None
        v = np.array([m.vx, m.vy, m.vz])
        if m.child_frame_id == _FRAME_BODY_FRD:
            v_ned = frames.quat_rotate(q_ned_frd, v)
        elif m.child_frame_id in (_FRAME_LOCAL_NED, _FRAME_LOCAL_FRD):
            v_ned = v
        else:
            self.rejected += 1
            return None
        self.source = ODOMETRY
        stamp = m.time_usec * 1.0e-6
        p_ned = np.array([m.x, m.y, m.z])
        w_frd = np.array([m.rollspeed, m.pitchspeed, m.yawspeed])
        key = (ODOMETRY, m.time_usec)
        return self._emit(key, stamp, p_ned, v_ned, q_ned_frd, w_frd, rx, rx, ODOMETRY)

    def _local_position(self, m: object, rx: float) -> None:
        if not _finite(m.x, m.y, m.z, m.vx, m.vy, m.vz):
            self.rejected += 1
            return
        p = np.array([m.x, m.y, m.z])
        v = np.array([m.vx, m.vy, m.vz])
        self._position = (m.time_boot_ms * 1.0e-3, rx, p, v)

    def _attitude(self, m: object, rx: float) -> StateSample | None:
        q_ned_frd = _unit_quat((m.q1, m.q2, m.q3, m.q4))
        if q_ned_frd is None or not _finite(m.rollspeed, m.pitchspeed, m.yawspeed):
            self.rejected += 1
            return None
        if self._position is None:
            return None
        self.source = PAIR
        pos_stamp, pos_rx, p_ned, v_ned = self._position
        stamp = min(m.time_boot_ms * 1.0e-3, pos_stamp)
        w_frd = np.array([m.rollspeed, m.pitchspeed, m.yawspeed])
        key = (PAIR, m.time_boot_ms, pos_stamp)
        return self._emit(key, stamp, p_ned, v_ned, q_ned_frd, w_frd, rx, min(rx, pos_rx), PAIR)

    def _emit(
        self,
        key: tuple,
        stamp: float,
        p_ned: np.ndarray,
        v_ned: np.ndarray,
        q_ned_frd: np.ndarray,
        w_frd: np.ndarray,
        rx: float,
        oldest_rx: float,
        source: str,
    ) -> StateSample | None:
        if key == self._latest_key:
            self.repeats += 1
            return None
        state = VehicleState(
            t_s=stamp,
            p_enu=frames.ned_to_enu(p_ned),
            v_enu=frames.ned_to_enu(v_ned),
            q_enu_flu=frames.q_enu_flu_from_ned_frd(q_ned_frd),
            w_flu=frames.frd_to_flu(w_frd),
        )
        reanchored = ""
        why = self.implausibility(state, rx)
        if why:
            self.consecutive_implausible += 1
            self.last_implausible = why
            if self.consecutive_implausible < self.limits.max_rejected:
                self.rejected += 1
                self.implausible += 1
                return None
            reanchored = (
                f"{self.consecutive_implausible} state samples in a row implausible ({why})"
            )
        self.consecutive_implausible = 0
        self.samples += 1
        sample = StateSample(state, stamp, rx, oldest_rx, source, self.samples, reanchored)
        self.latest, self._latest_key = sample, key
        return sample

    def implausibility(self, state: VehicleState, rx_mono_s: float) -> str:
        """Why ``state`` (received at ``rx_mono_s``) cannot follow the last accepted sample
        (module docstring), or "" if it can."""
        last = self.latest
        if last is None:
            return ""
        lim = self.limits
        dt = state.t_s - last.stamp_s
        if dt < -1.0e-6:
            return f"time went back {-dt:.3f} s"
        ahead = dt - max(rx_mono_s - last.rx_mono_s, 0.0)
        if ahead > lim.max_time_jump_s:
            return f"time jumped {dt:.3g} s ahead in {rx_mono_s - last.rx_mono_s:.3f} s"
        p0, p1 = last.state.p_enu, state.p_enu
        dp = math.sqrt(sum((float(a) - float(b)) ** 2 for a, b in zip(p1, p0, strict=True)))
        if dp > lim.max_speed_m_s * dt + lim.position_margin_m:
            return f"position jumped {dp:.2f} m in {dt * 1e3:.0f} ms"
        q0, q1 = last.state.q_enu_flu, state.q_enu_flu
        dot = abs(sum(float(a) * float(b) for a, b in zip(q0, q1, strict=True)))
        angle = 2.0 * math.acos(min(1.0, dot))  # the rotation between the two attitudes
        if angle > lim.max_rotation_rate_rad_s * dt + self._margin_rad:
            angle = math.degrees(angle)
            return f"attitude turned {angle:.1f} deg in {dt * 1e3:.0f} ms"
        return ""


def tilt_cos(q_enu_flu: np.ndarray) -> float:
    """cos(tilt): the world-z component of the body z axis, 1 - 2 (x^2 + y^2)."""
    return float(1.0 - 2.0 * (q_enu_flu[1] ** 2 + q_enu_flu[2] ** 2))


def level_attitude(yaw_enu_rad: float) -> np.ndarray:
    """``q_enu_flu`` of a level vehicle heading ``yaw_enu_rad`` [rad]."""
    return np.array([math.cos(0.5 * yaw_enu_rad), 0.0, 0.0, math.sin(0.5 * yaw_enu_rad)])
