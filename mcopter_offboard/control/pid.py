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
and torque become rotor speeds through the vehicle's allocation. Written once on
components (:mod:`.ops`): :class:`PIDController` steps one vehicle's floats,
:func:`batch_pid` N vehicles' arrays (each member its own gains and vehicle).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..config import VehicleConfig
from ..config.baseline_gains import PIDGains
from ..frames import quat_product
from ..model import mat_vec, quat_to_matrix
from . import reference
from .allocation import Allocator, BatchAllocator
from .batch import BatchLawController, Inputs, Outputs, SingleLaw
from .interface import Reference
from .ops import FLOATS, Ops, Scalar, stack_members
from .se3 import desired_attitude, quaternion_from_matrix

__all__ = ["PIDController", "PIDLaw", "attitude_error", "batch_pid", "limit_tilt"]

Vec = tuple[Scalar, Scalar, Scalar]


def attitude_error(q: Sequence[Scalar], q_d: Sequence[Scalar], ops: Ops = FLOATS) -> Vec:
    """PX4's attitude error 2 sign(w) (q^-1 q_d)_xyz, body FLU [rad]."""
    w, x, y, z = quat_product((q[0], -q[1], -q[2], -q[3]), q_d)
    k = ops.where(w >= 0.0, 2.0, -2.0)
    return (k * x, k * y, k * z)


def limit_tilt(thrust_enu: Sequence[Scalar], tilt_max_rad: Scalar, ops: Ops = FLOATS) -> Vec:
    """``thrust_enu`` with its angle from +z limited to ``tilt_max_rad``, vertical part kept
    (at least 1e-6 N up): :func:`.reference.limit_tilt`."""
    return reference.limit_tilt(thrust_enu, tilt_max_rad, 1e-6, ops)


@dataclass(frozen=True, slots=True)
class PidState:
    """One PID's memory: ``integral`` i int error [output units], ``derivative`` the
    filtered d(measurement)/dt, ``prev`` the last measurement (None before the first)."""

    integral: Vec
    derivative: Vec
    prev: Vec | None = None


@dataclass(frozen=True, slots=True)
class PidGains:
    """One PID's gains per axis, ``i_limit`` on the integral and the low-pass ``tau_s``."""

    p: Vec
    i: Vec
    d: Vec
    i_limit: float
    tau_s: float


def pid_step(
    g: PidGains, st: PidState, error: Vec, measurement: Vec, dt: Scalar, ops: Ops
) -> tuple[Vec, PidState]:
    """``p e + i int e - d dm/dt`` (the derivative of the measurement through a first-order
    low-pass at ``tau_s``, the integral clamped to +-``i_limit``); nothing integrates on
    the first sample or a zero step."""
    if st.prev is None:
        run: Scalar = False
        prev = measurement
    else:
        run = dt > 0.0
        prev = st.prev
    h = ops.where(run, dt, 0.0)
    gain = h / (h + g.tau_s)
    step = ops.where(run, dt, 1.0)
    lim = g.i_limit
    deriv, integral, out = [], [], []
    for k in range(3):
        raw = (measurement[k] - prev[k]) / step
        dk = ops.where(run, st.derivative[k] + gain * (raw - st.derivative[k]), st.derivative[k])
        ik = ops.minimum(ops.maximum(st.integral[k] + g.i[k] * error[k] * h, -lim), lim)
        ik = ops.where(run, ik, st.integral[k])
        deriv.append(dk)
        integral.append(ik)
        out.append(g.p[k] * error[k] + ik - g.d[k] * dk)
    return tuple(out), PidState(tuple(integral), tuple(deriv), measurement)


@dataclass(frozen=True, slots=True)
class PIDDiagnostics:
    """Internals of the last step: velocity setpoint v_sp (ENU) [m/s], acceleration setpoint
    a_sp (ENU) [m/s^2], velocity integral [m/s^2], attitude error (FLU) [rad], rate setpoint
    (FLU) [rad/s], rate integral [rad/s^2], the wrench requested from the allocation [N, N m]."""

    v_sp: Vec
    a_sp: Vec
    velocity_integral_m_s2: Vec
    e_att: Vec
    w_sp: Vec
    rate_integral_rad_s2: Vec
    thrust_cmd_n: Scalar
    torque_cmd_flu_nm: Vec


@dataclass(frozen=True, slots=True)
class PIDState:
    """The cascade's memory: both PIDs and the last stamp [s]."""

    velocity: PidState
    rate: PidState
    t_prev_s: float | None = None


@dataclass(frozen=True, slots=True)
class _Constants:
    mass: float
    gravity: float
    inertia: tuple[Vec, Vec, Vec]
    position_p: Vec
    attitude_p: Vec
    tilt_max_rad: float
    omega_min: float


def _pid_gains(p: Vec, i: Vec, d: Vec, i_limit: float, cutoff_hz: float) -> PidGains:
    return PidGains(p, i, d, i_limit, 1.0 / (2.0 * math.pi * cutoff_hz))


