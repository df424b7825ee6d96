"""Lee-Leok-McClamroch geometric tracking controller on SE(3) (CDC 2010), world ENU, body FLU.

With e_p = p - p_d, e_v = v - v_d (world ENU, z up) and all gains mass/inertia-normalised
(:class:`~mcopter_offboard.config.baseline_gains.SE3Gains`):

- force  F_d = m (-kx e_p - kv e_v - ki int e_p + a_d + g e3), thrust f = F_d . R e3;
- attitude b3d = F_d / |F_d|, b2d = b3d x c1 / |b3d x c1| with c1 = (cos psi, sin psi, 0),
  b1d = b2d x b3d, R_d = [b1d b2d b3d];
- rate feedforward from the flat outputs: Omega_d, the body rate of R_d(t) with F_d' taken as
  m j_d (the feedback terms' derivative left out), exactly differentiated
  (:func:`desired_rate`);
- torque M = J (-kr e_R - kw e_W) + W x J W - J (W^ R^T R_d Omega_d) with
  e_R = vee(R_d^T R - R^T R_d) / 2, e_W = W - R^T R_d Omega_d (Omega_d' taken as 0: the
  reference carries no snap).

The integral term (``ki``, clamped) is the geometric PID of Goodarzi, Lee and Lee (2013);
``ki = 0`` is the 2010 controller. Thrust and torque become rotor speeds through the
vehicle's allocation (:mod:`mcopter_offboard.control.allocation`).

Written once on components (:mod:`.ops`): :class:`SE3Controller` steps one vehicle's
floats, :func:`batch_se3` N vehicles' arrays (each member its own gains and vehicle).
Matrices are tuples of rows.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..config import VehicleConfig
from ..config.baseline_gains import SE3Gains
from ..model import cross, mat_t_vec, mat_vec, quat_to_matrix
from .allocation import Allocator, BatchAllocator
from .batch import BatchLawController, Inputs, Outputs, SingleLaw
from .interface import Reference
from .ops import FLOATS, Ops, Scalar, stack_members

__all__ = [
    "SE3Controller",
    "SE3Law",
    "batch_se3",
    "desired_attitude",
    "desired_rate",
    "quaternion_from_matrix",
]

Vec = tuple[Scalar, Scalar, Scalar]
Mat = tuple[Vec, Vec, Vec]
#: Below this |F_d| [N] the thrust direction is undefined: keep the body axis level.
_MIN_FORCE_N = 1e-6


def _dot(a: Sequence[Scalar], b: Sequence[Scalar]) -> Scalar:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _unit(a: Sequence[Scalar], ops: Ops) -> tuple[Vec, Scalar]:
    """``a / |a|`` and ``|a|`` (a zero vector stays zero)."""
    n = ops.sqrt(_dot(a, a))
    inv = 1.0 / ops.where(n > 0.0, n, 1.0)
    return (a[0] * inv, a[1] * inv, a[2] * inv), n


def _pick(cond: Scalar, a: Sequence[Scalar], b: Sequence[Scalar], ops: Ops) -> tuple:
    return tuple(ops.where(cond, x, y) for x, y in zip(a, b, strict=True))


def quaternion_from_matrix(r: Sequence[Sequence[Scalar]], ops: Ops = FLOATS) -> tuple:
    """Unit quaternion (w, x, y, z) with w >= 0 of a rotation matrix (rows) (Shepperd: the
    largest of trace, r00, r11, r22 picks the stable formula)."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = r
    trace = r00 + r11 + r22

    def root(x: Scalar) -> Scalar:
        s = 2.0 * ops.sqrt(ops.maximum(x, 0.0))
        return ops.where(s > 0.0, s, 1.0)

    s0, s1 = root(1.0 + trace), root(1.0 + r00 - r11 - r22)
    s2, s3 = root(1.0 + r11 - r00 - r22), root(1.0 + r22 - r00 - r11)
    q0 = (0.25 * s0, (r21 - r12) / s0, (r02 - r20) / s0, (r10 - r01) / s0)
    q1 = ((r21 - r12) / s1, 0.25 * s1, (r01 + r10) / s1, (r02 + r20) / s1)
    q2 = ((r02 - r20) / s2, (r01 + r10) / s2, 0.25 * s2, (r12 + r21) / s2)
    q3 = ((r10 - r01) / s3, (r02 + r20) / s3, (r12 + r21) / s3, 0.25 * s3)
    k0 = (trace >= r00) & (trace >= r11) & (trace >= r22)
    k1 = (r00 >= r11) & (r00 >= r22)
    k2 = r11 >= r22
    q = _pick(k0, q0, _pick(k1, q1, _pick(k2, q2, q3, ops), ops), ops)
    n = ops.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    sign = ops.where(q[0] < 0.0, -1.0, 1.0) / n
    return (q[0] * sign, q[1] * sign, q[2] * sign, q[3] * sign)


