"""What a client asks the autopilot for, after the endpoint decoded it (world ENU, body FLU).

The MAVLink endpoint turns SET_ATTITUDE_TARGET, SET_POSITION_TARGET_LOCAL_NED and
SET_ACTUATOR_CONTROL_TARGET into these values with :mod:`mcopter_offboard.frames`; the
in-process stage (:mod:`mcopter_offboard.harness`) builds :class:`AttitudeSetpoint` directly.
"""

from __future__ import annotations

from dataclasses import dataclass

from .position_control import PositionTarget
from .quat import Quat, Vec


@dataclass(frozen=True, slots=True)
class AttitudeSetpoint:
    """Attitude or body-rate target with a vertical command.

    ``q_enu_flu`` desired attitude (None: rate mode, ``w_flu_rad_s`` required);
    ``w_flu_rad_s`` body-rate target (rate mode) or feedforward (ArduPilot attitude mode)
    FLU [rad/s]; ``yaw_rate_enu_rad_s`` world ENU yaw rate feedforward [rad/s] (PX4
    attitude mode); exactly one of ``thrust_norm`` (normalised collective thrust [0, 1])
    and ``climb_rate_m_s`` (ArduPilot without GUID_OPTIONS bit 3, [m/s] up) is set.
    """

    q_enu_flu: Quat | None
    w_flu_rad_s: Vec | None = None
    yaw_rate_enu_rad_s: float | None = None
    thrust_norm: float | None = 0.0
    climb_rate_m_s: float | None = None


@dataclass(frozen=True, slots=True)
class ActuatorSetpoint:
    """SET_ACTUATOR_CONTROL_TARGET group 0: PX4-normalised torque FLU (see
    :mod:`.allocation`) and normalised thrust [0, 1]."""

    torque_flu_norm: Vec
    thrust_norm: float


@dataclass(frozen=True, slots=True)
class RotorSetpoint:
    """Direct rotor speeds [rad/s], config rotor order."""

    omega_rad_s: tuple[float, ...]


ClientSetpoint = AttitudeSetpoint | PositionTarget | ActuatorSetpoint | RotorSetpoint
