"""PX4's multicopter attitude controller (``AttitudeControl``), world ENU / body FLU.

Quaternion P law with reduced-attitude priority: the desired attitude is split into the
tilt that aligns the thrust axis (full gain) and the remaining yaw (weighted by
MC_YAW_WEIGHT); the error ``e = 2 imag(canonical(q^-1 q_d))`` [rad] times the gains
(MC_ROLL_P 6.5, MC_PITCH_P 6.5, MC_YAW_P 2.8 / MC_YAW_WEIGHT 0.4) is the body-rate
setpoint, plus the yaw-rate feedforward rotated into the body, limited to
MC_ROLLRATE_MAX / MC_PITCHRATE_MAX 220 deg/s and MC_YAWRATE_MAX 200 deg/s. The algorithm
is frame-independent, so running it in ENU/FLU is PX4's NED/FRD controller exactly
(a positive ENU yaw rate is a negative NED one).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import quat
from .quat import Quat, Vec


@dataclass(frozen=True, slots=True)
class AttitudeGains:
    """Attitude P gains [1/s], yaw weight and body-rate limits [rad/s]; PX4 defaults."""

    p: Vec = (6.5, 6.5, 2.8)
    yaw_weight: float = 0.4
    rate_max: Vec = (math.radians(220.0), math.radians(220.0), math.radians(200.0))


def rate_setpoint(q: Quat, q_sp: Quat, yaw_rate_ff: float | None, gains: AttitudeGains) -> Vec:
    """Body-rate setpoint FLU [rad/s] steering attitude ``q`` to ``q_sp`` (both q_enu_flu).

    ``yaw_rate_ff`` is a world-frame (ENU, counter-clockwise) yaw rate [rad/s] or None.
    """
    yaw_w = min(max(gains.yaw_weight, 0.0), 1.0)
    e_z = quat.dcm_z(q)
    e_z_d = quat.dcm_z(q_sp)
    qd_red = quat.from_two_vectors(e_z, e_z_d)
    if abs(qd_red[1]) > 1.0 - 1e-5 or abs(qd_red[2]) > 1.0 - 1e-5:
        qd_red = q_sp
    else:
        qd_red = quat.mul(qd_red, q)
    q_mix = quat.canonical(quat.mul(quat.conj(qd_red), q_sp))
    mw = min(max(q_mix[0], -1.0), 1.0)
    mz = min(max(q_mix[3], -1.0), 1.0)
    qd = quat.mul(
        qd_red, (math.cos(yaw_w * math.acos(mw)), 0.0, 0.0, math.sin(yaw_w * math.asin(mz)))
    )
    qe = quat.canonical(quat.mul(quat.conj(q), qd))
    yaw_gain = gains.p[2] / yaw_w if yaw_w > 1e-4 else gains.p[2]
    rates = [2.0 * qe[1] * gains.p[0], 2.0 * qe[2] * gains.p[1], 2.0 * qe[3] * yaw_gain]
    if yaw_rate_ff is not None and math.isfinite(yaw_rate_ff):
        w, x, y, z = q
        # world z expressed in the body: the third row of R(q)
        zb = (2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y))
        rates = [r + c * yaw_rate_ff for r, c in zip(rates, zb, strict=True)]
    return tuple(min(max(r, -lim), lim) for r, lim in zip(rates, gains.rate_max, strict=True))  # type: ignore[return-value]
