"""PX4-style cascaded controller: position P -> velocity PID -> attitude P -> body-rate PID.

Modelled on PX4's MulticopterPositionControl (PositionControl.cpp), AttitudeControl.cpp and
RateControl.cpp, in world ENU / body FLU, with physical outputs
(:class:`~mcopter_offboard.config.baseline_gains.PIDGains`):

- v_sp = pp (p_d - p) + v_d; a_sp = vp (v_sp - v) + vi int(v_sp - v) - vd dv/dt + a_d,
  the derivative on the measured velocity through a first-order low-pass (MPC_VELD_LP) and
  the integral clamped (anti-windup);
- thrust vector T = m (a_sp + g e3) with the nominal mass (PX4's hover thrust), tilted at
  most ``tilt_max_rad`` from up (the vertical component kept, as PX4 gives altitude
  priority); collective thrust |T| (PX4: thrust_body z = -|thr_sp|); attitude setpoint from
  the body z along T and the heading psi (PX4's bodyzToAttitude);
- attitude: q_e = q^-1 q_d, rate_sp = 2 ap sign(q_e,w) q_e,xyz + psi_dot R^T e3 (PX4's yaw
  rate feedforward); rate: alpha = rp e_W + ri int e_W - rd dW/dt (filtered), torque
  tau = J alpha (PX4's normalised torque scaled by the nominal inertia).

Both loops run at the controller rate (PX4 runs the rate loop faster, at 400 Hz). Thrust
and torque become rotor speeds through the vehicle's allocation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config import VehicleConfig
from ..config.baseline_gains import PIDGains
from ..config.types import Vec3
from .allocation import Allocator
from .interface import Reference, Setpoint, VehicleState
from .se3 import check_state, desired_attitude, quaternion_from_matrix, rotation_matrix

_E3 = np.array([0.0, 0.0, 1.0])


def attitude_error(q: np.ndarray, q_d: np.ndarray) -> np.ndarray:
    """PX4's attitude error 2 sign(w) (q^-1 q_d)_xyz, body FLU, shape (3,) [rad]."""
    w1, x1, y1, z1 = float(q[0]), -float(q[1]), -float(q[2]), -float(q[3])
    w2, x2, y2, z2 = (float(c) for c in q_d)
    w = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2
    e = np.array(
        [
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )
    return (2.0 if w >= 0.0 else -2.0) * e


def limit_tilt(thrust_enu: np.ndarray, tilt_max_rad: float) -> np.ndarray:
    """``thrust_enu`` with its angle from +z limited to ``tilt_max_rad``, vertical part kept."""
    up = max(float(thrust_enu[2]), 1e-6)
    horizontal = thrust_enu[:2]
    h_norm = float(np.linalg.norm(horizontal))
    h_max = up * math.tan(tilt_max_rad)
    if h_norm <= h_max:
        return np.array([thrust_enu[0], thrust_enu[1], up])
    scale = h_max / h_norm
    return np.array([thrust_enu[0] * scale, thrust_enu[1] * scale, up])


class _Pid:
    """PID on a (3,) error: integral clamped to +-``i_limit`` (in output units), derivative
    of the measurement through a first-order low-pass at ``cutoff_hz``."""

    def __init__(self, p: Vec3, i: Vec3, d: Vec3, i_limit: float, cutoff_hz: float) -> None:
        self._p, self._i, self._d = np.array(p), np.array(i), np.array(d)
        self._i_limit = i_limit
        self._tau_s = 1.0 / (2.0 * math.pi * cutoff_hz)
        self.reset()

    def reset(self) -> None:
        self.integral = np.zeros(3)  # i * int error dt, output units
        self.derivative = np.zeros(3)  # filtered d(measurement)/dt
        self._prev: np.ndarray | None = None

    def step(self, error: np.ndarray, measurement: np.ndarray, dt: float) -> np.ndarray:
        if dt > 0.0 and self._prev is not None:
            raw = (measurement - self._prev) / dt
            self.derivative += (dt / (dt + self._tau_s)) * (raw - self.derivative)
            lim = self._i_limit
            self.integral = np.clip(self.integral + self._i * error * dt, -lim, lim)
        self._prev = measurement
        return self._p * error + self.integral - self._d * self.derivative


@dataclass(frozen=True, slots=True)
class PIDDiagnostics:
    """Internals of the last step: velocity setpoint v_sp (ENU) [m/s], acceleration setpoint
    a_sp (ENU) [m/s^2], velocity integral [m/s^2], attitude error (FLU) [rad], rate setpoint
    (FLU) [rad/s], rate integral [rad/s^2], the wrench requested from the allocation [N, N m]."""

    v_sp: np.ndarray
    a_sp: np.ndarray
    velocity_integral_m_s2: np.ndarray
    e_att: np.ndarray
    w_sp: np.ndarray
    rate_integral_rad_s2: np.ndarray
    thrust_cmd_n: float
    torque_cmd_flu_nm: np.ndarray


class PIDController:
    """The cascade; see the module docstring for the loops and their PX4 counterparts."""

    name = "pid"

    def __init__(self, vehicle: VehicleConfig, gains: PIDGains, allocator: Allocator) -> None:
        self._m = vehicle.mass_kg
        self._g = vehicle.gravity_m_s2
        self._j = vehicle.inertia
        self._gains = gains
        self._pp, self._ap = np.array(gains.position_p), np.array(gains.attitude_p)
        g = gains
        self._velocity = _Pid(
            g.velocity_p,
            g.velocity_i,
            g.velocity_d,
            g.velocity_i_limit_m_s2,
            g.velocity_d_cutoff_hz,
        )
        self._rate = _Pid(g.rate_p, g.rate_i, g.rate_d, g.rate_i_limit_rad_s2, g.rate_d_cutoff_hz)
        self._allocator = allocator
        self.reset()

    def reset(self) -> None:
        """Zero both integrators and derivative filters."""
        self._velocity.reset()
        self._rate.reset()
        self._t_prev: float | None = None
        self._diag: PIDDiagnostics | None = None

    def diagnostics(self) -> PIDDiagnostics | None:
        """Internals of the last :meth:`update` (None before the first)."""
        return self._diag

    def update(self, state: VehicleState, ref: Reference) -> Setpoint:
        """One step of the cascade: state + reference -> rotor speeds, thrust, torque."""
        check_state(state)
        dt = 0.0 if self._t_prev is None else max(state.t_s - self._t_prev, 0.0)
        self._t_prev = state.t_s
        v_sp = self._pp * (ref.p_enu - state.p_enu) + ref.v_enu
        a_sp = self._velocity.step(v_sp - state.v_enu, state.v_enu, dt) + ref.a_enu
        thrust_vec = limit_tilt(self._m * (a_sp + self._g * _E3), self._gains.tilt_max_rad)
        r_d, thrust = desired_attitude(thrust_vec, ref.yaw_rad)
        q_d = quaternion_from_matrix(r_d)
        e_att = attitude_error(state.q_enu_flu, q_d)
        up_in_body = rotation_matrix(state.q_enu_flu)[2, :]  # R^T e3
        w_sp = self._ap * e_att + ref.yaw_rate_rad_s * up_in_body
        alpha = self._rate.step(w_sp - state.w_flu, state.w_flu, dt)
        torque = self._j @ alpha
        alloc = self._allocator.allocate(thrust, torque)
        self._diag = PIDDiagnostics(
            v_sp,
            a_sp,
            self._velocity.integral.copy(),
            e_att,
            w_sp,
            self._rate.integral.copy(),
            thrust,
            torque,
        )
        return Setpoint(
            rotor_speeds_rad_s=alloc.rotor_speeds_rad_s,
            thrust_n=alloc.thrust_n,
            torque_flu_nm=alloc.torque_flu_nm,
            q_enu_flu_d=q_d,
            w_flu_d=w_sp,
            saturated=alloc.saturated,
            collective_thrust_n=float(thrust),
        )
