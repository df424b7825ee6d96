"""The paper's Newton-Euler model of a multicopter in motor algebra (sec. 3, eqs. 39-47).

State ``(M, V_S)``:

- ``M = T(t) R`` (eq. 17, 40) the unit motor of the body pose, body FLU -> world ENU
  (``x_world = R x_body + t``); built with :meth:`Motor.from_rotation_translation`.
- ``V_S = 2 M' ~M`` (eq. 39) the space velocity bivector, coefficients on
  ``(e23, e31, e12, e41, e42, e43)``. In R^3 (the S map) it is
  ``V_S = -S^-1(omega) + I_m S^-1(u)`` with ``omega`` the angular velocity in world
  coordinates and ``u = v - omega x t`` (eq. 40 with its product order corrected): the
  velocity of the body point that is passing through the world origin. The minus sign of
  the rotation part is the algebra's right-handed rotor, ``R = cos(a/2) - sin(a/2) S^-1(n)``.

Dynamics (every reading of a sign was settled against the rigid body, see
``docs/derivation.md`` and ``tests/test_model_vs_plant.py``):

- eq. (41): ``M' = 1/2 V_S M`` (the paper prints ``M V_S``, which holds for the body
  velocity ``V_B = ~M V_S M``; with V_S of eq. (39) the velocity multiplies from the left);
- eqs. (43)-(45): rotor thrust ``F_i = b w_i^2`` along the rotor axis, torque
  ``sum r_i x F_i - s_i c w_i^2 a_i`` (the paper's ``c sum (-1)^i F_i`` is ``c w_i^2``, not
  ``c F_i``), gyroscopic torque ``T_gyro = sum J_R s_i w_i (Omega_B x a_i)``; the Euler
  equation is written in the body frame (where J is constant) and rotated to the world;
- eqs. (46)-(47): ``V_S' = F + U + w`` with the dual parts carrying the moment terms
  ``v x omega + t x omega'`` of ``u' = v' + v x omega + t x omega'``.

Everything here is on plain Python floats (3-vectors as tuples): this module is also the
controller's model in its hot path. Arrays are accepted wherever a vector is expected.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mcopter_offboard.algebra import Motor
from mcopter_offboard.config import VehicleConfig

__all__ = [
    "ModelParams",
    "ModelState",
    "Split",
    "cross",
    "derivative",
    "gyro_torque",
    "mat_t_vec",
    "mat_vec",
    "motor_derivative",
    "predict",
    "quat_to_matrix",
    "rotor_wrench",
    "split",
]

Vec = tuple[float, float, float]
Mat = tuple[Vec, Vec, Vec]


# ---------------------------------------------------------------------------------------
# Small float helpers (no numpy on 3-vectors: this is a hot path)
# ---------------------------------------------------------------------------------------


def cross(a: Sequence[float], b: Sequence[float]) -> Vec:
    """a x b of two 3-vectors."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def mat_vec(m: Mat, v: Sequence[float]) -> Vec:
    """m v for a 3x3 matrix given as rows."""
    return (
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    )


def mat_t_vec(m: Mat, v: Sequence[float]) -> Vec:
    """m^T v for a 3x3 matrix given as rows."""
    return (
        m[0][0] * v[0] + m[1][0] * v[1] + m[2][0] * v[2],
        m[0][1] * v[0] + m[1][1] * v[1] + m[2][1] * v[2],
        m[0][2] * v[0] + m[1][2] * v[1] + m[2][2] * v[2],
    )


def quat_to_matrix(q: Sequence[float]) -> Mat:
    """Rotation matrix (rows) of a unit Hamilton quaternion (w, x, y, z), body -> world."""
    w, x, y, z = q
    xx, yy, zz, xy, xz, yz = x * x, y * y, z * z, x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    return (
        (1.0 - 2.0 * (yy + zz), 2.0 * (xy - wz), 2.0 * (xz + wy)),
        (2.0 * (xy + wz), 1.0 - 2.0 * (xx + zz), 2.0 * (yz - wx)),
        (2.0 * (xz - wy), 2.0 * (yz + wx), 1.0 - 2.0 * (xx + yy)),
    )


