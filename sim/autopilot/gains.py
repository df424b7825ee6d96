"""The cascade's gains from the autopilot's parameters (PX4 or ArduPilot names, SI units).

:func:`cascade_gains` reads a :class:`~.params.ParamStore` (a default where the
personality has no such parameter): PX4's MC_* rate and attitude gains and MPC_* position
gains; for ArduPilot its WPNAV_* speeds over PX4's loops and, with ``firmware``,
ArduCopter's ATC_RAT_* rate PIDs (in the cascade's torque units through the two
normalisations of :mod:`.allocation`, the yaw error low-passed at ATC_RAT_YAW_FLTE), its
angle P gains ATC_ANG_*_P (no yaw weighting: its thrust-heading split equals the full error
for small angles) and its input shaping (:mod:`.ardupilot_input`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .allocation import ControlAllocator
from .ardupilot_input import InputShaping
from .attitude_control import AttitudeGains
from .params import ParamStore
from .position_control import PositionGains
from .quat import Vec
from .rate_control import RateGains


@dataclass(frozen=True, slots=True)
class CascadeGains:
    """Every loop's gains: rate PID, attitude P, position / velocity, ArduPilot's input."""

    rate: RateGains = field(default_factory=RateGains)
    attitude: AttitudeGains = field(default_factory=AttitudeGains)
    position: PositionGains = field(default_factory=PositionGains)
    shaping: InputShaping = field(default_factory=InputShaping)


def cascade_gains(
    params: ParamStore, *, px4: bool, firmware: bool, alloc: ControlAllocator
) -> CascadeGains:
    """The gains the parameters set now; ``alloc`` converts ArduPilot's torque unit."""
    p = params.value
    if px4:
        return CascadeGains(
            rate=RateGains(
                p=(p("MC_ROLLRATE_P", 0.15), p("MC_PITCHRATE_P", 0.15), p("MC_YAWRATE_P", 0.2)),
                i=(p("MC_ROLLRATE_I", 0.2), p("MC_PITCHRATE_I", 0.2), p("MC_YAWRATE_I", 0.1)),
                d=(p("MC_ROLLRATE_D", 0.003), p("MC_PITCHRATE_D", 0.003), p("MC_YAWRATE_D", 0)),
                ff=(p("MC_ROLLRATE_FF", 0), p("MC_PITCHRATE_FF", 0), p("MC_YAWRATE_FF", 0)),
                int_lim=(p("MC_RR_INT_LIM", 0.3), p("MC_PR_INT_LIM", 0.3), p("MC_YR_INT_LIM", 0.3)),
            ),
            attitude=AttitudeGains(
                p=(p("MC_ROLL_P", 6.5), p("MC_PITCH_P", 6.5), p("MC_YAW_P", 2.8)),
                yaw_weight=p("MC_YAW_WEIGHT", 0.4),
                rate_max=tuple(
                    math.radians(p(n, d))
                    for n, d in (
                        ("MC_ROLLRATE_MAX", 220.0),
                        ("MC_PITCHRATE_MAX", 220.0),
                        ("MC_YAWRATE_MAX", 200.0),
                    )
                ),
            ),
            position=PositionGains(
                xy_p=p("MPC_XY_P", 0.95),
                z_p=p("MPC_Z_P", 1.0),
                xy_vel_p=p("MPC_XY_VEL_P_ACC", 1.8),
                xy_vel_i=p("MPC_XY_VEL_I_ACC", 0.4),
                xy_vel_d=p("MPC_XY_VEL_D_ACC", 0.2),
                z_vel_p=p("MPC_Z_VEL_P_ACC", 4.0),
                z_vel_i=p("MPC_Z_VEL_I_ACC", 2.0),
                z_vel_d=p("MPC_Z_VEL_D_ACC", 0.0),
                xy_vel_max=p("MPC_XY_VEL_MAX", 12.0),
                z_vel_max_up=p("MPC_Z_VEL_MAX_UP", 3.0),
                z_vel_max_dn=p("MPC_Z_VEL_MAX_DN", 1.5),
                tilt_max_rad=math.radians(p("MPC_TILTMAX_AIR", 45.0)),
                thr_min=p("MPC_THR_MIN", 0.05),
                thr_max=p("MPC_THR_MAX", 1.0),
            ),
        )
    position = PositionGains(
        z_vel_max_up=p("WPNAV_SPEED_UP", 250.0) / 100.0,
        z_vel_max_dn=p("WPNAV_SPEED_DN", 150.0) / 100.0,
        xy_vel_max=p("WPNAV_SPEED", 1000.0) / 100.0,
    )
    if not firmware:
        return CascadeGains(position=position)
    unit = alloc.ardupilot_torque_per_unit_nm / alloc.torque_per_unit_nm

    def rate(term: str, defaults: Vec) -> Vec:
        """ATC_RAT_{RLL,PIT,YAW}_<term> in the cascade's (PX4's) torque units."""
        names = ("ATC_RAT_RLL_", "ATC_RAT_PIT_", "ATC_RAT_YAW_")
        k = [p(n + term, d) for n, d in zip(names, defaults, strict=True)]
        return (k[0] * unit[0], k[1] * unit[1], k[2] * unit[2])

    return CascadeGains(
        rate=RateGains(
            p=rate("P", (0.135, 0.135, 0.18)),
            i=rate("I", (0.135, 0.135, 0.018)),
            d=rate("D", (0.0036, 0.0036, 0.0)),
            ff=rate("FF", (0.0, 0.0, 0.0)),
            int_lim=rate("IMAX", (0.5, 0.5, 0.5)),
            dgyro_cutoff_hz=p("ATC_RAT_RLL_FLTD", 20.0),
            error_filter_hz=(
                p("ATC_RAT_RLL_FLTE", 0.0),
                p("ATC_RAT_PIT_FLTE", 0.0),
                p("ATC_RAT_YAW_FLTE", 2.5),
            ),
        ),
        attitude=AttitudeGains(
            p=(p("ATC_ANG_RLL_P", 4.5), p("ATC_ANG_PIT_P", 4.5), p("ATC_ANG_YAW_P", 4.5)),
            yaw_weight=1.0,
            rate_max=AttitudeGains().rate_max,
        ),
        position=position,
        shaping=InputShaping(
            accel_max_rad_s2=(
                math.radians(p("ATC_ACC_R_MAX", 1100.0)),
                math.radians(p("ATC_ACC_P_MAX", 1100.0)),
                math.radians(p("ATC_ACC_Y_MAX", 270.0)),
            ),
            input_tc_s=p("ATC_INPUT_TC", 0.15),
            feedforward=bool(p("ATC_RATE_FF_ENAB", 1)),
        ),
    )
