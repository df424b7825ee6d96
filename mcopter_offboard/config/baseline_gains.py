"""Gains of the two baseline controllers (SE(3) geometric and PX4-style cascade).

Every gain is normalised by mass or inertia (units of rad/s powers), so a gain set fixes
the linearised closed-loop poles whatever the vehicle: the helpers below turn a bandwidth
into gains (:func:`se3_gains_for_bandwidth`, :func:`pid_gains_for_bandwidth`) and gains
back into poles (``position_poles`` / ``attitude_poles``), which is how ``docs/results.md``
states the tuning.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from .types import Frozen, NonNegative, Positive, Vec3


def _vec(x: float) -> Vec3:
    return (float(x), float(x), float(x))


def _roots(coefficients: list[float]) -> np.ndarray:
    """Roots of a polynomial (highest power first), sorted by real part, [rad/s]."""
    roots = np.roots(coefficients)
    return roots[np.argsort(-roots.real)]


class SE3Gains(Frozen):
    """Lee-Leok-McClamroch geometric controller on SE(3), world ENU, body FLU.

    Translational error dynamics per axis (linearised, mass-normalised):
    s^3 + kv s^2 + kx s + ki = 0; rotational per axis: s^2 + kw s + kr = 0.
    ``ki = 0`` is the original controller of Lee et al. (2010); ``ki > 0`` adds the integral
    term of the geometric PID of Goodarzi, Lee and Lee (2013).
    """

    kx: Vec3 = Field(description="position gain k_x / m, per ENU axis [1/s^2]")
    kv: Vec3 = Field(description="velocity gain k_v / m, per ENU axis [1/s]")
    ki: Vec3 = Field(default=(0.0, 0.0, 0.0), description="position integral gain / m [1/s^3]")
    integral_limit_m_s2: NonNegative = Field(
        default=5.0, description="bound on |ki * integral| per axis (anti-windup) [m/s^2]"
    )
    kr: Vec3 = Field(description="attitude gain J^-1 k_R, per body FLU axis [1/s^2]")
    kw: Vec3 = Field(description="body-rate gain J^-1 k_Omega, per body FLU axis [1/s]")
    rate_feedforward: bool = Field(
        default=True,
        description="feed Omega_d from the reference jerk and yaw rate (False: Omega_d = 0)",
    )

    def position_poles(self, axis: int = 0) -> np.ndarray:
        """Closed-loop translational poles of one ENU axis, shape (2,) or (3,) [rad/s]."""
        if self.ki[axis] == 0.0:
            return _roots([1.0, self.kv[axis], self.kx[axis]])
        return _roots([1.0, self.kv[axis], self.kx[axis], self.ki[axis]])

    def attitude_poles(self, axis: int = 0) -> np.ndarray:
        """Closed-loop rotational poles of one body axis, shape (2,) [rad/s]."""
        return _roots([1.0, self.kw[axis], self.kr[axis]])


class PIDGains(Frozen):
    """PX4-style cascade: position P -> velocity PID -> attitude P -> body-rate PID.

    Names follow PX4's parameters (MPC_XY_P, MPC_XY_VEL_*_ACC, MC_ROLL_P, MC_ROLLRATE_*),
    but the outputs are physical: the velocity loop commands an acceleration [m/s^2] and the
    rate loop an angular acceleration [rad/s^2], scaled by the nominal mass and inertia.
    Linearised per axis, the translation obeys
    (1 + vd) s^3 + vp s^2 + (vp pp + vi) s + vi pp = 0 (pp = ``position_p`` ...).
    """

    position_p: Vec3 = Field(description="MPC_XY_P / MPC_Z_P, per ENU axis [1/s]")
    velocity_p: Vec3 = Field(description="MPC_*_VEL_P_ACC, per ENU axis [1/s]")
    velocity_i: Vec3 = Field(description="MPC_*_VEL_I_ACC, per ENU axis [1/s^2]")
    velocity_d: Vec3 = Field(
        default=(0.0, 0.0, 0.0), description="MPC_*_VEL_D_ACC, on the measured velocity [-]"
    )
    velocity_i_limit_m_s2: NonNegative = Field(
        default=5.0, description="bound on the velocity integral's acceleration [m/s^2]"
    )
    velocity_d_cutoff_hz: Positive = Field(
        default=5.0, description="MPC_VELD_LP, low-pass on the velocity derivative [Hz]"
    )
    tilt_max_rad: Positive = Field(
        default=0.785, le=1.5, description="MPC_TILTMAX_AIR, largest commanded tilt [rad]"
    )
    attitude_p: Vec3 = Field(description="MC_ROLL_P, MC_PITCH_P, MC_YAW_P, body FLU [1/s]")
    rate_p: Vec3 = Field(description="MC_*RATE_P, body FLU [1/s]")
    rate_i: Vec3 = Field(default=(0.0, 0.0, 0.0), description="MC_*RATE_I, body FLU [1/s^2]")
    rate_d: Vec3 = Field(
        default=(0.0, 0.0, 0.0), description="MC_*RATE_D, on the measured rate, body FLU [-]"
    )
    rate_i_limit_rad_s2: NonNegative = Field(
        default=20.0, description="bound on the rate integral's angular acceleration [rad/s^2]"
    )
    rate_d_cutoff_hz: Positive = Field(
        default=30.0, description="IMU_DGYRO_CUTOFF, low-pass on the rate derivative [Hz]"
    )

    def position_poles(self, axis: int = 0) -> np.ndarray:
        """Closed-loop translational poles of one ENU axis (ideal inner loops) [rad/s]."""
        pp, vp = self.position_p[axis], self.velocity_p[axis]
        vi, vd = self.velocity_i[axis], self.velocity_d[axis]
        if vi == 0.0:
            return _roots([1.0 + vd, vp, vp * pp])
        return _roots([1.0 + vd, vp, vp * pp + vi, vi * pp])

    def attitude_poles(self, axis: int = 0) -> np.ndarray:
        """Closed-loop rotational poles of one body axis [rad/s]."""
        ap, rp = self.attitude_p[axis], self.rate_p[axis]
        ri, rd = self.rate_i[axis], self.rate_d[axis]
        if ri == 0.0:
            return _roots([1.0 + rd, rp, rp * ap])
        return _roots([1.0 + rd, rp, rp * ap + ri, ri * ap])


def se3_gains_for_bandwidth(
    position_rad_s: float, attitude_rad_s: float, yaw_rad_s: float | None = None
) -> SE3Gains:
    """SE(3) gains with a triple translational pole at -``position_rad_s`` (integral on),
    a double roll/pitch pole at -``attitude_rad_s`` and a double yaw pole at -``yaw_rad_s``
    (default: the attitude one)."""
    w, a = position_rad_s, attitude_rad_s
    y = attitude_rad_s if yaw_rad_s is None else yaw_rad_s
    return SE3Gains(
        kx=_vec(3.0 * w * w),
        kv=_vec(3.0 * w),
        ki=_vec(w**3),
        kr=(a * a, a * a, y * y),
        kw=(2.0 * a, 2.0 * a, 2.0 * y),
    )


def pid_gains_for_bandwidth(
    position_rad_s: float, attitude_rad_s: float, yaw_rad_s: float | None = None
) -> PIDGains:
    """Cascade gains with a double translational pole at -``position_rad_s`` and the
    integrator pole at -``position_rad_s`` / 4, the fastest real one the cascade allows
    (a real root of vp pp^2 - (vp pp + vi) pp + vi pp needs lambda <= w / 4); attitude:
    double poles at -``attitude_rad_s`` (roll, pitch) and -``yaw_rad_s`` (attitude P = a / 2,
    rate P = 2 a, no rate I/D)."""
    w, a = position_rad_s, attitude_rad_s
    y = attitude_rad_s if yaw_rad_s is None else yaw_rad_s
    lam = 0.25 * w
    c2, c1 = 2.0 * w + lam, w * w + 2.0 * w * lam
    pp = c1 / (2.0 * c2)  # the double root of c2 pp^2 - c1 pp + c0 at lambda = w / 4
    return PIDGains(
        position_p=_vec(pp),
        velocity_p=_vec(c2),
        velocity_i=_vec(c1 - c2 * pp),
        attitude_p=(0.5 * a, 0.5 * a, 0.5 * y),
        rate_p=(2.0 * a, 2.0 * a, 2.0 * y),
    )


#: Bandwidths of the baselines' default gains [rad/s]; the vehicle YAML states the gains
#: explicitly (docs/results.md tells how they were chosen). Yaw is slower: with motor lag
#: tau the yaw torque of a rotor-speed step is (2 c w + J_R s) / (tau s + 1) times the step,
#: a zero at 2 c w_hover / J_R = 4.3 rad/s for the paper's quad (the rotor's reaction torque
#: is 7.7 times its drag torque at high frequency), so a yaw loop tuned on drag alone is
#: 5-8 times too fast on the real motor.
DEFAULT_POSITION_BANDWIDTH_RAD_S = 5.0
DEFAULT_ATTITUDE_BANDWIDTH_RAD_S = 20.0
DEFAULT_YAW_BANDWIDTH_RAD_S = 3.0


def default_se3_gains() -> SE3Gains:
    """:func:`se3_gains_for_bandwidth` at the default bandwidths."""
    return se3_gains_for_bandwidth(
        DEFAULT_POSITION_BANDWIDTH_RAD_S,
        DEFAULT_ATTITUDE_BANDWIDTH_RAD_S,
        DEFAULT_YAW_BANDWIDTH_RAD_S,
    )


def default_pid_gains() -> PIDGains:
    """:func:`pid_gains_for_bandwidth` at the default bandwidths."""
    return pid_gains_for_bandwidth(
        DEFAULT_POSITION_BANDWIDTH_RAD_S,
        DEFAULT_ATTITUDE_BANDWIDTH_RAD_S,
        DEFAULT_YAW_BANDWIDTH_RAD_S,
    )