def desired_attitude(force_enu: Sequence[Scalar], yaw_rad: Scalar, ops: Ops = FLOATS) -> tuple:
    """R_d (rows) whose body z is along ``force_enu`` and whose heading is ``yaw_rad``
    (b1d is the projection of (cos psi, sin psi, 0) on the plane normal to b3d), and |F|."""
    b3, norm = _unit(force_enu, ops)
    b3 = _pick(norm > _MIN_FORCE_N, b3, (0.0, 0.0, 1.0), ops)
    c, s = ops.cos(yaw_rad), ops.sin(yaw_rad)
    b2, n2 = _unit(cross(b3, (c, s, 0.0)), ops)
    b1 = cross(b2, b3)
    # thrust along the heading: take b1 from the heading's left axis instead
    b1_alt, _ = _unit(cross((-s, c, 0.0), b3), ops)
    level = n2 > 1e-9
    b1 = _pick(level, b1, b1_alt, ops)
    b2 = _pick(level, b2, cross(b3, b1_alt), ops)
    rows = ((b1[0], b2[0], b3[0]), (b1[1], b2[1], b3[1]), (b1[2], b2[2], b3[2]))
    return rows, norm


def desired_rate(
    r_d: Mat, force_norm: Scalar, force_dot: Vec, yaw_rad: Scalar, yaw_rate: Scalar, ops: Ops
) -> Vec:
    """Body rates [rad/s] of the frame built by :func:`desired_attitude`, exactly.

    With b3 = F / |F|, u = b3 x c1, b2 = u / |u|, b1 = b2 x b3 (c1 the heading): db3/dt =
    (F' - (b3 . F') b3) / |F|, du/dt = db3/dt x c1 + b3 x dc1/dt, and from R' = R Omega^:
    Omega = (-b2 . db3/dt, b1 . db3/dt, -b1 . du/dt / |u|). ``force_dot`` = F' (ENU) [N/s]
    (a degenerate heading, thrust along c1: no yaw feed-forward).
    """
    b1 = (r_d[0][0], r_d[1][0], r_d[2][0])
    b2 = (r_d[0][1], r_d[1][1], r_d[2][1])
    b3 = (r_d[0][2], r_d[1][2], r_d[2][2])
    k = _dot(b3, force_dot)
    inv = 1.0 / force_norm
    b3_dot = tuple((force_dot[i] - k * b3[i]) * inv for i in range(3))
    c, s = ops.cos(yaw_rad), ops.sin(yaw_rad)
    c1 = (c, s, 0.0)
    u = cross(b3, c1)
    u_norm = ops.sqrt(_dot(u, u))
    turn = cross(b3, (-s * yaw_rate, c * yaw_rate, 0.0))
    u_dot = tuple(a + b for a, b in zip(cross(b3_dot, c1), turn, strict=True))
    ok = u_norm >= 1e-9
    yaw = ops.where(ok, -_dot(b1, u_dot) / ops.where(ok, u_norm, 1.0), 0.0)
    return (-_dot(b2, b3_dot), _dot(b1, b3_dot), yaw)


@dataclass(frozen=True, slots=True)
class SE3Diagnostics:
    """Internals of the last step: errors e_p, e_v (ENU) [m, m/s], e_R [-], e_W (FLU) [rad/s],
    the integral term ``ki int e_p`` [m/s^2], the feedforward Omega_d (FLU) [rad/s] and the
    wrench requested from the allocation (before saturation) [N, N m]."""

    e_p: Vec
    e_v: Vec
    e_r: Vec
    e_w: Vec
    integral_m_s2: Vec
    w_d: Vec
    thrust_cmd_n: Scalar
    torque_cmd_flu_nm: Vec


@dataclass(frozen=True, slots=True)
class SE3State:
    """The law's memory: ``integral`` ki int e_p [m/s^2] and the last stamp [s]."""

    integral: Vec
    t_prev_s: float | None = None


@dataclass(frozen=True, slots=True)
class _Constants:
    mass: float
    gravity: float
    inertia: Mat
    kx: Vec
    kv: Vec
    ki: Vec
    kr: Vec
    kw: Vec
    integral_limit: float
    omega_min: float


def _constants(v: VehicleConfig, g: SE3Gains) -> _Constants:
    j = tuple(tuple(float(x) for x in row) for row in v.inertia)
    return _Constants(v.mass_kg, v.gravity_m_s2, j, g.kx, g.kv, g.ki, g.kr, g.kw,
                      g.integral_limit_m_s2, v.omega_min_rad_s)  # fmt: skip