def _vec(v: Sequence[float]) -> Vec:
    return (float(v[0]), float(v[1]), float(v[2]))


def _mat(m: np.ndarray) -> Mat:
    return tuple(tuple(float(x) for x in row) for row in m)  # type: ignore[return-value]


# ---------------------------------------------------------------------------------------
# Parameters and state
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class ModelParams:
    """Physical parameters of the model (SI, body FLU).

    ``inertia``/``inertia_inv`` J and J^-1 as row tuples [kg m^2], [1/(kg m^2)];
    per rotor ``force_w2`` (thrust per w^2 along its axis, N s^2), ``torque_w2`` (moment plus
    drag reaction per w^2, N m s^2) and ``momentum_w`` (angular momentum per w, N m s^2).
    """

    mass_kg: float
    gravity_m_s2: float
    inertia: Mat
    inertia_inv: Mat
    force_w2: tuple[Vec, ...]
    torque_w2: tuple[Vec, ...]
    momentum_w: tuple[Vec, ...]

    @classmethod
    def from_vehicle(
        cls, vehicle: VehicleConfig, *, mass_scale: float = 1.0, inertia_scale: float = 1.0
    ) -> ModelParams:
        """Parameters of ``vehicle``, with mass and inertia optionally scaled."""
        j = vehicle.inertia * inertia_scale
        b, c, jr = vehicle.thrust_coefficient, vehicle.drag_coefficient, vehicle.rotor_inertia_kg_m2
        force, torque, momentum = [], [], []
        for rotor in vehicle.rotors:
            r = np.asarray(rotor.position_m, dtype=float)
            a = np.asarray(rotor.axis, dtype=float)
            force.append(_vec(b * a))
            torque.append(_vec(np.cross(r, b * a) - rotor.spin * c * a))  # eq. (45)
            momentum.append(_vec(jr * rotor.spin * a))
        return cls(
            mass_kg=float(vehicle.mass_kg * mass_scale),
            gravity_m_s2=float(vehicle.gravity_m_s2),
            inertia=_mat(j),
            inertia_inv=_mat(np.linalg.inv(j)),
            force_w2=tuple(force),
            torque_w2=tuple(torque),
            momentum_w=tuple(momentum),
        )

    @property
    def n_rotors(self) -> int:
        return len(self.force_w2)


@dataclass(frozen=True, slots=True)
class ModelState:
    """``(M, V_S)`` of sec. 3: pose motor (body -> world) and space velocity (6,) (eq. 39)."""

    M: Motor
    V: tuple[float, float, float, float, float, float]

    @classmethod
    def from_rigid_body(
        cls,
        p_enu: Sequence[float],
        v_enu: Sequence[float],
        q_enu_flu: Sequence[float],
        w_flu: Sequence[float],
    ) -> ModelState:
        """From position [m], velocity [m/s] (world), quaternion (w,x,y,z), body rates [rad/s]."""
        p, v, w_b = _vec(p_enu), _vec(v_enu), _vec(w_flu)
        q = tuple(float(x) for x in q_enu_flu)
        n = math.sqrt(sum(x * x for x in q))
        q = tuple(x / n for x in q)
        M = Motor.from_rotation_translation(q, p)
        omega = mat_vec(quat_to_matrix(q), w_b)
        u = _sub(v, cross(omega, p))  # eq. (40): u = v - omega x t
        return cls(M=M, V=(-omega[0], -omega[1], -omega[2], u[0], u[1], u[2]))

    @property
    def position(self) -> Vec:
        """t, world ENU [m]."""
        return _vec(self.M.translation())

    @property
    def quaternion(self) -> tuple[float, float, float, float]:
        """q_enu_flu (w, x, y, z)."""
        q = self.M.rotation_quaternion()
        return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))

    @property
    def omega_world(self) -> Vec:
        """Angular velocity omega = -S{rotation part of V_S}, world ENU [rad/s]."""
        return (-self.V[0], -self.V[1], -self.V[2])

    @property
    def velocity(self) -> Vec:
        """Velocity of the centre of mass v = u + omega x t, world ENU [m/s]."""
        return _add(self.V[3:6], cross(self.omega_world, self.position))

    @property
    def body_rates(self) -> Vec:
        """Omega_B = R^T omega, body FLU [rad/s]."""
        return mat_t_vec(quat_to_matrix(self.quaternion), self.omega_world)


