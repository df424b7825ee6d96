"""Control allocation: normalised thrust + torque -> rotor speeds, any rotor layout.

Modelled on PX4's control allocator (``ActuatorEffectivenessRotors``,
``ControlAllocationPseudoInverse``, ``ControlAllocationSequentialDesaturation`` with
MC_AIRMODE = 0), computed here in body FLU from the vehicle config:

- Effectiveness ``B`` (6 x n): column i is the wrench of rotor i at full thrust,
  ``[r_i x F_i - s_i (c / b) F_i ; F_i]`` with ``F_i = b omega_max^2 axis_i`` (the rotor
  drag torque of a spin +1 rotor points along -axis, as the config defines spin).
- ``mix = pinv(B)``, then PX4's normalisation: roll and pitch columns share the scale
  ``sqrt(|col|^2 / (nonzero / 2))`` (the larger of the two), yaw is scaled by its column's
  maximum, thrust by the mean of the non-zero entries. One unit of normalised torque is
  therefore ``1 / scale`` N m (:attr:`ControlAllocator.torque_per_unit_nm`); for the paper's
  "+" quad sqrt(2) d F_max = 15.3613 N m roll/pitch and 4 (c / b) F_max = 0.36936 N m yaw.
  This is the simulator's own copy of PX4's normalisation (fly's is
  mcopter_offboard/offboard/actuators.py ``px4_torque_per_unit``), kept apart on purpose
  so that each checks the other; tests/test_sim_personality_facts.py pins both to PX4's
  closed form.
- Per-rotor normalised thrust ``t = mix_n [tau_n; thrust_n]`` with sequential
  desaturation: thrust may only be reduced to unsaturate, then roll, then pitch; yaw is
  added last with a 15 % headroom above full thrust and reduced first. ``t`` is clipped
  to [0, 1] and becomes ``omega_i = omega_max sqrt(t_i)`` (at least ``omega_min``):
  rotor force is linear in ``t`` (``F_i = t_i b omega_max^2``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mcopter_offboard.config import VehicleConfig

#: PX4's MINIMUM_YAW_MARGIN: yaw may use 15 % above full thrust before it is reduced.
MINIMUM_YAW_MARGIN = 0.15
ROLL, PITCH, YAW, THRUST_X, THRUST_Y, THRUST_Z = range(6)


def effectiveness_matrix(vehicle: VehicleConfig) -> np.ndarray:
    """``B`` (6, n): body wrench [N m; N] (FLU) of each rotor at full thrust (t_i = 1)."""
    ratio = vehicle.drag_coefficient / vehicle.thrust_coefficient
    f_max = vehicle.thrust_coefficient * vehicle.omega_max_rad_s**2
    cols = []
    for rotor in vehicle.rotors:
        axis = np.asarray(rotor.axis, dtype=float)
        force = f_max * axis
        torque = np.cross(np.asarray(rotor.position_m, dtype=float), force)
        torque = torque - rotor.spin * ratio * force
        cols.append(np.concatenate([torque, force]))
    return np.array(cols).T


def _scales(mix: np.ndarray) -> np.ndarray:
    """PX4's normalisation scales of the six mix columns (updateControlAllocationMatrixScale)."""
    scale = np.ones(6)
    rp = []
    for axis in (ROLL, PITCH):
        col = mix[:, axis]
        nonzero = int(np.count_nonzero(np.abs(col) > 1e-3 * max(np.abs(col).max(), 1e-300)))
        rp.append(float(np.sqrt(col @ col / (nonzero / 2.0))) if nonzero else 1.0)
    scale[ROLL] = scale[PITCH] = max(rp)
    yaw_max = float(mix[:, YAW].max())
    scale[YAW] = yaw_max if yaw_max > 0 else 1.0
    scale[THRUST_Z] = 1.0
    for axis in (THRUST_Z, THRUST_Y, THRUST_X):
        col = np.abs(mix[:, axis])
        nonzero = col > np.finfo(float).eps * max(col.max(), 1e-300)
        scale[axis] = float(col[nonzero].mean()) if nonzero.any() else scale[THRUST_Z]
    return scale


