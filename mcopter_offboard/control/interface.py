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

    def diagnostics(self) -> object | None:
        """The internals of the last step (a dataclass / mapping of numbers), None before
        the first; both logs flatten it into ``diag_*`` columns (:mod:`..logschema`)."""


@dataclass(frozen=True, slots=True)
class BatchVehicleState:
    """Measured states of N vehicles at one instant ``t_s`` [s]; frames and units as
    :class:`VehicleState`: ``p_enu``, ``v_enu``, ``w_flu`` (N, 3), ``q_enu_flu`` (N, 4)
    (w, x, y, z). Member k is ``self[k]``."""

    t_s: float
    p_enu: np.ndarray
    v_enu: np.ndarray
    q_enu_flu: np.ndarray
    w_flu: np.ndarray

    def __len__(self) -> int:
        return int(self.p_enu.shape[0])

    def __getitem__(self, k: int) -> VehicleState:
        return VehicleState(
            self.t_s, self.p_enu[k], self.v_enu[k], self.q_enu_flu[k], self.w_flu[k]
        )


@dataclass(frozen=True, slots=True)
class BatchSetpoint:
    """N setpoints, fields as :class:`Setpoint` with a leading axis N:
    ``rotor_speeds_rad_s`` (N, n), ``thrust_n`` and ``collective_thrust_n`` (N,) [N],
    ``torque_flu_nm`` and ``w_flu_d`` (N, 3), ``q_enu_flu_d`` (N, 4), ``saturated`` (N,) bool."""

    rotor_speeds_rad_s: np.ndarray
    thrust_n: np.ndarray
    torque_flu_nm: np.ndarray
    q_enu_flu_d: np.ndarray
    w_flu_d: np.ndarray
    saturated: np.ndarray
    collective_thrust_n: np.ndarray

    def __len__(self) -> int:
        return int(self.thrust_n.shape[0])

    def __getitem__(self, k: int) -> Setpoint:
        return Setpoint(
            self.rotor_speeds_rad_s[k],
            float(self.thrust_n[k]),
            self.torque_flu_nm[k],
            self.q_enu_flu_d[k],
            self.w_flu_d[k],
            bool(self.saturated[k]),
            float(self.collective_thrust_n[k]),
        )


class BatchController(Protocol):
    """N copies of one law stepped at once (each member its own state, gains and nominal
    vehicle); member k equals the single :class:`Controller` built the same way, to
    round-off. Members share the reference (one scenario)."""

    name: str

    def reset(self) -> None:
        """Every member back to its initial state."""

    def update(
        self, state: BatchVehicleState, ref: Reference, active: np.ndarray | None = None
    ) -> BatchSetpoint:
        """One step of all members at ``state.t_s``; a member whose state is non-finite is
        reported by :attr:`BatchSetpoint.saturated` and ``diverged`` below, never raised.

        ``active`` (N,) bool (None: all): a member not yet started (its first measurement
        not in) is passed False: its law state stays initial, its outputs are the idle
        command and it is never latched; its first active step is the single law's first
        step. Once started a member steps at every call (False then is a ValueError)."""

    def diverged(self) -> np.ndarray:
        """(N,) bool: members whose law state has become non-finite (latched until reset)."""