def _add(a: Sequence[float], b: Sequence[float]) -> Vec:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def _sub(a: Sequence[float], b: Sequence[float]) -> Vec:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _scale(s: float, a: Sequence[float]) -> Vec:
    return (s * a[0], s * a[1], s * a[2])


# ---------------------------------------------------------------------------------------
# Forces and torques, eqs. (43)-(45)
# ---------------------------------------------------------------------------------------


def rotor_wrench(params: ModelParams, rotor_speeds: Sequence[float]) -> tuple[Vec, Vec]:
    """(F_prop, T_prop) of eq. (45), body FLU [N], [N m], for rotor speeds (n,) [rad/s]."""
    fx = fy = fz = tx = ty = tz = 0.0
    for w, f, t in zip(rotor_speeds, params.force_w2, params.torque_w2, strict=True):
        w2 = float(w) * float(w)
        fx += f[0] * w2
        fy += f[1] * w2
        fz += f[2] * w2
        tx += t[0] * w2
        ty += t[1] * w2
        tz += t[2] * w2
    return (fx, fy, fz), (tx, ty, tz)


def gyro_torque(params: ModelParams, w_flu: Sequence[float], rotor_speeds: Sequence[float]) -> Vec:
    """T_gyro = sum_i J_R s_i w_i (Omega_B x a_i) of eq. (45), body FLU [N m]."""
    hx = hy = hz = 0.0
    for w, h in zip(rotor_speeds, params.momentum_w, strict=True):
        hx += h[0] * w
        hy += h[1] * w
        hz += h[2] * w
    return cross(w_flu, (hx, hy, hz))


# ---------------------------------------------------------------------------------------
# The split V_S' = F + U + w, eqs. (46)-(47)
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Split:
    """``V_S' = F + U + w`` (eq. 46), each a 6-bivector on (e23, ..., e43) (eq. 47).

    ``F`` drift (gravity, gyroscopic and Coriolis terms), ``U`` what the rotors command
    (thrust and torque), ``w`` the aerodynamic/unknown wrench.
    """

    F: tuple[float, ...]
    U: tuple[float, ...]
    w: tuple[float, ...]

    @property
    def total(self) -> tuple[float, ...]:
        return tuple(a + b + c for a, b, c in zip(self.F, self.U, self.w, strict=True))


def _bivector_rate(omega_dot: Vec, lin: Vec, t: Vec) -> tuple[float, ...]:
    """Rate bivector ``-S^-1(omega') + I_m S^-1(lin + t x omega')`` (eq. 47 form)."""
    m = _add(lin, cross(t, omega_dot))
    return (-omega_dot[0], -omega_dot[1], -omega_dot[2], m[0], m[1], m[2])


