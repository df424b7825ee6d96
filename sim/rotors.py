"""Rotors: the forward map rotor speeds -> body wrench, for any layout, body FLU, SI units.

Rotor i at ``r_i`` (body FLU, m) with unit axis ``a_i`` and spin ``s_i`` (+1: rotor angular
velocity along +a_i) turning at speed ``w_i >= 0`` [rad/s] gives

- thrust ``F_i = b w_i^2 a_i`` at ``r_i``, hence the torque ``r_i x F_i``;
- drag (reaction) torque ``-s_i c w_i^2 a_i`` (the air brakes the rotor, the motor pushes
  the body the other way);
- angular momentum ``h_i = J_R s_i w_i a_i``, whose gyroscopic torque on the body is
  ``-Omega x h_i`` (paper eq. 45 with ``s_i = (-1)^(i+1)``: T_gyro = sum J_R (Omega x e3)
  (-1)^(i+1) w_i, subtracted in eq. 44) and whose rate gives the reaction torque
  ``-J_R s_i dw_i/dt a_i`` when the motors have a finite time constant.

The per-rotor constant vectors (force, torque per w^2; momentum per w) are computed once;
:mod:`mcopter_sim.dynamics` uses them on floats or arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mcopter_offboard.config import VehicleConfig

#: Per rotor: (fx, fy, fz, tx, ty, tz, hx, hy, hz): force and torque per w^2 (body FLU,
#: N s^2 and N m s^2), angular momentum per w (N m s^2).
RotorCoefficients = tuple[float, float, float, float, float, float, float, float, float]


@dataclass(frozen=True, slots=True)
class RotorSet:
    """The rotors of one vehicle as arrays: positions (n, 3) m, axes (n, 3), spins (n,)."""

    positions_m: np.ndarray
    axes: np.ndarray
    spins: np.ndarray
    thrust_coefficient: float
    drag_coefficient: float
    rotor_inertia_kg_m2: float

    @classmethod
    def from_vehicle(cls, vehicle: VehicleConfig) -> RotorSet:
        return cls(
            positions_m=np.array([r.position_m for r in vehicle.rotors], dtype=float),
            axes=np.array([r.axis for r in vehicle.rotors], dtype=float),
            spins=np.array([r.spin for r in vehicle.rotors], dtype=float),
            thrust_coefficient=vehicle.thrust_coefficient,
            drag_coefficient=vehicle.drag_coefficient,
            rotor_inertia_kg_m2=vehicle.rotor_inertia_kg_m2,
        )

    @property
    def n(self) -> int:
        return len(self.spins)

    def force_per_w2(self) -> np.ndarray:
        """(n, 3) body force per w_i^2 [N s^2]."""
        return self.thrust_coefficient * self.axes

    def torque_per_w2(self) -> np.ndarray:
        """(n, 3) body torque per w_i^2: thrust moment + drag reaction [N m s^2]."""
        moment = np.cross(self.positions_m, self.force_per_w2())
        drag = -self.drag_coefficient * self.spins[:, None] * self.axes
        return moment + drag

    def momentum_per_w(self) -> np.ndarray:
        """(n, 3) rotor angular momentum per w_i, body FLU [N m s^2]."""
        return self.rotor_inertia_kg_m2 * self.spins[:, None] * self.axes

    def coefficients(self) -> tuple[RotorCoefficients, ...]:
        """Per-rotor constants as plain floats, for the integrator."""
        table = np.hstack([self.force_per_w2(), self.torque_per_w2(), self.momentum_per_w()])
        return tuple(tuple(float(x) for x in row) for row in table)  # type: ignore[misc]

    def allocation_matrix(self) -> np.ndarray:
        """(6, n) map from w^2 to the body wrench (force; torque), static part only."""
        return np.vstack([self.force_per_w2().T, self.torque_per_w2().T])

    def wrench_flu(
        self, omega_rad_s: np.ndarray, w_flu: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Body force (3,) [N] and torque (3,) [N m] of rotor speeds ``omega_rad_s`` (n,).

        With body rates ``w_flu`` (3,) [rad/s] the torque includes the gyroscopic term
        ``-w x sum h_i``; the motor-acceleration reaction is not included (it needs dw/dt).
        """
        omega = np.asarray(omega_rad_s, dtype=float)
        w2 = omega * omega
        force = w2 @ self.force_per_w2()
        torque = w2 @ self.torque_per_w2()
        if w_flu is not None:
            torque = torque - np.cross(
                np.asarray(w_flu, dtype=float), omega @ self.momentum_per_w()
            )
        return force, torque
