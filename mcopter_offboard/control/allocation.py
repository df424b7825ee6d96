"""Control allocation: collective thrust + body torques -> rotor forces and speeds.

Any rotor layout (body FLU, SI units). Rotor i at ``r_i`` [m] with unit axis ``a_i`` and
spin ``s_i`` (+1: rotor angular velocity along +a_i) producing ``F_i = b w_i^2`` [N] gives

- collective thrust along body +z:  ``T = sum_i a_iz F_i``;
- body torque: ``tau = sum_i (r_i x a_i - s_i (c / b) a_i) F_i`` (the drag torque of a rotor
  is ``c w_i^2 = (c / b) F_i`` against its spin).

This is the paper's sec. 5 allocation matrix written for a general layout; for the paper's
"+" quad it is exactly the matrix of sec. 5 with the typo of its row 2 corrected and with
c acting on w_i^2 (see ``docs/derivation.md``). The wrench matrix ``A`` (4, n) maps the
rotor forces to ``(T, tau_x, tau_y, tau_z)``; the allocation is its pseudo-inverse.

Saturation keeps attitude first: when the unconstrained forces leave
``[b w_min^2, b w_max^2]`` the collective thrust is moved (down or up) first, then the yaw
torque is scaled down, then roll and pitch; ``Allocation.saturated`` reports any of it.
The hot path works on plain floats (n is small).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mcopter_offboard.config import VehicleConfig

__all__ = ["Allocation", "Allocator", "wrench_matrix"]

_EPS = 1e-12


def wrench_matrix(vehicle: VehicleConfig) -> np.ndarray:
    """(4, n) map from rotor forces F_i [N] to (T [N], tau_flu [N m]) of the layout."""
    kappa = vehicle.drag_coefficient / vehicle.thrust_coefficient
    cols = []
    for rotor in vehicle.rotors:
        r = np.asarray(rotor.position_m, dtype=float)
        a = np.asarray(rotor.axis, dtype=float)
        tau = np.cross(r, a) - rotor.spin * kappa * a
        cols.append([a[2], tau[0], tau[1], tau[2]])
    return np.array(cols, dtype=float).T


@dataclass(frozen=True, slots=True)
class Allocation:
    """Result of one allocation.

    ``forces_n`` (n,) rotor thrusts [N], ``rotor_speeds_rad_s`` (n,) [rad/s],
    ``thrust_n`` and ``torque_flu_nm`` (3,) the wrench the forces actually produce (body
    FLU), ``saturated`` True when the request was changed to fit the rotor limits.
    """

    forces_n: np.ndarray
    rotor_speeds_rad_s: np.ndarray
    thrust_n: float
    torque_flu_nm: np.ndarray
    saturated: bool


class Allocator:
    """Pseudo-inverse allocation with attitude-first saturation for one vehicle layout."""

    def __init__(self, vehicle: VehicleConfig) -> None:
        a = wrench_matrix(vehicle)
        if np.linalg.matrix_rank(a, tol=1e-9) < 4:
            raise ValueError(
                "rotor layout cannot produce independent thrust, roll, pitch and yaw "
                f"(wrench matrix rank {np.linalg.matrix_rank(a, tol=1e-9)} < 4)"
            )
        pinv = np.linalg.pinv(a)
        if np.any(pinv[:, 0] <= _EPS):
            raise ValueError("rotor layout: some rotor gets no share of the collective thrust")
        self.n = a.shape[1]
        self.b = float(vehicle.thrust_coefficient)
        self.f_min = self.b * vehicle.omega_min_rad_s**2
        self.f_max = self.b * vehicle.omega_max_rad_s**2
        self.omega_min = float(vehicle.omega_min_rad_s)
        self.omega_max = float(vehicle.omega_max_rad_s)
        self._a = a
        self._a_rows = [tuple(float(x) for x in row) for row in a]
        # Columns of the pseudo-inverse: thrust share, roll, pitch, yaw per rotor.
        self._u_t = [float(x) for x in pinv[:, 0]]
        self._u_x = [float(x) for x in pinv[:, 1]]
        self._u_y = [float(x) for x in pinv[:, 2]]
        self._u_z = [float(x) for x in pinv[:, 3]]

    @property
    def matrix(self) -> np.ndarray:
        """The (4, n) wrench matrix (a copy)."""
        return self._a.copy()

    @property
    def max_thrust_n(self) -> float:
        """Collective thrust with every rotor at its maximum [N]."""
        return self.f_max * sum(self._a_rows[0])

    def allocate(self, thrust_n: float, torque_flu_nm: tuple[float, float, float]) -> Allocation:
        """Rotor forces and speeds for ``thrust_n`` [N] and body torque [N m].

        Raises ValueError if the request is not finite.
        """
        tx, ty, tz = (float(torque_flu_nm[0]), float(torque_flu_nm[1]), float(torque_flu_nm[2]))
        thrust = float(thrust_n)
        if not all(math.isfinite(x) for x in (thrust, tx, ty, tz)):
            raise ValueError(
                f"allocation: non-finite request thrust={thrust!r}, torque={(tx, ty, tz)!r}"
            )
        ut, ux, uy, uz = self._u_t, self._u_x, self._u_y, self._u_z
        rng = range(self.n)
        forces = [ut[i] * thrust + ux[i] * tx + uy[i] * ty + uz[i] * tz for i in rng]
        if min(forces) >= self.f_min - 1e-9 and max(forces) <= self.f_max + 1e-9:
            # inside the limits: the forces give exactly the request (A A^+ = I, rank 4)
            b = self.b
            w = [math.sqrt(f / b) if f > 0.0 else 0.0 for f in forces]
            return Allocation(
                forces_n=np.array(forces),
                rotor_speeds_rad_s=np.array(w),
                thrust_n=thrust,
                torque_flu_nm=np.array((tx, ty, tz)),
                saturated=False,
            )
        rp = [ux[i] * tx + uy[i] * ty for i in rng]
        yw = [uz[i] * tz for i in rng]
        return self._result(self._saturate(thrust, rp, yw), True)

    # -- saturation -------------------------------------------------------------------

    def _thrust_window(self, torque_part: list[float]) -> tuple[float, float]:
        """Interval of collective thrust for which ``u_t T + torque_part`` fits the limits."""
        t_lo, t_hi = -math.inf, math.inf
        for u, r in zip(self._u_t, torque_part, strict=True):
            t_lo = max(t_lo, (self.f_min - r) / u)
            t_hi = min(t_hi, (self.f_max - r) / u)
        return t_lo, t_hi

    def _max_scale(self, fixed: list[float], scaled: list[float]) -> float:
        """Largest s in [0, 1] such that some thrust fits ``fixed + s scaled``.

        Feasible iff for every pair (i, j): (f_min - fixed_i - s scaled_i) / u_i <=
        (f_max - fixed_j - s scaled_j) / u_j, each linear in s.
        """
        s_max = 1.0
        u = self._u_t
        for i in range(self.n):
            for j in range(self.n):
                # c0 + c1 s <= 0
                c0 = (self.f_min - fixed[i]) / u[i] - (self.f_max - fixed[j]) / u[j]
                c1 = -scaled[i] / u[i] + scaled[j] / u[j]
                if c0 > 0.0 and c1 >= 0.0:
                    return 0.0
                if c1 > _EPS:
                    s_max = min(s_max, -c0 / c1)
        return max(0.0, s_max)

    def _saturate(self, thrust: float, rp: list[float], yw: list[float]) -> list[float]:
        torque_part = [rp[i] + yw[i] for i in range(self.n)]
        t_lo, t_hi = self._thrust_window(torque_part)
        if t_lo > t_hi:  # full torques do not fit: scale yaw, then roll/pitch
            zero = [0.0] * self.n
            s_yaw = self._max_scale(rp, yw)
            if s_yaw > 0.0:
                torque_part = [rp[i] + s_yaw * yw[i] for i in range(self.n)]
            else:
                s_rp = self._max_scale(zero, rp)
                torque_part = [s_rp * rp[i] for i in range(self.n)]
            t_lo, t_hi = self._thrust_window(torque_part)
            if t_lo > t_hi:  # numerical corner: meet in the middle
                t_lo = t_hi = 0.5 * (t_lo + t_hi)
        t_new = min(max(thrust, t_lo), t_hi)
        return [self._u_t[i] * t_new + torque_part[i] for i in range(self.n)]

    def _result(self, forces: list[float], saturated: bool) -> Allocation:
        f = [min(max(x, self.f_min), self.f_max) for x in forces]
        w = [min(max(math.sqrt(x / self.b), self.omega_min), self.omega_max) for x in f]
        rows = self._a_rows
        wrench = [sum(row[i] * f[i] for i in range(self.n)) for row in rows]
        return Allocation(
            forces_n=np.array(f),
            rotor_speeds_rad_s=np.array(w),
            thrust_n=wrench[0],
            torque_flu_nm=np.array(wrench[1:]),
            saturated=saturated,
        )
