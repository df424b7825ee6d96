"""PX4's multicopter position controller (``PositionControl``), world ENU.

Position P -> velocity setpoint (plus feedforward, horizontal norm limited with priority
to the position term, vertical limited to MPC_Z_VEL_MAX_UP / _DN) -> velocity PID ->
acceleration setpoint (plus feedforward) -> thrust direction with the tilt limited to
MPC_TILTMAX_AIR and collective thrust ``u = MPC_THR_HOVER (g + a_z) / g / cos(tilt)``,
vertical thrust prioritised over horizontal with MPC_THR_XY_MARG, integrators with PX4's
anti-windup; attitude from thrust direction and yaw as ``bodyzToAttitude``. Axes whose
setpoint is NaN get no contribution, as in PX4. Default gains: PX4's (MPC_XY_P 0.95,
MPC_Z_P 1.0, MPC_XY_VEL_P/I/D_ACC 1.8/0.4/0.2, MPC_Z_VEL_P/I/D_ACC 4.0/2.0/0.0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from . import quat
from .quat import Quat, Vec

NAN = float("nan")
NAN3: Vec = (NAN, NAN, NAN)


@dataclass(frozen=True, slots=True)
class PositionGains:
    """Gains and limits (PX4 parameter in brackets), SI units."""

    xy_p: float = 0.95  # MPC_XY_P [1/s]
    z_p: float = 1.0  # MPC_Z_P [1/s]
    xy_vel_p: float = 1.8  # MPC_XY_VEL_P_ACC [1/s]
    xy_vel_i: float = 0.4  # MPC_XY_VEL_I_ACC [1/s^2]
    xy_vel_d: float = 0.2  # MPC_XY_VEL_D_ACC [-]
    z_vel_p: float = 4.0  # MPC_Z_VEL_P_ACC
    z_vel_i: float = 2.0  # MPC_Z_VEL_I_ACC
    z_vel_d: float = 0.0  # MPC_Z_VEL_D_ACC
    xy_vel_max: float = 12.0  # MPC_XY_VEL_MAX [m/s]
    z_vel_max_up: float = 3.0  # MPC_Z_VEL_MAX_UP [m/s]
    z_vel_max_dn: float = 1.5  # MPC_Z_VEL_MAX_DN [m/s]
    tilt_max_rad: float = math.radians(45.0)  # MPC_TILTMAX_AIR
    thr_min: float = 0.05  # MPC_THR_MIN
    thr_max: float = 1.0  # MPC_THR_MAX
    thr_xy_margin: float = 0.3  # MPC_THR_XY_MARG
    vel_dot_cutoff_hz: float = 5.0  # MPC_VELD_LP


@dataclass(frozen=True, slots=True)
class PositionTarget:
    """What the position controller tracks, world ENU; NaN = not controlled.

    ``p_enu_m`` [m], ``v_enu_m_s`` feedforward [m/s], ``a_enu_m_s2`` feedforward [m/s^2],
    ``yaw_enu_rad`` ENU heading [rad] (NaN: keep the current one), ``yaw_rate_enu_rad_s``
    ENU [rad/s] (NaN: none).
    """

    p_enu_m: Vec = NAN3
    v_enu_m_s: Vec = NAN3
    a_enu_m_s2: Vec = NAN3
    yaw_enu_rad: float = NAN
    yaw_rate_enu_rad_s: float = NAN


@dataclass(frozen=True, slots=True)
class AttitudeCommand:
    """Output of the position controller: attitude, normalised thrust, yaw-rate ff."""

    q_sp: Quat
    thrust: float
    yaw_rate_ff: float | None
    thrust_vector: Vec = field(default=(0.0, 0.0, 0.0))


def _finite(x: float) -> bool:
    return x == x and x not in (math.inf, -math.inf)


def _add_if_not_nan(a: float, b: float) -> float:
    """PX4's addIfNotNan: a NaN ``a`` takes ``b``; a finite ``b`` adds."""
    if not _finite(a):
        return b
    return a + b if _finite(b) else a


