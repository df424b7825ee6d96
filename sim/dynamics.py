"""Newton-Euler rigid body with rotors: one state derivative and one RK4 for floats and arrays.

Written with ``+ - * /`` and a ``sqrt`` passed in, on a flat tuple of components (see
:mod:`mcopter_sim.state`), so the same code integrates one vehicle on Python floats (fast:
no numpy overhead on 3-vectors) and N vehicles on ``(N,)`` arrays (structure of arrays).
Parameters may likewise be floats or ``(N,)`` arrays.

Equations (world ENU, body FLU, R = R(q) body -> world, Omega = body rates):

    p'     = v
    v'     = R (F_rotors + F_drag) / m + a_aero - g e3
    q'     = 1/2 q (0, Omega)                                   (Hamilton product)
    J Omega' = T_rotors - K_ang Omega - Omega x (J Omega + h) - sum J_R s_i w_i' a_i
    w_i'   = (w_cmd,i - w_i) / tau                              (tau = 0: w_i = w_cmd,i)

with F_rotors = sum b w_i^2 a_i, T_rotors = sum (r_i x b a_i - s_i c a_i) w_i^2,
h = sum J_R s_i w_i a_i (rotor angular momentum), F_drag = -(k_lin + k_quad |u|) u on the
body-frame airspeed u = R^T (v - wind), K_ang = diag(k_ang) the rotational drag [N m s/rad]
(body FLU), a_aero the additive aerodynamic acceleration.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mcopter_offboard.config import VehicleConfig
from mcopter_offboard.config.scenario import DragConfig

from .rotors import RotorCoefficients, RotorSet
from .state import N_RIGID

#: A float (one vehicle) or an (N,) array (a batch).
Scalar = Any
State = Sequence[Scalar]


@dataclass(frozen=True, slots=True)
class Params:
    """Everything the derivative needs; each number a float or an ``(N,)`` array.

    ``inertia`` and ``inertia_inv`` are (xx, xy, xz, yy, yz, zz) of J and J^-1, body FLU
    [kg m^2] and [1/(kg m^2)]; ``rotors`` per rotor :data:`RotorCoefficients`;
    ``inv_tau`` 1/tau [1/s] (0 for ideal motors); ``drag_lin`` [N s/m] and ``drag_quad``
    [N s^2/m^2] per body axis; ``has_drag`` a plain bool (structure, not data);
    ``drag_ang`` [N m s/rad] per body axis (rotational drag, ``T = -k_ang Omega``).
    """

    inv_mass: Scalar
    gravity: Scalar
    inertia: tuple[Scalar, ...]
    inertia_inv: tuple[Scalar, ...]
    rotors: tuple[tuple[Scalar, ...], ...]
    inv_tau: Scalar
    drag_lin: tuple[Scalar, Scalar, Scalar]
    drag_quad: tuple[Scalar, Scalar, Scalar]
    has_drag: bool
    drag_ang: tuple[Scalar, Scalar, Scalar] = (0.0, 0.0, 0.0)
    #: Derived structure (plain Python, not data): per rotor the non-zero terms
    #: ((index, coefficient) of w^2, of w, of w'), indices into (fx fy fz tx ty tz hx hy hz).
    rotor_terms: tuple = field(init=False)
    lateral_force: bool = field(init=False)
    diagonal_inertia: bool = field(init=False)
    lagged: bool = field(init=False)
    rotational_drag: bool = field(init=False)

    def __post_init__(self) -> None:
        terms = tuple(
            (
                tuple((j, c[j]) for j in range(6) if _nonzero(c[j])),
                tuple((j, c[j]) for j in range(6, 9) if _nonzero(c[j])),
                tuple((j - 3, c[j]) for j in range(6, 9) if _nonzero(c[j])),
            )
            for c in self.rotors
        )
        lateral = any(j < 2 for w2_terms, _, _ in terms for j, _ in w2_terms)
        object.__setattr__(self, "rotor_terms", terms)
        object.__setattr__(self, "lateral_force", lateral or self.has_drag)
        off_diagonal = (1, 2, 4)
        object.__setattr__(
            self,
            "diagonal_inertia",
            not any(
                _nonzero(self.inertia[i]) or _nonzero(self.inertia_inv[i]) for i in off_diagonal
            ),
        )
        object.__setattr__(self, "lagged", _nonzero(self.inv_tau))
        object.__setattr__(self, "rotational_drag", any(_nonzero(k) for k in self.drag_ang))

    @classmethod
    def from_vehicle(
        cls,
        vehicle: VehicleConfig,
        drag: DragConfig | None = None,
        *,
        mass_scale: float = 1.0,
        inertia_scale: float = 1.0,
    ) -> Params:
        """Parameters of ``vehicle`` with mass and inertia scaled (a parameter event)."""
        drag = drag or DragConfig()
        j = vehicle.inertia * inertia_scale
        j_inv = np.linalg.inv(j)
        tau = vehicle.motor_time_constant_s
        coeffs: tuple[RotorCoefficients, ...] = RotorSet.from_vehicle(vehicle).coefficients()
        return cls(
            inv_mass=1.0 / (vehicle.mass_kg * mass_scale),
            gravity=float(vehicle.gravity_m_s2),
            inertia=_sym6(j),
            inertia_inv=_sym6(j_inv),
            rotors=coeffs,
            inv_tau=0.0 if tau == 0.0 else 1.0 / tau,
            drag_lin=tuple(float(k) for k in drag.linear_n_s_m),  # type: ignore[arg-type]
            drag_quad=tuple(float(k) for k in drag.quadratic_n_s2_m2),  # type: ignore[arg-type]
            has_drag=not drag.is_zero,
            drag_ang=tuple(float(k) for k in drag.angular_n_m_s_rad),  # type: ignore[arg-type]
        )

    @property
    def ideal_motors(self) -> bool:
        return not self.lagged


def _nonzero(c: Scalar) -> bool:
    """Whether a coefficient (float or array) is non-zero anywhere."""
    return bool(np.any(np.asarray(c) != 0.0))


def _column(values: Sequence[float]) -> Scalar:
    """N per-vehicle values as a float when they are all equal, else an (N,) array."""
    first = values[0]
    if all(v == first for v in values):
        return float(first)
    return np.array(values, dtype=float)


def _sym6(m: np.ndarray) -> tuple[float, ...]:
    return (
        float(m[0, 0]),
        float(m[0, 1]),
        float(m[0, 2]),
        float(m[1, 1]),
        float(m[1, 2]),
        float(m[2, 2]),
    )


def stack_params(params: Sequence[Params]) -> Params:
    """One :class:`Params` of ``(N,)`` arrays from N single-vehicle ones (same rotor count)."""
    first = params[0]
    if all(p is first for p in params):
        return first
    if any(len(p.rotors) != len(first.rotors) for p in params):
        raise ValueError("a batch needs the same number of rotors on every vehicle")
    if any(p.ideal_motors != first.ideal_motors for p in params):
        raise ValueError("a batch needs either ideal motors everywhere or lag everywhere")

    col = _column

    def cols(get: Callable[[Params], tuple[float, ...]]) -> tuple[Scalar, ...]:
        return tuple(col(v) for v in zip(*(get(p) for p in params), strict=True))

    rotors = tuple(
        tuple(col(v) for v in zip(*(p.rotors[i] for p in params), strict=True))
        for i in range(len(first.rotors))
    )
    return Params(
        inv_mass=col([p.inv_mass for p in params]),
        gravity=col([p.gravity for p in params]),
        inertia=cols(lambda p: p.inertia),
        inertia_inv=cols(lambda p: p.inertia_inv),
        rotors=rotors,
        inv_tau=col([p.inv_tau for p in params]),
        drag_lin=cols(lambda p: p.drag_lin),  # type: ignore[arg-type]
        drag_quad=cols(lambda p: p.drag_quad),  # type: ignore[arg-type]
        has_drag=any(p.has_drag for p in params),
        drag_ang=cols(lambda p: p.drag_ang),  # type: ignore[arg-type]
    )


def derivative(
    y: State,
    cmd: Sequence[Scalar],
    wind: Sequence[Scalar],
    accel: Sequence[Scalar],
    p: Params,
    sqrt: Callable[[Scalar], Scalar],
) -> tuple[Scalar, ...]:
    """d/dt of the flat state ``y`` (see module doc).

    ``cmd`` rotor speed commands [rad/s] (already clipped), ``wind`` world ENU wind [m/s],
    ``accel`` additive aerodynamic acceleration, world ENU [m/s^2]; ``sqrt`` is
    ``math.sqrt`` for floats or ``numpy.sqrt`` for arrays.
    """
    vx, vy, vz, qw, qx, qy, qz, wx, wy, wz = y[3:N_RIGID]
    omegas = y[N_RIGID:]

    # Rotors: body force and torque, angular momentum, motor lag and its reaction torque
    # -J_R s_i w_i' a_i; only the structurally non-zero terms are summed.
    acc: list[Scalar] = [0.0] * 9  # fx fy fz tx ty tz hx hy hz
    domegas = []
    lagged, inv_tau = p.lagged, p.inv_tau
    zero = None if lagged else 0.0 * omegas[0]  # ideal motors: w_i' = 0
    for w_i, c_i, (w2_terms, w_terms, dw_terms) in zip(omegas, cmd, p.rotor_terms, strict=True):
        w2 = w_i * w_i
        for j, c in w2_terms:
            acc[j] = acc[j] + c * w2
        for j, c in w_terms:
            acc[j] = acc[j] + c * w_i
        if lagged:
            dw_i = (c_i - w_i) * inv_tau
            for j, c in dw_terms:
                acc[j] = acc[j] - c * dw_i
        else:
            dw_i = zero
        domegas.append(dw_i)
    fx, fy, fz, tx, ty, tz, hx, hy, hz = acc
    if p.rotational_drag:
        kax, kay, kaz = p.drag_ang
        tx, ty, tz = tx - kax * wx, ty - kay * wy, tz - kaz * wz

    # Rotation matrix body -> world (only its third column for pure body-z forces).
    xx, yy = qx * qx, qy * qy
    xz, yz = qx * qz, qy * qz
    wx_, wy_ = qw * qx, qw * qy
    r02 = 2.0 * (xz + wy_)
    r12 = 2.0 * (yz - wx_)
    r22 = 1.0 - 2.0 * (xx + yy)
    inv_m = p.inv_mass
    if p.lateral_force:
        zz, xy, wz_ = qz * qz, qx * qy, qw * qz
        r00 = 1.0 - 2.0 * (yy + zz)
        r01 = 2.0 * (xy - wz_)
        r10 = 2.0 * (xy + wz_)
        r11 = 1.0 - 2.0 * (xx + zz)
        r20 = 2.0 * (xz - wy_)
        r21 = 2.0 * (yz + wx_)
        if p.has_drag:
            ux, uy, uz = vx - wind[0], vy - wind[1], vz - wind[2]
            bx = r00 * ux + r10 * uy + r20 * uz
            by = r01 * ux + r11 * uy + r21 * uz
            bz = r02 * ux + r12 * uy + r22 * uz
            speed = sqrt(bx * bx + by * by + bz * bz)
            (klx, kly, klz), (kqx, kqy, kqz) = p.drag_lin, p.drag_quad
            fx = fx - (klx + kqx * speed) * bx
            fy = fy - (kly + kqy * speed) * by
            fz = fz - (klz + kqz * speed) * bz
        ax = (r00 * fx + r01 * fy + r02 * fz) * inv_m + accel[0]
        ay = (r10 * fx + r11 * fy + r12 * fz) * inv_m + accel[1]
        az = (r20 * fx + r21 * fy + r22 * fz) * inv_m + accel[2] - p.gravity
    else:
        fz_m = fz * inv_m
        ax = r02 * fz_m + accel[0]
        ay = r12 * fz_m + accel[1]
        az = r22 * fz_m + accel[2] - p.gravity

    # Euler: J Omega' = T - Omega x (J Omega + h).
    jxx, jxy, jxz, jyy, jyz, jzz = p.inertia
    ixx, ixy, ixz, iyy, iyz, izz = p.inertia_inv
    if p.diagonal_inertia:
        lx = jxx * wx + hx
        ly = jyy * wy + hy
        lz = jzz * wz + hz
    else:
        lx = jxx * wx + jxy * wy + jxz * wz + hx
        ly = jxy * wx + jyy * wy + jyz * wz + hy
        lz = jxz * wx + jyz * wy + jzz * wz + hz
    mx = tx - (wy * lz - wz * ly)
    my = ty - (wz * lx - wx * lz)
    mz = tz - (wx * ly - wy * lx)
    if p.diagonal_inertia:
        dwx, dwy, dwz = ixx * mx, iyy * my, izz * mz
    else:
        dwx = ixx * mx + ixy * my + ixz * mz
        dwy = ixy * mx + iyy * my + iyz * mz
        dwz = ixz * mx + iyz * my + izz * mz

    # q' = 1/2 q (0, Omega).
    dqw = -0.5 * (qx * wx + qy * wy + qz * wz)
    dqx = 0.5 * (qw * wx + qy * wz - qz * wy)
    dqy = 0.5 * (qw * wy - qx * wz + qz * wx)
    dqz = 0.5 * (qw * wz + qx * wy - qy * wx)

    return (vx, vy, vz, ax, ay, az, dqw, dqx, dqy, dqz, dwx, dwy, dwz, *domegas)


class PlantFloatOps:
    """Container operations on a tuple of floats (one vehicle)."""

    sqrt = staticmethod(math.sqrt)

    @staticmethod
    def pack(k: Sequence[float]) -> tuple[float, ...]:
        return tuple(k)

    @staticmethod
    def axpy(y: Sequence[float], a: float, k: Sequence[float]) -> tuple[float, ...]:
        """y + a k, component-wise."""
        return tuple([yi + a * ki for yi, ki in zip(y, k, strict=True)])

    @staticmethod
    def rk4_sum(
        y: Sequence[float],
        c: float,
        k1: Sequence[float],
        k2: Sequence[float],
        k3: Sequence[float],
        k4: Sequence[float],
    ) -> tuple[float, ...]:
        """y + c (k1 + 2 (k2 + k3) + k4), component-wise."""
        return tuple(
            [
                yi + c * (a + 2.0 * (b + e) + d)
                for yi, a, b, e, d in zip(y, k1, k2, k3, k4, strict=True)
            ]
        )

    @staticmethod
    def replace(y: Sequence[float], start: int, values: Sequence[float]) -> tuple[float, ...]:
        y = tuple(y)
        return (*y[:start], *values, *y[start + len(values) :])

    @staticmethod
    def where(cond: bool, a: float, b: float) -> float:
        return a if cond else b

    @staticmethod
    def not_(cond: bool) -> bool:
        return not cond

    any = staticmethod(bool)


class PlantArrayOps:
    """Container operations on a (components, N) array (a batch, structure of arrays)."""

    sqrt = staticmethod(np.sqrt)

    @staticmethod
    def pack(k: Sequence[np.ndarray]) -> np.ndarray:
        return np.array(k)

    @staticmethod
    def axpy(y: np.ndarray, a: float, k: np.ndarray) -> np.ndarray:
        return y + a * k

    @staticmethod
    def rk4_sum(
        y: np.ndarray, c: float, k1: np.ndarray, k2: np.ndarray, k3: np.ndarray, k4: np.ndarray
    ) -> np.ndarray:
        return y + c * (k1 + 2.0 * (k2 + k3) + k4)

    @staticmethod
    def replace(y: np.ndarray, start: int, values: Sequence[np.ndarray]) -> np.ndarray:
        out = np.array(y, dtype=float)
        out[start : start + len(values)] = values
        return out

    where = staticmethod(np.where)
    not_ = staticmethod(np.logical_not)
    any = staticmethod(np.any)


PlantOps = type[PlantFloatOps] | type[PlantArrayOps]


def rk4(f: Callable[[int, State], Sequence[Scalar]], y: State, h: float, ops: PlantOps) -> State:
    """One classical Runge-Kutta step of size ``h``; ``f(stage, y)`` with stage 0, 1, 2 for
    times t, t + h/2, t + h."""
    half = 0.5 * h
    k1 = ops.pack(f(0, y))
    k2 = ops.pack(f(1, ops.axpy(y, half, k1)))
    k3 = ops.pack(f(1, ops.axpy(y, half, k2)))
    k4 = ops.pack(f(2, ops.axpy(y, h, k3)))
    return ops.rk4_sum(y, h / 6.0, k1, k2, k3, k4)


def renormalized(y: State, ops: PlantOps) -> State:
    """``y`` with a unit attitude quaternion."""
    qw, qx, qy, qz = y[6:10]
    inv = 1.0 / ops.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    return ops.replace(y, 6, (qw * inv, qx * inv, qy * inv, qz * inv))
