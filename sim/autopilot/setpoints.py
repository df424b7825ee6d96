"""What a client asks the autopilot for, after the endpoint decoded it (world ENU, body FLU).

The MAVLink endpoint turns SET_ATTITUDE_TARGET, SET_POSITION_TARGET_LOCAL_NED and
SET_ACTUATOR_CONTROL_TARGET into these values with :mod:`mcopter_offboard.frames`.
"""

from __future__ import annotations

from dataclasses import dataclass

from .position_control import PositionTarget
from .quat import Quat, Vec


@dataclass(frozen=True, slots=True)
class AttitudeSetpoint:
    """Attitude or body-rate target with a vertical command.

    ``q`` desired q_enu_flu (None: rate mode, ``rates`` required); ``rates`` body-rate
    target (rate mode) or feedforward (ArduPilot attitude mode) FLU [rad/s];
    ``yaw_rate_ff`` world ENU yaw rate feedforward [rad/s] (PX4 attitude mode);
    exactly one of ``thrust`` (normalised collective thrust [0, 1]) and ``climb_rate``
    (ArduPilot without GUID_OPTIONS bit 3, [m/s] up) is set.
    """

    q: Quat | None
    rates: Vec | None = None
    yaw_rate_ff: float | None = None
    thrust: float | None = 0.0
    climb_rate: float | None = None


@dataclass(frozen=True, slots=True)
class ActuatorSetpoint:
    """SET_ACTUATOR_CONTROL_TARGET group 0: normalised torque FLU and thrust [0, 1]."""

    torque: Vec
    thrust: float


@dataclass(frozen=True, slots=True)
class RotorSetpoint:
    """Direct rotor speeds [rad/s], config rotor order."""

    omega: tuple[float, ...]


Setpoint = AttitudeSetpoint | PositionTarget | ActuatorSetpoint | RotorSetpoint