def constrain_xy(
    v0: tuple[float, float], v1: tuple[float, float], vmax: float
) -> tuple[float, float]:
    """PX4's ControlMath::constrainXY: limit |v0 + v1| to vmax, keeping v0 first."""
    sx, sy = v0[0] + v1[0], v0[1] + v1[1]
    if math.hypot(sx, sy) <= vmax:
        return sx, sy
    n0 = math.hypot(*v0)
    if n0 >= vmax:
        return (v0[0] / n0 * vmax, v0[1] / n0 * vmax) if n0 > 0 else (0.0, 0.0)
    if math.hypot(v0[0] - v1[0], v0[1] - v1[1]) < 1e-3:
        s = math.hypot(sx, sy)
        return sx / s * vmax, sy / s * vmax
    if n0 < 1e-3:
        n1 = math.hypot(*v1)
        return v1[0] / n1 * vmax, v1[1] / n1 * vmax
    # scale v1 by s so that |v0 + s v1| = vmax
    n1sq = v1[0] ** 2 + v1[1] ** 2
    b = 2.0 * (v0[0] * v1[0] + v0[1] * v1[1])
    c = n0 * n0 - vmax * vmax
    s = (-b + math.sqrt(b * b - 4.0 * n1sq * c)) / (2.0 * n1sq)
    return v0[0] + s * v1[0], v0[1] + s * v1[1]


def limit_tilt(body_z: Vec, tilt_max: float) -> Vec:
    """PX4's ControlMath::limitTilt about world up: rotate ``body_z`` to at most tilt_max."""
    cos_tilt = min(max(body_z[2], -1.0), 1.0)
    angle = math.acos(cos_tilt)
    if angle <= tilt_max:
        return body_z
    h = math.hypot(body_z[0], body_z[1])
    if h < 1e-9:
        return (math.sin(tilt_max), 0.0, math.cos(tilt_max))
    s = math.sin(tilt_max) / h
    return (body_z[0] * s, body_z[1] * s, math.cos(tilt_max))


def body_z_to_attitude(body_z: Vec, yaw: float) -> Quat:
    """PX4's bodyzToAttitude in ENU/FLU: body z along ``body_z``, nose towards ``yaw``."""
    n = math.sqrt(sum(c * c for c in body_z))
    bz = (0.0, 0.0, 1.0) if n < 1e-12 else (body_z[0] / n, body_z[1] / n, body_z[2] / n)
    yc = (-math.sin(yaw), math.cos(yaw), 0.0)
    bx = (
        yc[1] * bz[2] - yc[2] * bz[1],
        yc[2] * bz[0] - yc[0] * bz[2],
        yc[0] * bz[1] - yc[1] * bz[0],
    )
    if bz[2] < 0.0:
        bx = (-bx[0], -bx[1], -bx[2])
    nx = math.sqrt(sum(c * c for c in bx))
    bx = (0.0, 0.0, 1.0) if nx < 1e-6 else (bx[0] / nx, bx[1] / nx, bx[2] / nx)
    by = (
        bz[1] * bx[2] - bz[2] * bx[1],
        bz[2] * bx[0] - bz[0] * bx[2],
        bz[0] * bx[1] - bz[1] * bx[0],
    )
    rows = ((bx[0], by[0], bz[0]), (bx[1], by[1], bz[1]), (bx[2], by[2], bz[2]))
    return quat.from_rotation_matrix(rows)