@dataclass(frozen=True)
class ControlAllocator:
    """PX4-style allocation for one vehicle (nominal parameters; frames FLU)."""

    effectiveness: np.ndarray
    mix: np.ndarray
    scale: np.ndarray
    omega_min_rad_s: float
    omega_max_rad_s: float
    max_thrust_n: float

    @classmethod
    def from_vehicle(cls, vehicle: VehicleConfig) -> ControlAllocator:
        b = effectiveness_matrix(vehicle)
        raw = np.linalg.pinv(b, rcond=1e-9)
        raw[np.abs(raw) < 1e-12 * np.abs(raw).max()] = 0.0
        scale = _scales(raw)
        mix = raw / scale
        for arr in (b, mix, scale):
            arr.flags.writeable = False
        return cls(
            effectiveness=b,
            mix=mix,
            scale=scale,
            omega_min_rad_s=vehicle.omega_min_rad_s,
            omega_max_rad_s=vehicle.omega_max_rad_s,
            max_thrust_n=vehicle.max_thrust_n,
        )

    @property
    def n_rotors(self) -> int:
        return self.mix.shape[0]

    @property
    def torque_per_unit_nm(self) -> np.ndarray:
        """Body torque (roll, pitch, yaw) [N m] of one unit of normalised torque."""
        return 1.0 / self.scale[:3]

    @property
    def ardupilot_torque_per_unit_nm(self) -> np.ndarray:
        """Body torque (roll, pitch, yaw) [N m] of one unit of ArduPilot's rate-loop output:
        AP_MotorsMatrix scales each axis' motor factors to at most 0.5 of a motor's full
        thrust (``normalise_rpy_factors``), so one unit is ``0.5 sum(B_i^2) / max|B_i|``
        over the rotors' full-thrust torques ``B_i`` (the SITL "+" quad: 6.60 N m roll and
        pitch, 0.660 N m yaw)."""
        b = np.abs(self.effectiveness[:3])
        return 0.5 * (b**2).sum(axis=1) / b.max(axis=1)

    def allocate(self, torque_n: np.ndarray, thrust_rel: float) -> tuple[np.ndarray, bool]:
        """Per-rotor normalised thrust ``t`` (n,) in [0, 1] and whether it saturated.

        ``torque_n`` normalised body torque FLU (roll, pitch, yaw); ``thrust_rel`` the
        collective thrust as a fraction of ``max_thrust_n`` (along body +z).
        """
        roll, pitch, yaw, thrust = self._columns
        tx, ty, tz = float(torque_n[0]), float(torque_n[1]), float(torque_n[2])
        tt = float(thrust_rel) * self._thrust_unit
        ideal = [
            r * tx + p * ty + y * tz + c * tt for r, p, y, c in zip(*self._columns, strict=True)
        ]
        t = [r * tx + p * ty + c * tt for r, p, c in zip(roll, pitch, thrust, strict=True)]
        lo, hi = 0.0, 1.0
        t = _desaturate(t, thrust, lo, hi, reduce_only=True)
        t = _desaturate(t, roll, lo, hi)
        t = _desaturate(t, pitch, lo, hi)
        t = [x + y * tz for x, y in zip(t, yaw, strict=True)]
        t = _desaturate(t, yaw, lo, hi + (hi - lo) * MINIMUM_YAW_MARGIN)
        t = _desaturate(t, thrust, lo, hi, reduce_only=True)
        saturated = any(abs(a - b) > 1e-9 for a, b in zip(t, ideal, strict=True)) or not all(
            lo - 1e-9 <= x <= hi + 1e-9 for x in t
        )
        return np.clip(np.array(t), lo, hi), saturated

    @property
    def _columns(self) -> tuple[tuple[float, ...], ...]:
        """Mix columns roll, pitch, yaw, thrust z as float tuples (cached)."""
        cols = self.__dict__.get("_cols")
        if cols is None:
            cols = tuple(
                tuple(float(x) for x in self.mix[:, k]) for k in (ROLL, PITCH, YAW, THRUST_Z)
            )
            object.__setattr__(self, "_cols", cols)
        return cols

    @property
    def _thrust_unit(self) -> float:
        return self.max_thrust_n * float(self.scale[THRUST_Z])

    def rotor_speeds(self, t: np.ndarray) -> np.ndarray:
        """Rotor speeds [rad/s] for per-rotor normalised thrust ``t`` (F_i = t_i F_max)."""
        omega = self.omega_max_rad_s * np.sqrt(np.clip(t, 0.0, 1.0))
        return np.maximum(omega, self.omega_min_rad_s)

    def wrench(self, t: np.ndarray) -> np.ndarray:
        """Body wrench [N m; N] (6,) FLU of per-rotor normalised thrust ``t``."""
        return self.effectiveness @ t


def _gain(vector: Sequence[float], t: Sequence[float], lo: float, hi: float) -> float:
    """PX4's computeDesaturationGain: k_min + k_max over the saturated entries."""
    k_min = k_max = 0.0
    for v, x in zip(vector, t, strict=True):
        if abs(v) < 1e-7:
            continue
        if x < lo:
            k = (lo - x) / v
            k_min, k_max = min(k_min, k), max(k_max, k)
        if x > hi:
            k = (hi - x) / v
            k_min, k_max = min(k_min, k), max(k_max, k)
    return k_min + k_max


def _desaturate(
    t: list[float], vector: Sequence[float], lo: float, hi: float, *, reduce_only: bool = False
) -> list[float]:
    """PX4's desaturateActuators: move ``t`` along ``vector`` to reduce saturation (twice).

    ``reduce_only`` (thrust): only moves that lower the outputs (negative gain along the
    positive thrust column) are applied.
    """
    for factor in (1.0, 0.5):
        if lo <= min(t) and max(t) <= hi:
            return t
        gain = factor * _gain(vector, t, lo, hi)
        if reduce_only and gain > 0.0:
            return t
        if gain != 0.0:
            t = [x + gain * v for x, v in zip(t, vector, strict=True)]
    return t
