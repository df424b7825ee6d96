"""The plant's state as an immutable value, world ENU / body FLU, SI units.

Inside the integrator the state is a flat tuple of components (see :data:`N_RIGID`):
``(px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz, omega_1, ..., omega_n)``, each a
float (one vehicle) or an ``(N,)`` array (a batch). :class:`RigidBodyState` is the public,
numpy face of one vehicle's state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mcopter_offboard.config import VehicleConfig

#: Number of rigid-body components before the rotor speeds in the flat state tuple.
N_RIGID = 13
#: Slices of the flat state tuple.
POSITION, VELOCITY, QUATERNION, RATES = slice(0, 3), slice(3, 6), slice(6, 10), slice(10, 13)
ROTORS = slice(13, None)
_FIELDS = ("p_enu", "v_enu", "q_enu_flu", "w_flu", "omega_rad_s")


@dataclass(frozen=True, slots=True)
class RigidBodyState:
    """State of one vehicle.

    ``p_enu`` (3,) position [m], ``v_enu`` (3,) velocity [m/s] (both world ENU),
    ``q_enu_flu`` (4,) unit quaternion (w, x, y, z) rotating body FLU to world ENU,
    ``w_flu`` (3,) body rates [rad/s], ``omega_rad_s`` (n,) rotor speed magnitudes [rad/s].
    """

    p_enu: np.ndarray
    v_enu: np.ndarray
    q_enu_flu: np.ndarray
    w_flu: np.ndarray
    omega_rad_s: np.ndarray

    def __post_init__(self) -> None:
        for name, size in (("p_enu", 3), ("v_enu", 3), ("q_enu_flu", 4), ("w_flu", 3)):
            value = np.array(getattr(self, name), dtype=float)
            if value.shape != (size,):
                raise ValueError(f"{name} must have shape ({size},), got {value.shape}")
            value.flags.writeable = False
            object.__setattr__(self, name, value)
        omega = np.array(self.omega_rad_s, dtype=float).reshape(-1)
        omega.flags.writeable = False
        object.__setattr__(self, "omega_rad_s", omega)
        norm = float(np.linalg.norm(self.q_enu_flu))
        if not abs(norm - 1.0) < 1e-6:
            raise ValueError(f"q_enu_flu must be a unit quaternion (norm {norm:.9g})")

    @classmethod
    def hover(
        cls, vehicle: VehicleConfig, p_enu: tuple[float, float, float], yaw_rad: float = 0.0
    ) -> RigidBodyState:
        """At rest at ``p_enu`` [m], level, heading ``yaw_rad`` (ENU), rotors at the hover speed."""
        return cls._level_at_rest(p_enu, yaw_rad, vehicle.n_rotors, vehicle.omega_hover_rad_s)

    @classmethod
    def at_rest(
        cls, vehicle: VehicleConfig, p_enu: tuple[float, float, float], yaw_rad: float = 0.0
    ) -> RigidBodyState:
        """At rest at ``p_enu`` [m], level, heading ``yaw_rad`` (ENU), rotors at ``omega_min``."""
        return cls._level_at_rest(p_enu, yaw_rad, vehicle.n_rotors, vehicle.omega_min_rad_s)

    @classmethod
    def _level_at_rest(
        cls, p_enu: tuple[float, float, float], yaw_rad: float, n_rotors: int, omega_rad_s: float
    ) -> RigidBodyState:
        """Zero velocity and rates, level, heading ``yaw_rad``, every rotor at ``omega_rad_s``."""
        return cls(
            p_enu=np.asarray(p_enu, dtype=float),
            v_enu=np.zeros(3),
            q_enu_flu=yaw_quaternion(yaw_rad),
            w_flu=np.zeros(3),
            omega_rad_s=np.full(n_rotors, omega_rad_s),
        )

    def to_tuple(self) -> tuple[float, ...]:
        """The flat component tuple used by the integrator."""
        return tuple(
            float(x)
            for x in (
                *self.p_enu,
                *self.v_enu,
                *self.q_enu_flu,
                *self.w_flu,
                *self.omega_rad_s,
            )
        )

    @classmethod
    def from_tuple(cls, y: tuple[float, ...] | np.ndarray) -> RigidBodyState:
        """Inverse of :meth:`to_tuple`, trusting the integrator's state (no checks: it is
        called every physics step). The fields are read-only views of one fresh array."""
        a = np.array(y, dtype=float)
        a.flags.writeable = False
        obj = object.__new__(cls)
        for name, part in zip(
            _FIELDS, (POSITION, VELOCITY, QUATERNION, RATES, ROTORS), strict=True
        ):
            object.__setattr__(obj, name, a[part])
        return obj


def yaw_quaternion(yaw_rad: float) -> np.ndarray:
    """Level attitude with heading ``yaw_rad`` (rotation about ENU z), (w, x, y, z)."""
    return np.array([math.cos(yaw_rad / 2.0), 0.0, 0.0, math.sin(yaw_rad / 2.0)])


def rotation_matrix(q_wxyz: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) of a unit quaternion (w, x, y, z); body -> world."""
    w, x, y, z = (float(c) for c in q_wxyz)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