class PositionController:
    """Stateful PX4-style position/velocity loop; one :meth:`update` per period."""

    def __init__(self, gains: PositionGains | None = None, gravity_m_s2: float = 9.81) -> None:
        self.gains = gains or PositionGains()
        self.g = gravity_m_s2
        self.reset()

    def reset(self) -> None:
        """Zero the velocity integrator and the velocity-derivative filter."""
        self.vel_int = [0.0, 0.0, 0.0]
        self._last_v: Vec | None = None
        self._vel_dot = [0.0, 0.0, 0.0]
        self.vel_sp: Vec = (0.0, 0.0, 0.0)

    def velocity_setpoint(self, target: PositionTarget, p: Vec) -> Vec:
        """Velocity setpoint ENU (NaN on axes with neither position nor velocity)."""
        g = self.gains
        kp = (g.xy_p, g.xy_p, g.z_p)
        vel_pos = [(target.p_enu_m[k] - p[k]) * kp[k] for k in range(3)]
        vel = [_add_if_not_nan(target.v_enu_m_s[k], vel_pos[k]) for k in range(3)]
        vp0 = [x if _finite(x) else 0.0 for x in vel_pos]
        if _finite(vel[0]) and _finite(vel[1]):
            ff = (vel[0] - vp0[0], vel[1] - vp0[1])
            vel[0], vel[1] = constrain_xy((vp0[0], vp0[1]), ff, g.xy_vel_max)
        if _finite(vel[2]):
            vel[2] = min(max(vel[2], -g.z_vel_max_dn), g.z_vel_max_up)
        return (vel[0], vel[1], vel[2])

    def update(
        self,
        target: PositionTarget,
        p: Vec,
        v: Vec,
        yaw_now: float,
        dt_s: float,
        hover_thrust: float,
        landed: bool = False,
    ) -> AttitudeCommand:
        """One step: attitude setpoint (q_enu_flu), normalised thrust, yaw-rate ff."""
        g = self.gains
        if self._last_v is not None and dt_s > 0.0:
            alpha = 1.0 - math.exp(-2.0 * math.pi * g.vel_dot_cutoff_hz * dt_s)
            for k in range(3):
                self._vel_dot[k] += alpha * ((v[k] - self._last_v[k]) / dt_s - self._vel_dot[k])
        self._last_v = v
        vel_sp = self.velocity_setpoint(target, p)
        self.vel_sp = vel_sp
        kvp = (g.xy_vel_p, g.xy_vel_p, g.z_vel_p)
        kvi = (g.xy_vel_i, g.xy_vel_i, g.z_vel_i)
        kvd = (g.xy_vel_d, g.xy_vel_d, g.z_vel_d)
        self.vel_int[2] = min(max(self.vel_int[2], -self.g), self.g)
        vel_err = [vel_sp[k] - v[k] for k in range(3)]
        acc_v = [
            vel_err[k] * kvp[k] + self.vel_int[k] - self._vel_dot[k] * kvd[k] for k in range(3)
        ]
        acc = [_add_if_not_nan(target.a_enu_m_s2[k], acc_v[k]) for k in range(3)]
        acc = [x if _finite(x) else 0.0 for x in acc]
        thr = self._acceleration_to_thrust(acc, hover_thrust)
        # vertical anti-windup (ENU: thrust up is +z)
        if (thr[2] <= g.thr_min and vel_err[2] <= 0.0) or (
            thr[2] >= g.thr_max and vel_err[2] >= 0.0
        ):
            vel_err[2] = 0.0
        thr = self._prioritise_vertical(thr)
        # horizontal tracking anti-windup
        produced = (thr[0] * self.g / hover_thrust, thr[1] * self.g / hover_thrust)
        if acc[0] ** 2 + acc[1] ** 2 > produced[0] ** 2 + produced[1] ** 2:
            limited = produced
        else:
            limited = (acc[0], acc[1])
        arw = 2.0 / g.xy_vel_p
        vel_err[0] -= arw * (acc[0] - limited[0])
        vel_err[1] -= arw * (acc[1] - limited[1])
        vel_err = [x if _finite(x) else 0.0 for x in vel_err]
        if not landed:
            for k in range(3):
                self.vel_int[k] += vel_err[k] * kvi[k] * dt_s
        yaw = target.yaw_enu_rad if _finite(target.yaw_enu_rad) else yaw_now
        q_sp = body_z_to_attitude(thr, yaw)
        norm = math.sqrt(thr[0] ** 2 + thr[1] ** 2 + thr[2] ** 2)
        yaw_rate = target.yaw_rate_enu_rad_s if _finite(target.yaw_rate_enu_rad_s) else None
        return AttitudeCommand(q_sp, norm, yaw_rate, (thr[0], thr[1], thr[2]))

    def _acceleration_to_thrust(self, acc: list[float], hover: float) -> list[float]:
        """PX4's _accelerationControl (ENU): thrust vector in normalised units."""
        g = self.gains
        body_z = (acc[0], acc[1], self.g + acc[2])
        n = math.sqrt(body_z[0] ** 2 + body_z[1] ** 2 + body_z[2] ** 2)
        body_z = (0.0, 0.0, 1.0) if n < 1e-9 else (body_z[0] / n, body_z[1] / n, body_z[2] / n)
        body_z = limit_tilt(body_z, g.tilt_max_rad)
        thrust_up = (acc[2] + self.g) * hover / self.g
        cos_body = max(body_z[2], 1e-6)
        collective = max(thrust_up / cos_body, g.thr_min)
        return [body_z[0] * collective, body_z[1] * collective, body_z[2] * collective]

    def _prioritise_vertical(self, thr: list[float]) -> list[float]:
        """Saturate vertical thrust keeping MPC_THR_XY_MARG, then the horizontal part."""
        g = self.gains
        xy = math.hypot(thr[0], thr[1])
        tmax2 = g.thr_max * g.thr_max
        allocated = min(xy, g.thr_xy_margin)
        z = min(thr[2], math.sqrt(max(tmax2 - allocated * allocated, 0.0)))
        xy_max = math.sqrt(max(tmax2 - z * z, 0.0))
        if xy > xy_max and xy > 0.0:
            return [thr[0] / xy * xy_max, thr[1] / xy * xy_max, z]
        return [thr[0], thr[1], z]
