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
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config import VehicleConfig
from ..config.baseline_gains import SE3Gains
from ..model import quat_to_matrix
from .allocation import Allocator
from .interface import Reference, Setpoint, VehicleState

_E3 = np.array([0.0, 0.0, 1.0])
#: Below this |F_d| [N] the thrust direction is undefined: keep the body axis level.
_MIN_FORCE_N = 1e-6


def rotation_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3), body -> world, of a unit quaternion (w, x, y, z)."""
    return np.array(quat_to_matrix([float(c) for c in q]))


def quaternion_from_matrix(r: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) with w >= 0 of a rotation matrix (3, 3) (Shepperd)."""
    trace = r[0, 0] + r[1, 1] + r[2, 2]
    cases = (trace, r[0, 0], r[1, 1], r[2, 2])
    k = max(range(4), key=cases.__getitem__)
    if k == 0:
        s = 2.0 * math.sqrt(max(1.0 + trace, 0.0))
        q = (0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s)
    elif k == 1:
        s = 2.0 * math.sqrt(max(1.0 + r[0, 0] - r[1, 1] - r[2, 2], 0.0))
        q = ((r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s)
    elif k == 2:
        s = 2.0 * math.sqrt(max(1.0 + r[1, 1] - r[0, 0] - r[2, 2], 0.0))
        q = ((r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s)
    else:
        s = 2.0 * math.sqrt(max(1.0 + r[2, 2] - r[0, 0] - r[1, 1], 0.0))
        q = ((r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s)
    out = np.array(q, dtype=float)
    out /= np.linalg.norm(out)
    return -out if out[0] < 0 else out


def desired_attitude(force_enu: np.ndarray, yaw_rad: float) -> tuple[np.ndarray, float]:
    """R_d (3, 3) whose body z is along ``force_enu`` and whose heading is ``yaw_rad``
    (b1d is the projection of (cos psi, sin psi, 0) on the plane normal to b3d), and |F|."""
    norm = float(np.linalg.norm(force_enu))
    b3 = force_enu / norm if norm > _MIN_FORCE_N else _E3
    c1 = np.array([math.cos(yaw_rad), math.sin(yaw_rad), 0.0])
    b2 = cross(b3, c1)
    n2 = float(np.linalg.norm(b2))
    if n2 > 1e-9:
        b2 /= n2
        b1 = cross(b2, b3)
    else:  # thrust along the heading: take b1 from the heading's left axis instead
        b1 = cross(np.array([-math.sin(yaw_rad), math.cos(yaw_rad), 0.0]), b3)
        b1 /= np.linalg.norm(b1)
        b2 = cross(b3, b1)
    return np.column_stack((b1, b2, b3)), norm


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two (3,) vectors (np.cross costs ~10 us per call on 3 numbers)."""
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def vee(s: np.ndarray) -> np.ndarray:
    """The vector (3,) of a skew-symmetric matrix (3, 3): vee(a^) = a."""
    return np.array([s[2, 1], s[0, 2], s[1, 0]])


def check_state(state: VehicleState) -> None:
    """Raise ValueError naming the field if the state holds a NaN or an infinity."""
    total = state.t_s + state.p_enu.sum() + state.v_enu.sum()
    total += state.q_enu_flu.sum() + state.w_flu.sum()
    if not math.isfinite(float(total)):
        for name in ("t_s", "p_enu", "v_enu", "q_enu_flu", "w_flu"):
            if not np.all(np.isfinite(getattr(state, name))):
                raise ValueError(f"non-finite state.{name}: {getattr(state, name)!r}")
        raise ValueError("non-finite state")


@dataclass(frozen=True, slots=True)
class SE3Diagnostics:
    """Internals of the last step: errors e_p, e_v (ENU) [m, m/s], e_R [-], e_W (FLU) [rad/s],
    the integral term ``ki int e_p`` [m/s^2], the feedforward Omega_d (FLU) [rad/s] and the
    wrench requested from the allocation (before saturation) [N, N m]."""

    e_p: np.ndarray
    e_v: np.ndarray
    e_r: np.ndarray
    e_w: np.ndarray
    integral_m_s2: np.ndarray
    w_d: np.ndarray
    thrust_cmd_n: float
    torque_cmd_flu_nm: np.ndarray


class SE3Controller:
    """The geometric SE(3) tracking controller; see the module docstring for the law."""

    name = "se3"

    def __init__(self, vehicle: VehicleConfig, gains: SE3Gains, allocator: Allocator) -> None:
        self._m = vehicle.mass_kg
        self._g = vehicle.gravity_m_s2
        self._j = vehicle.inertia
        self._gains = gains
        self._kx, self._kv, self._ki = (np.array(k) for k in (gains.kx, gains.kv, gains.ki))
        self._kr, self._kw = np.array(gains.kr), np.array(gains.kw)
        self._allocator = allocator
        self.reset()

    def reset(self) -> None:
        """Zero the position integral and forget the last step."""
        self._integral = np.zeros(3)  # ki * int e_p dt [m/s^2]
        self._t_prev: float | None = None
        self._diag: SE3Diagnostics | None = None

    def diagnostics(self) -> SE3Diagnostics | None:
        """Internals of the last :meth:`update` (None before the first)."""
        return self._diag

    def _integrate(self, t_s: float, e_p: np.ndarray) -> None:
        dt = 0.0 if self._t_prev is None else max(t_s - self._t_prev, 0.0)
        self._t_prev = t_s
        lim = self._gains.integral_limit_m_s2
        self._integral = np.clip(self._integral + self._ki * e_p * dt, -lim, lim)

    def update(self, state: VehicleState, ref: Reference) -> Setpoint:
        """One step: measured state + reference -> rotor speeds, thrust, torque, attitude."""
        check_state(state)
        e_p = state.p_enu - ref.p_enu
        e_v = state.v_enu - ref.v_enu
        self._integrate(state.t_s, e_p)
        acc = -self._kx * e_p - self._kv * e_v - self._integral + ref.a_enu
        force = self._m * (acc + self._g * _E3)
        r = rotation_matrix(state.q_enu_flu)
        thrust = float(force @ r[:, 2])
        r_d, force_norm = desired_attitude(force, ref.yaw_rad)
        w_d = self._rate_feedforward(r_d, force_norm, ref)
        w = state.w_flu
        rt_rd = r.T @ r_d
        w_d_body = rt_rd @ w_d
        e_r = 0.5 * vee(r_d.T @ r - r.T @ r_d)
        e_w = w - w_d_body
        jw = self._j @ w
        torque = self._j @ (-self._kr * e_r - self._kw * e_w - cross(w, w_d_body))
        torque += cross(w, jw)
        alloc = self._allocator.allocate(thrust, torque)
        self._diag = SE3Diagnostics(e_p, e_v, e_r, e_w, self._integral.copy(), w_d, thrust, torque)
        return Setpoint(
            rotor_speeds_rad_s=alloc.rotor_speeds_rad_s,
            thrust_n=alloc.thrust_n,
            torque_flu_nm=alloc.torque_flu_nm,
            q_enu_flu_d=quaternion_from_matrix(r_d),
            w_flu_d=w_d,
            saturated=alloc.saturated,
            collective_thrust_n=float(thrust),
        )

    def _rate_feedforward(self, r_d: np.ndarray, force_norm: float, ref: Reference) -> np.ndarray:
        """Omega_d (3,) in the desired body frame from the reference jerk and yaw rate."""
        if not self._gains.rate_feedforward or force_norm <= _MIN_FORCE_N:
            return np.zeros(3)
        return desired_rate(r_d, force_norm, self._m * ref.j_enu, ref.yaw_rad, ref.yaw_rate_rad_s)


def desired_rate(
    r_d: np.ndarray, force_norm: float, force_dot: np.ndarray, yaw_rad: float, yaw_rate: float
) -> np.ndarray:
    """Body rates (3,) [rad/s] of the frame built by :func:`desired_attitude`, exactly.

    With b3 = F / |F|, u = b3 x c1, b2 = u / |u|, b1 = b2 x b3 (c1 the heading): db3/dt =
    (F' - (b3 . F') b3) / |F|, du/dt = db3/dt x c1 + b3 x dc1/dt, and from R' = R Omega^:
    Omega = (-b2 . db3/dt, b1 . db3/dt, -b1 . du/dt / |u|). ``force_dot`` = F' (ENU) [N/s].
    """
    b1, b2, b3 = r_d[:, 0], r_d[:, 1], r_d[:, 2]
    b3_dot = (force_dot - float(b3 @ force_dot) * b3) / force_norm
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    c1 = np.array([c, s, 0.0])
    u = cross(b3, c1)
    u_norm = float(np.linalg.norm(u))
    if u_norm < 1e-9:  # degenerate heading (thrust along c1): no yaw feedforward
        return np.array([-float(b2 @ b3_dot), float(b1 @ b3_dot), 0.0])
    u_dot = cross(b3_dot, c1) + cross(b3, np.array([-s * yaw_rate, c * yaw_rate, 0.0]))
    return np.array([-float(b2 @ b3_dot), float(b1 @ b3_dot), -float(b1 @ u_dot) / u_norm])
