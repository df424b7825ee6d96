"""Gains of the two baseline controllers (SE(3) geometric and PX4-style cascade).

Every gain is normalised by mass or inertia (units of rad/s powers), so a gain set fixes
the linearised closed-loop poles whatever the vehicle: the helpers below turn poles into
gains (:func:`se3_gains_from_poles`, :func:`pid_gains_from_poles`, and the one-bandwidth
shorthands ``*_for_bandwidth``) and gains back into poles (``position_poles`` /
``attitude_poles``), which is how ``docs/results.md`` states the tuning.

The default gains (those of ``configs/paper_quad.yaml``) place the baselines' poles on the
linearised closed-loop poles of the paper's law (:data:`LAW_POLES`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Annotated

import numpy as np
from pydantic import Field

from .types import (
    MAX_ACCELERATION_M_S2,
    DerivativeGainVec3,
    Frozen,
    Gain1Vec3,
    Gain2Vec3,
    NonNegative,
    NonNegativeGain2Vec3,
    NonNegativeGain3Vec3,
    Positive,
    Vec3,
    at_least,
)

#: Why a gain is bounded (see :mod:`.types`): 1/s^n gains <= (1e5)^n.
_POLE = "a pole beyond 1e5 rad/s has no discrete-time realisation"
#: A low-pass cutoff [Hz]: 0.01 Hz (a 16 s time constant) .. 10 kHz (the fastest control rate).
_CUTOFF = Annotated[
    Positive,
    Field(le=10_000.0),
    at_least(0.01, "a filter slower than 16 s removes the whole signal"),
]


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

    kx: Gain2Vec3 = Field(
        description=f"position gain k_x / m, per ENU axis [1/s^2] (> 0, <= 1e10: {_POLE})"
    )
    kv: Gain1Vec3 = Field(
        description=f"velocity gain k_v / m, per ENU axis [1/s] (> 0, <= 1e5: {_POLE})"
    )
    ki: NonNegativeGain3Vec3 = Field(
        default=(0.0, 0.0, 0.0),
        description=f"position integral gain / m [1/s^3]; 0 = no integral term; <= 1e15 ({_POLE})",
    )
    integral_limit_m_s2: NonNegative = Field(
        default=5.0,
        le=MAX_ACCELERATION_M_S2,
        description="bound on |ki * integral| per axis (anti-windup) [m/s^2], <= 100 (10 g)",
    )
    kr: Gain2Vec3 = Field(
        description=f"attitude gain J^-1 k_R, per body FLU axis [1/s^2] (> 0, <= 1e10: {_POLE})"
    )
    kw: Gain1Vec3 = Field(
        description=f"body-rate gain J^-1 k_Omega, per body FLU axis [1/s] (> 0, <= 1e5: {_POLE})"
    )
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

    position_p: Gain1Vec3 = Field(
        description=f"MPC_XY_P / MPC_Z_P, per ENU axis [1/s] (> 0, <= 1e5: {_POLE})"
    )
    velocity_p: Gain1Vec3 = Field(
        description=f"MPC_*_VEL_P_ACC, per ENU axis [1/s] (> 0, <= 1e5: {_POLE})"
    )
    velocity_i: NonNegativeGain2Vec3 = Field(
        description=f"MPC_*_VEL_I_ACC, per ENU axis [1/s^2]; 0 = no integral term; <= 1e10 "
        f"({_POLE})"
    )
    velocity_d: DerivativeGainVec3 = Field(
        default=(0.0, 0.0, 0.0),
        description="MPC_*_VEL_D_ACC, on the measured velocity [-]; 0 = no derivative term; "
        "<= 100 (the loop's inertia 1 + d a hundredfold: the response is frozen)",
    )
    velocity_i_limit_m_s2: NonNegative = Field(
        default=5.0,
        le=MAX_ACCELERATION_M_S2,
        description="bound on the velocity integral's acceleration [m/s^2], <= 100 (10 g)",
    )
    velocity_d_cutoff_hz: _CUTOFF = Field(
        default=5.0,
        description="MPC_VELD_LP, low-pass on the velocity derivative [Hz], 0.01 .. 10 000 "
        "(a 16 s filter .. the fastest control rate)",
    )
    tilt_max_rad: Positive = Field(
        default=0.785, le=1.5, description="MPC_TILTMAX_AIR, largest commanded tilt [rad]"
    )
    attitude_p: Gain1Vec3 = Field(
        description=f"MC_ROLL_P, MC_PITCH_P, MC_YAW_P, body FLU [1/s] (> 0, <= 1e5: {_POLE})"
    )
    rate_p: Gain1Vec3 = Field(description=f"MC_*RATE_P, body FLU [1/s] (> 0, <= 1e5: {_POLE})")
    rate_i: NonNegativeGain2Vec3 = Field(
        default=(0.0, 0.0, 0.0),
        description=f"MC_*RATE_I, body FLU [1/s^2]; 0 = no integral term; <= 1e10 ({_POLE})",
    )
    rate_d: DerivativeGainVec3 = Field(
        default=(0.0, 0.0, 0.0),
        description="MC_*RATE_D, on the measured rate, body FLU [-]; 0 = no derivative term; "
        "<= 100 (the loop's inertia 1 + d a hundredfold: the response is frozen)",
    )
    rate_i_limit_rad_s2: NonNegative = Field(
        default=20.0,
        le=1e5,
        description="bound on the rate integral's angular acceleration [rad/s^2], <= 1e5 "
        "(1000 x what the paper's rotors produce)",
    )
    rate_d_cutoff_hz: _CUTOFF = Field(
        default=30.0,
        description="IMU_DGYRO_CUTOFF, low-pass on the rate derivative [Hz], 0.01 .. 10 000 "
        "(a 16 s filter .. the fastest control rate)",
    )

    def position_poles(self, axis: int = 0) -> np.ndarray:
        """Closed-loop translational poles of one ENU axis (ideal inner loops) [rad/s]."""
        a = axis
        return _p_pid_poles(
            self.position_p[a], self.velocity_p[a], self.velocity_i[a], self.velocity_d[a]
        )

    def attitude_poles(self, axis: int = 0) -> np.ndarray:
        """Closed-loop rotational poles of one body axis [rad/s]."""
        a = axis
        return _p_pid_poles(self.attitude_p[a], self.rate_p[a], self.rate_i[a], self.rate_d[a])


def _p_pid_poles(outer_p: float, p: float, i: float, d: float) -> np.ndarray:
    """Poles of a P loop around a PID loop on a double integrator:
    ``(1 + d) s^3 + p s^2 + (p outer_p + i) s + i outer_p`` (second order when i = 0)."""
    if i == 0.0:
        return _roots([1.0 + d, p, p * outer_p])
    return _roots([1.0 + d, p, p * outer_p + i, i * outer_p])


Poles = Sequence[complex]

#: Linearised closed-loop poles of motor_sta with the gains of configs/paper_quad.yaml, as
#: its author states them there (translation x, y and z; the roll/pitch attitude pole on its
#: rate loop, whose slow PI pole -3.3 is left out: its zero nearly cancels it) [rad/s].
#: Yaw: the law's outer pole k_1R,z = 4 and the fast pole of its rate loop
#: s^2 + (k_2 / sqrt(phi)) s + alpha / phi = s^2 + 9.49 s + 20 (poles -3.2, -6.3).
LAW_POLES: dict[str, tuple[complex, ...]] = {
    "position_xy": (-5.0, -5.5 + 5.5j, -5.5 - 5.5j),
    "position_z": (-4.0, -3.6, -27.7),
    "attitude_rp": (-30.0, -59.9),
    "attitude_yaw": (-4.0, -6.3),
}


def _coefficients(poles: Poles) -> list[float]:
    """Monic polynomial coefficients (highest power first, leading 1 dropped), rounded."""
    return [round(float(c.real), 6) for c in np.poly(np.asarray(poles, dtype=complex))[1:]]


def se3_gains_from_poles(xy: Poles, z: Poles, rp: Poles, yaw: Poles) -> SE3Gains:
    """SE(3) gains whose linearised loops have these poles [rad/s].

    ``xy``, ``z``: three translational poles (with the integral) or two (``ki = 0``);
    ``rp``, ``yaw``: two attitude poles each (s^2 + kw s + kr).
    """
    cxy, cz = _coefficients(xy), _coefficients(z)
    if len(cxy) != len(cz) or len(cxy) not in (2, 3):
        raise ValueError("give 2 or 3 translational poles for both xy and z")
    ki = (cxy[2], cxy[2], cz[2]) if len(cxy) == 3 else (0.0, 0.0, 0.0)
    arp, ayaw = _coefficients(rp), _coefficients(yaw)
    return SE3Gains(
        kv=(cxy[0], cxy[0], cz[0]),
        kx=(cxy[1], cxy[1], cz[1]),
        ki=ki,
        kw=(arp[0], arp[0], ayaw[0]),
        kr=(arp[1], arp[1], ayaw[1]),
    )


def integrator_pole(fast: Poles, target: complex) -> float:
    """The real pole -lambda [rad/s] nearest to ``target`` that the cascade admits beside
    the pair ``fast``.

    The cascade's polynomial s^3 + vp s^2 + (vp pp + vi) s + vi pp = (s + lambda) q(s),
    q(s) = s^2 + b s + c the pair ``fast``, needs a real position gain pp: a root of
    vp pp^2 - (vp pp + vi) pp + vi pp = 0 with vp = b + lambda, vp pp + vi = c + b lambda,
    vi pp = c lambda, real iff (c + b lambda)^2 >= 4 (b + lambda) c lambda, i.e. iff
    lambda <= c / (b + 2 sqrt c) or (real distinct ``fast`` only) lambda >= c / (b - 2 sqrt c).
    """
    b, c = _coefficients(fast)
    want = -float(np.real(target))
    low = c / (b + 2.0 * c**0.5)
    high = c / (b - 2.0 * c**0.5) if b > 2.0 * c**0.5 else np.inf
    if want <= low or want >= high:
        return -want
    return -(low if want - low <= high - want else high)


def _cascade_axis(fast: Poles, target: complex) -> tuple[float, float, float]:
    """(position_p, velocity_p, velocity_i) placing ``fast`` and the integrator pole."""
    lam = -integrator_pole(fast, target)
    c2, c1, c0 = _coefficients([*fast, -lam])
    disc = max(c1 * c1 - 4.0 * c2 * c0, 0.0)
    pp = (c1 + disc**0.5) / (2.0 * c2)  # the larger root: stiffer position loop
    return round(pp, 6), c2, round(c1 - c2 * pp, 6)


def pid_gains_from_poles(xy: Poles, z: Poles, rp: Poles, yaw: Poles) -> PIDGains:
    """Cascade gains for three translational poles per axis [rad/s]: the last two are
    placed, the first is the wanted integrator pole, replaced by the nearest one the
    structure admits (:func:`integrator_pole`); attitude with the two poles ``rp`` / ``yaw``
    (rate P = -(p1 + p2), attitude P = p1 p2 / rate P)."""
    pxy, vxy, ixy = _cascade_axis(xy[1:], xy[0])
    pz, vz, iz = _cascade_axis(z[1:], z[0])
    arp, ayaw = _coefficients(rp), _coefficients(yaw)
    return PIDGains(
        position_p=(pxy, pxy, pz),
        velocity_p=(vxy, vxy, vz),
        velocity_i=(ixy, ixy, iz),
        rate_p=(arp[0], arp[0], ayaw[0]),
        attitude_p=(
            round(arp[1] / arp[0], 6),
            round(arp[1] / arp[0], 6),
            round(ayaw[1] / ayaw[0], 6),
        ),
    )


def se3_gains_for_bandwidth(
    position_rad_s: float, attitude_rad_s: float, yaw_rad_s: float
) -> SE3Gains:
    """SE(3): triple translational pole at -w, double attitude poles at -a and -yaw."""
    w, a, y = position_rad_s, attitude_rad_s, yaw_rad_s
    return se3_gains_from_poles((-w, -w, -w), (-w, -w, -w), (-a, -a), (-y, -y))


def pid_gains_for_bandwidth(
    position_rad_s: float, attitude_rad_s: float, yaw_rad_s: float
) -> PIDGains:
    """Cascade: double translational pole at -w (the integrator then at -w/4, the nearest
    to -w the structure admits), attitude as SE(3)."""
    w, a, y = position_rad_s, attitude_rad_s, yaw_rad_s
    return pid_gains_from_poles((-w, -w, -w), (-w, -w, -w), (-a, -a), (-y, -y))


#: Bandwidths (position, roll/pitch, yaw) [rad/s] of the baselines retuned for the realistic
#: twin (registry names ``se3_realistic``, ``pid_realistic``): on a grid of position
#: {3, 4, 5, 6, 8, 10} x attitude {12, 15, 20, 25, 30} (yaw 4), the one with the lowest
#: position RMSE on paper_square_realistic (docs/results.md). The law's own bandwidth
#: (attitude 30 / 60 rad/s) makes both linear baselines unstable there: the 30 ms motor lag
#: and the 12-25 ms sensing delay leave no phase margin.
REALISTIC_SE3_BANDWIDTH = (5.0, 25.0, 4.0)
REALISTIC_PID_BANDWIDTH = (8.0, 25.0, 4.0)


def default_se3_gains() -> SE3Gains:
    """SE(3) on the law's poles: :func:`se3_gains_from_poles` of :data:`LAW_POLES`."""
    p = LAW_POLES
    return se3_gains_from_poles(
        p["position_xy"], p["position_z"], p["attitude_rp"], p["attitude_yaw"]
    )


def default_pid_gains() -> PIDGains:
    """The cascade on the law's poles (its integrator pole as near to the law's first
    translational pole as the structure admits): :func:`pid_gains_from_poles`."""
    p = LAW_POLES
    return pid_gains_from_poles(
        p["position_xy"], p["position_z"], p["attitude_rp"], p["attitude_yaw"]
    )
