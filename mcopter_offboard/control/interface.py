"""What every controller takes and gives: world ENU (z up), body FLU, SI units."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


@dataclass(frozen=True, slots=True)
class VehicleState:
    """Measured rigid-body state.

    ``p_enu`` position [m], ``v_enu`` velocity [m/s], ``q_enu_flu`` attitude quaternion
    (w, x, y, z) rotating body FLU to world ENU, ``w_flu`` body rates [rad/s], ``t_s`` time [s].
    """

    t_s: float
    p_enu: np.ndarray
    v_enu: np.ndarray
    q_enu_flu: np.ndarray
    w_flu: np.ndarray


@dataclass(frozen=True, slots=True)
class Reference:
    """Desired flat outputs: position and derivatives (ENU) and heading (ENU yaw)."""

    p_enu: np.ndarray
    v_enu: np.ndarray
    a_enu: np.ndarray
    j_enu: np.ndarray
    yaw_rad: float
    yaw_rate_rad_s: float = 0.0


@dataclass(frozen=True, slots=True)
class Setpoint:
    """One law's output in the three forms the offboard link can send.

    ``rotor_speeds_rad_s`` (n,), ``thrust_n`` collective thrust along body +z [N],
    ``torque_flu_nm`` body torque [N m], ``q_enu_flu_d`` desired attitude (w, x, y, z),
    ``w_flu_d`` body-rate feedforward [rad/s], ``saturated`` whether allocation clipped,
    ``collective_thrust_n`` the law's own collective thrust [N] before allocation (what an
    autopilot that closes its own attitude loop is sent; ``thrust_n`` is what the rotor
    allocation, attitude first, leaves of it). None: equal to ``thrust_n``.
    """

    rotor_speeds_rad_s: np.ndarray
    thrust_n: float
    torque_flu_nm: np.ndarray
    q_enu_flu_d: np.ndarray
    w_flu_d: np.ndarray
    saturated: bool = False
    collective_thrust_n: float | None = None

    @property
    def demanded_thrust_n(self) -> float:
        """The law's collective thrust before allocation [N]."""
        return self.thrust_n if self.collective_thrust_n is None else self.collective_thrust_n


class Controller(Protocol):
    """A control law: explicit reset, no hidden global state."""

    name: str

    def reset(self) -> None:
        """Forget every internal state (integrators, estimates, filters)."""

    def update(self, state: VehicleState, ref: Reference) -> Setpoint:
        """One control step at ``state.t_s``; raises ValueError on a non-finite state."""
