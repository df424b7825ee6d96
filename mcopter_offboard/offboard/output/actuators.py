"""Actuator-level outputs: SET_ACTUATOR_CONTROL_TARGET.

- ``thrust_torque`` (group 0, what PX4 took up to v1.13, and ``mcopter-sim``):
  ``controls[0:3]`` = body torque FRD in PX4's normalised units (-1..1),
  ``controls[3]`` = normalised collective thrust (0..1, linear in force).
  One unit of normalised torque is ``1 / scale`` N m with PX4's control-allocation
  normalisation of the pseudo-inverse effectiveness matrix (``ControlAllocator``
  ``updateControlAllocationMatrixScale``): roll and pitch share the scale
  ``sqrt(|m|^2 / (nonzero / 2))`` of their mix columns (the larger), yaw uses its column's
  maximum. For the paper's "+" quad that is 15.34 N m roll/pitch and 0.369 N m yaw.
- ``rotors`` (group 1, an ``mcopter-sim`` extension): ``controls[i] = w_i / w_max`` for
  the rotors in configuration order (at most 8).

Neither lets the autopilot stabilise attitude, so there is no open-loop hold: on stale
state the landing goes straight to the autopilot.
"""

from __future__ import annotations

import numpy as np

from ... import frames
from ...config import VehicleConfig
from ...control.interface import Setpoint
from ..vehicle.state import level_attitude
from .outputs import SentOutput
from .thrust import ThrustModel

GROUP_CONTROLS, GROUP_ROTORS = 0, 1


def px4_torque_per_unit(vehicle: VehicleConfig) -> np.ndarray:
    """Body torque FLU (roll, pitch, yaw) [N m] of one unit of PX4 normalised torque."""
    f_max = vehicle.thrust_coefficient * vehicle.omega_max_rad_s**2
    kappa = vehicle.drag_coefficient / vehicle.thrust_coefficient
    cols = []
    for rotor in vehicle.rotors:
        force = f_max * np.asarray(rotor.axis, dtype=float)
        torque = np.cross(np.asarray(rotor.position_m, dtype=float), force) - (
            rotor.spin * kappa * force
        )
        cols.append(np.concatenate([torque, force]))
    mix = np.linalg.pinv(np.array(cols).T, rcond=1e-9)  # (n, 6)
    rp = []
    for axis in (0, 1):
        col = mix[:, axis]
        nonzero = int(np.count_nonzero(np.abs(col) > 1e-3 * max(np.abs(col).max(), 1e-300)))
        rp.append(float(np.sqrt(col @ col / (nonzero / 2.0))) if nonzero else 1.0)
    yaw = float(mix[:, 2].max())
    scale = np.array([max(rp), max(rp), yaw if yaw > 0 else 1.0])
    return 1.0 / scale


class ActuatorOutput:
    """SET_ACTUATOR_CONTROL_TARGET group 0 (thrust_torque) or 1 (rotors)."""

    stabilised = False

    def __init__(
        self,
        mode: str,
        mav: object,
        target: tuple[int, int],
        vehicle: VehicleConfig,
        thrust_model: ThrustModel,
    ) -> None:
        if mode not in ("thrust_torque", "rotors"):
            raise ValueError(f"ActuatorOutput does not encode {mode!r}")
        if mode == "rotors" and vehicle.n_rotors > 8:
            raise ValueError("the rotors output carries at most 8 rotors")
        self.mode = mode
        self.thrust_model = thrust_model
        self.torque_per_unit_nm = px4_torque_per_unit(vehicle)
        self._mav = mav
        self._target = target
        self._n = vehicle.n_rotors
        self._w_max = vehicle.omega_max_rad_s
        self._w_min = vehicle.omega_min_rad_s

    def setpoint(
        self, sp: Setpoint, thrust_n: float, q_enu_flu: np.ndarray, time_ms: int
    ) -> tuple[object, SentOutput]:
        if self.mode == "thrust_torque":
            torque_norm = np.clip(sp.torque_flu_nm / self.torque_per_unit_nm, -1.0, 1.0)
            u = self.thrust_model.normalise(thrust_n)
            controls = np.zeros(8)
            controls[:3] = frames.flu_to_frd(torque_norm)
            controls[3] = u
            return self._message(GROUP_CONTROLS, controls, time_ms, u, sp)
        scale = thrust_n / sp.thrust_n if sp.thrust_n > 1e-9 else 0.0
        omega = np.asarray(sp.rotor_speeds_rad_s, dtype=float) * np.sqrt(max(scale, 0.0))
        controls = np.zeros(8)
        controls[: self._n] = np.clip(omega / self._w_max, self._w_min / self._w_max, 1.0)
        return self._message(GROUP_ROTORS, controls, time_ms, float("nan"), sp)

    def idle(self, yaw_enu_rad: float, time_ms: int) -> tuple[object, SentOutput]:
        controls = np.zeros(8)
        if self.mode == "rotors":
            controls[: self._n] = self._w_min / self._w_max
        group = GROUP_ROTORS if self.mode == "rotors" else GROUP_CONTROLS
        return self._message(group, controls, time_ms, 0.0, None, yaw_enu_rad)

    def level_hold(
        self, yaw_enu_rad: float, thrust_norm: float, time_ms: int
    ) -> tuple[object, SentOutput]:
        raise RuntimeError(f"no open-loop hold with the {self.mode} output")

    def _message(
        self,
        group: int,
        controls: np.ndarray,
        time_ms: int,
        u: float,
        sp: Setpoint | None,
        yaw: float = 0.0,
    ) -> tuple[object, SentOutput]:
        msg = self._mav.set_actuator_control_target_encode(
            int(time_ms) * 1000,
            group,
            self._target[0],
            self._target[1],
            [float(c) for c in controls],
        )
        q = sp.q_enu_flu_d if sp is not None else level_attitude(yaw)
        w = sp.w_flu_d if sp is not None else np.zeros(3)
        return msg, SentOutput(u, q, w, controls)