def split(
    params: ModelParams,
    state: ModelState,
    rotor_speeds: Sequence[float],
    aero_accel_enu: Sequence[float] = (0.0, 0.0, 0.0),
    aero_torque_flu: Sequence[float] = (0.0, 0.0, 0.0),
) -> Split:
    """Eq. (47): F, U and w for the state, rotor speeds (n,) [rad/s] and aerodynamic terms.

    ``aero_accel_enu`` is the aerodynamic acceleration -m^-1 R F_aero ~R, world [m/s^2];
    ``aero_torque_flu`` is -T_aero, body [N m].
    """
    q = state.quaternion
    rot = quat_to_matrix(q)
    t = state.position
    omega = state.omega_world
    v = _add(state.V[3:6], cross(omega, t))
    w_b = mat_t_vec(rot, omega)
    f_prop, t_prop = rotor_wrench(params, rotor_speeds)
    t_gyro = gyro_torque(params, w_b, rotor_speeds)
    # Body Euler equation (J constant there), split by source and rotated to the world.
    jw = mat_vec(params.inertia, w_b)
    drift_b = mat_vec(params.inertia_inv, _sub(_scale(-1.0, t_gyro), cross(w_b, jw)))
    ctrl_b = mat_vec(params.inertia_inv, t_prop)
    aero_b = mat_vec(params.inertia_inv, _vec(aero_torque_flu))
    g = (0.0, 0.0, -params.gravity_m_s2)
    F = _bivector_rate(mat_vec(rot, drift_b), _add(g, cross(v, omega)), t)  # eq. (47) F
    U = _bivector_rate(
        mat_vec(rot, ctrl_b), _scale(1.0 / params.mass_kg, mat_vec(rot, f_prop)), t
    )  # eq. (47) U
    w = _bivector_rate(mat_vec(rot, aero_b), _vec(aero_accel_enu), t)  # eq. (47) w
    return Split(F=F, U=U, w=w)


def motor_derivative(M: Motor, V: Sequence[float]) -> Motor:
    """M' = 1/2 V_S M (eq. 41 with the space velocity of eq. 39 on the left)."""
    half_v = Motor(
        (0.0, 0.5 * V[0], 0.5 * V[1], 0.5 * V[2], 0.5 * V[3], 0.5 * V[4], 0.5 * V[5], 0.0)
    )
    return half_v * M


def derivative(
    params: ModelParams,
    state: ModelState,
    rotor_speeds: Sequence[float],
    aero_accel_enu: Sequence[float] = (0.0, 0.0, 0.0),
    aero_torque_flu: Sequence[float] = (0.0, 0.0, 0.0),
) -> tuple[Motor, tuple[float, ...]]:
    """(M', V_S') of the model: eq. (41) and eq. (46)."""
    s = split(params, state, rotor_speeds, aero_accel_enu, aero_torque_flu)
    return motor_derivative(state.M, state.V), s.total


def _axpy(state: ModelState, h: float, dM: Motor, dV: Sequence[float]) -> ModelState:
    c = state.M.coeffs + h * dM.coeffs
    return ModelState(M=Motor(c), V=tuple(a + h * b for a, b in zip(state.V, dV, strict=True)))


def predict(
    params: ModelParams,
    state: ModelState,
    rotor_speeds: Sequence[float],
    dt_s: float,
    *,
    steps: int = 1,
    aero_accel_enu: Sequence[float] = (0.0, 0.0, 0.0),
) -> ModelState:
    """Integrate the model over ``dt_s`` [s] at constant rotor speeds (n,) [rad/s].

    Classical RK4 on the coefficients of (M, V_S) in ``steps`` equal steps; M is
    renormalised to a unit motor after each step.
    """
    h = dt_s / steps
    for _ in range(steps):
        k1 = derivative(params, state, rotor_speeds, aero_accel_enu)
        s2 = _axpy(state, 0.5 * h, *k1)
        k2 = derivative(params, s2, rotor_speeds, aero_accel_enu)
        s3 = _axpy(state, 0.5 * h, *k2)
        k3 = derivative(params, s3, rotor_speeds, aero_accel_enu)
        s4 = _axpy(state, h, *k3)
        k4 = derivative(params, s4, rotor_speeds, aero_accel_enu)
        dM = state.M.coeffs + (h / 6.0) * (
            k1[0].coeffs + 2.0 * (k2[0].coeffs + k3[0].coeffs) + k4[0].coeffs
        )
        dV = tuple(
            v + (h / 6.0) * (a + 2.0 * (b + c) + d)
            for v, a, b, c, d in zip(state.V, k1[1], k2[1], k3[1], k4[1], strict=True)
        )
        state = ModelState(M=Motor(dM).normalized(), V=dV)
    return state