class PIDLaw:
    """The cascade for one or N members (one vehicle and gains each; ``ops`` as
    :class:`~.motor_sta.MotorSTALaw`)."""

    name = "pid"

    def __init__(
        self,
        vehicles: Sequence[VehicleConfig],
        gains: Sequence[PIDGains],
        ops: Ops = FLOATS,
        allocator: Allocator | None = None,
    ) -> None:
        if not len(vehicles) == len(gains) >= 1:
            raise ValueError("pid: give one vehicle and gains per member (>= 1)")
        self.ops = ops
        self.members = len(vehicles)
        self.n_rotors = vehicles[0].n_rotors
        pairs = list(zip(vehicles, gains, strict=True))
        self.c = stack_members([
            _Constants(v.mass_kg, v.gravity_m_s2, tuple(tuple(float(x) for x in row)
                       for row in v.inertia), g.position_p, g.attitude_p, g.tilt_max_rad,
                       v.omega_min_rad_s)
            for v, g in pairs
        ])  # fmt: skip
        self.velocity = stack_members([
            _pid_gains(g.velocity_p, g.velocity_i, g.velocity_d, g.velocity_i_limit_m_s2,
                       g.velocity_d_cutoff_hz) for _, g in pairs
        ])  # fmt: skip
        self.rate = stack_members([
            _pid_gains(g.rate_p, g.rate_i, g.rate_d, g.rate_i_limit_rad_s2, g.rate_d_cutoff_hz)
            for _, g in pairs
        ])  # fmt: skip
        self.allocator = allocator or (
            Allocator(vehicles[0]) if ops is FLOATS else BatchAllocator(vehicles)
        )
        self._zero = 0.0 if ops is FLOATS else np.zeros(self.members)

    def initial(self) -> PIDState:
        """Both integrators and derivative filters at zero, no previous sample."""
        z3 = (self._zero,) * 3
        return PIDState(PidState(z3, z3), PidState(z3, z3))

    def idle_speeds(self) -> Scalar:
        """The minimum rotor speed [rad/s] of each member."""
        return self.c.omega_min

    def advance(
        self, law: PIDState, x: Inputs, ref: Reference
    ) -> tuple[Outputs, PIDState, PIDDiagnostics]:
        """One step of the cascade on components: outputs, next state, diagnostics."""
        ops, c = self.ops, self.c
        dt = 0.0 if law.t_prev_s is None else ops.maximum(x.t_s - law.t_prev_s, 0.0)
        pd, vd, ad = ref.p_enu.tolist(), ref.v_enu.tolist(), ref.a_enu.tolist()
        v_sp = tuple(c.position_p[i] * (pd[i] - x.p[i]) + vd[i] for i in range(3))
        v_err = tuple(v_sp[i] - x.v[i] for i in range(3))
        acc, vel = pid_step(self.velocity, law.velocity, v_err, x.v, dt, ops)
        a_sp = tuple(acc[i] + ad[i] for i in range(3))
        m = c.mass
        thrust_vec = limit_tilt(
            (m * a_sp[0], m * a_sp[1], m * (a_sp[2] + c.gravity)), c.tilt_max_rad, ops
        )
        r_d, thrust = desired_attitude(thrust_vec, float(ref.yaw_rad), ops)
        q_d = quaternion_from_matrix(r_d, ops)
        e_att = attitude_error(x.q, q_d, ops)
        up_in_body = quat_to_matrix(x.q)[2]  # R^T e3
        yr = float(ref.yaw_rate_rad_s)
        w_sp = tuple(c.attitude_p[i] * e_att[i] + yr * up_in_body[i] for i in range(3))
        w_err = tuple(w_sp[i] - x.w[i] for i in range(3))
        alpha, rate = pid_step(self.rate, law.rate, w_err, x.w, dt, ops)
        torque = mat_vec(c.inertia, alpha)
        _, speeds, thrust_out, torque_out, saturated = self.allocator.parts(thrust, torque)
        out = Outputs(speeds, thrust_out, torque_out, q_d, w_sp, saturated, thrust)
        diag = PIDDiagnostics(v_sp, a_sp, vel.integral, e_att, w_sp, rate.integral, thrust,
                              torque)  # fmt: skip
        return out, PIDState(vel, rate, x.t_s), diag


class PIDController(SingleLaw, PIDLaw):
    """The cascade for one vehicle (floats); see the module docstring for the loops and
    their PX4 counterparts."""

    def __init__(self, vehicle: VehicleConfig, gains: PIDGains, allocator: Allocator) -> None:
        super().__init__([vehicle], [gains], FLOATS, allocator)
        self.reset()


def batch_pid(
    name: str, vehicles: Sequence[VehicleConfig], gains: Sequence[PIDGains]
) -> BatchLawController:
    """N members of the cascade (one vehicle and gains each) as a batch controller."""
    return BatchLawController(name, len(vehicles), lambda ops: PIDLaw(vehicles, gains, ops))