class SE3Law:
    """The SE(3) law for one or N members (one vehicle and gains each; ``ops`` as
    :class:`~.motor_sta.MotorSTALaw`); the members share ``rate_feedforward``."""

    name = "se3"

    def __init__(
        self,
        vehicles: Sequence[VehicleConfig],
        gains: Sequence[SE3Gains],
        ops: Ops = FLOATS,
        allocator: Allocator | None = None,
    ) -> None:
        if not len(vehicles) == len(gains) >= 1:
            raise ValueError("se3: give one vehicle and gains per member (>= 1)")
        if len({g.rate_feedforward for g in gains}) != 1:
            raise ValueError("se3 batch: members differ in rate_feedforward")
        self.ops = ops
        self.members = len(vehicles)
        self.n_rotors = vehicles[0].n_rotors
        self._feedforward = gains[0].rate_feedforward
        self.c = stack_members([_constants(v, g) for v, g in zip(vehicles, gains, strict=True)])
        self.allocator = allocator or (
            Allocator(vehicles[0]) if ops is FLOATS else BatchAllocator(vehicles)
        )
        self._zero = 0.0 if ops is FLOATS else np.zeros(self.members)

    def initial(self) -> SE3State:
        """Zero integral, no previous stamp."""
        z = self._zero
        return SE3State((z, z, z))

    def idle_speeds(self) -> Scalar:
        """The minimum rotor speed [rad/s] of each member."""
        return self.c.omega_min

    def advance(
        self, law: SE3State, x: Inputs, ref: Reference
    ) -> tuple[Outputs, SE3State, SE3Diagnostics]:
        """One step on components: outputs, next state, diagnostics."""
        ops, c = self.ops, self.c
        pd, vd, ad = ref.p_enu.tolist(), ref.v_enu.tolist(), ref.a_enu.tolist()
        e_p = tuple(x.p[i] - pd[i] for i in range(3))
        e_v = tuple(x.v[i] - vd[i] for i in range(3))
        dt = 0.0 if law.t_prev_s is None else ops.maximum(x.t_s - law.t_prev_s, 0.0)
        lim = c.integral_limit
        integral = tuple(
            ops.minimum(ops.maximum(law.integral[i] + c.ki[i] * e_p[i] * dt, -lim), lim)
            for i in range(3)
        )
        force = tuple(
            c.mass * (-c.kx[i] * e_p[i] - c.kv[i] * e_v[i] - integral[i] + ad[i]) for i in range(3)
        )
        force = (force[0], force[1], force[2] + c.mass * c.gravity)
        r = quat_to_matrix(x.q)
        thrust = force[0] * r[0][2] + force[1] * r[1][2] + force[2] * r[2][2]
        yaw = float(ref.yaw_rad)
        r_d, force_norm = desired_attitude(force, yaw, ops)
        w_d = self._rate_feedforward(r_d, force_norm, ref)
        w = x.w
        # R^T R_d (rows), e_R = vee(R_d^T R - R^T R_d) / 2, Omega_d in the body frame
        rt_rd = tuple(mat_t_vec(r, (r_d[0][j], r_d[1][j], r_d[2][j])) for j in range(3))
        a = tuple(tuple(rt_rd[j][i] for j in range(3)) for i in range(3))  # rows of R^T R_d
        e_r = (0.5 * (a[1][2] - a[2][1]), 0.5 * (a[2][0] - a[0][2]), 0.5 * (a[0][1] - a[1][0]))
        w_d_body = mat_vec(a, w_d)
        e_w = tuple(w[i] - w_d_body[i] for i in range(3))
        wx = cross(w, w_d_body)
        alpha = tuple(-c.kr[i] * e_r[i] - c.kw[i] * e_w[i] - wx[i] for i in range(3))
        ja = mat_vec(c.inertia, alpha)
        cor = cross(w, mat_vec(c.inertia, w))
        torque = (ja[0] + cor[0], ja[1] + cor[1], ja[2] + cor[2])
        _, speeds, thrust_out, torque_out, saturated = self.allocator.parts(thrust, torque)
        q_d = quaternion_from_matrix(r_d, ops)
        out = Outputs(speeds, thrust_out, torque_out, q_d, w_d, saturated, thrust)
        diag = SE3Diagnostics(e_p, e_v, e_r, e_w, integral, w_d, thrust, torque)
        return out, SE3State(integral, x.t_s), diag

    def _rate_feedforward(self, r_d: Mat, force_norm: Scalar, ref: Reference) -> Vec:
        """Omega_d in the desired body frame from the reference jerk and yaw rate."""
        if not self._feedforward:
            return (0.0, 0.0, 0.0)
        ops = self.ops
        ok = force_norm > _MIN_FORCE_N
        jd = ref.j_enu.tolist()
        f_dot = (self.c.mass * jd[0], self.c.mass * jd[1], self.c.mass * jd[2])
        norm = ops.where(ok, force_norm, 1.0)
        w_d = desired_rate(r_d, norm, f_dot, float(ref.yaw_rad), float(ref.yaw_rate_rad_s), ops)
        return _pick(ok, w_d, (0.0, 0.0, 0.0), ops)


class SE3Controller(SingleLaw, SE3Law):
    """The geometric SE(3) tracking controller for one vehicle (floats); see the module
    docstring for the law."""

    def __init__(self, vehicle: VehicleConfig, gains: SE3Gains, allocator: Allocator) -> None:
        super().__init__([vehicle], [gains], FLOATS, allocator)
        self.reset()


def batch_se3(
    name: str, vehicles: Sequence[VehicleConfig], gains: Sequence[SE3Gains]
) -> BatchLawController:
    """N members of the SE(3) law (one vehicle and gains each) as a batch controller."""
    return BatchLawController(name, len(vehicles), lambda ops: SE3Law(vehicles, gains, ops))
