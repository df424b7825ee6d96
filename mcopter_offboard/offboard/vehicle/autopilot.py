"""What differs between PX4 and ArduPilot for an offboard controller.

From the vehicle's HEARTBEAT ``autopilot`` field: MAV_AUTOPILOT_PX4 (12) or
MAV_AUTOPILOT_ARDUPILOTMEGA (3). Encodings (checked against the autopilots' sources):

- PX4: ``custom_mode`` holds the main mode in bits 16-23 and the sub mode in bits 24-31;
  OFFBOARD = main mode 6 (6 << 16 = 393216). Entered with MAV_CMD_DO_SET_MODE
  (param1 = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, param2 = main, param3 = sub) once setpoints
  have streamed for >= 1 s. Takes SET_ATTITUDE_TARGET (attitude or rates + thrust); up to
  v1.13 also SET_ACTUATOR_CONTROL_TARGET. Landing is MAV_CMD_NAV_LAND (AUTO_LAND).
- ArduPilot Copter: ``custom_mode`` is the mode number: GUIDED_NOGPS = 20, LAND = 9. Takes
  SET_ATTITUDE_TARGET in GUIDED_NOGPS; ``thrust`` is a thrust (not a climb rate) only with
  bit 3 of GUID_OPTIONS. Thrust: linear in force (each autopilot linearises its motors
  itself), hover thrust MOT_THST_HOVER (PX4: MPC_THR_HOVER); ArduPilot boosts it by
  1 / cos(tilt) (ATC_ANGLE_BOOST).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..link.mav import mavlink, mavutil

#: PX4's main modes and AUTO's sub modes by number, from pymavlink's ``mavutil.px4_map``
#: (name -> (base mode, main mode, sub mode); PX4 px4_custom_mode.h)
PX4_AUTO = mavutil.PX4_CUSTOM_MAIN_MODE_AUTO
PX4_MAIN_MODES = {main: name for name, (_, main, _) in mavutil.px4_map.items() if main != PX4_AUTO}
PX4_MAIN_MODES[PX4_AUTO] = "AUTO"
PX4_AUTO_SUB_MODES = {
    sub: name for name, (_, main, sub) in mavutil.px4_map.items() if main == PX4_AUTO
}
PX4_OFFBOARD = mavutil.PX4_CUSTOM_MAIN_MODE_OFFBOARD
PX4_AUTO_RTL = mavutil.PX4_CUSTOM_SUB_MODE_AUTO_RTL
PX4_AUTO_LAND = mavutil.PX4_CUSTOM_SUB_MODE_AUTO_LAND
#: ArduPilot Copter's modes by number, pymavlink's ``mavutil.mode_mapping_acm`` (Copter
#: mode.h)
ARDUPILOT_COPTER_MODES = dict(mavutil.mode_mapping_acm)
_ARDUPILOT_NUMBER = {name: number for number, name in ARDUPILOT_COPTER_MODES.items()}
ARDUPILOT_GUIDED_NOGPS = _ARDUPILOT_NUMBER["GUIDED_NOGPS"]
ARDUPILOT_LAND = _ARDUPILOT_NUMBER["LAND"]
ARDUPILOT_RTL = _ARDUPILOT_NUMBER["RTL"]
#: GUID_OPTIONS bit 3: SET_ATTITUDE_TARGET ``thrust`` is thrust, not a climb rate.
GUID_OPTIONS_THRUST_BIT = 8


@dataclass(frozen=True, slots=True)
class Personality:
    """How to drive one autopilot family in offboard control."""

    name: str
    autopilot_id: int
    offboard_mode_params: tuple[float, float, float]
    outputs: tuple[str, ...]
    #: the normalised hover thrust parameter (the thrust map's prior)
    hover_thrust_param: str
    #: the parameter that boosts thrust with tilt (None: the autopilot sends it as is)
    angle_boost_param: str | None
    #: the failsafe that lands when the companion goes silent: (parameter, value, MAVLink
    #: type); PX4 COM_OBL_RC_ACT 4 = Land after COM_OF_LOSS_T without setpoints
    #: (commander module.yaml); ArduPilot FS_GCS_ENABLE 5 = Land after FS_GCS_TIMEOUT
    #: without the HEARTBEAT of its GCS, sysid MAV_GCS_SYSID = 255 = us (Copter events.cpp)
    land_failsafe: tuple[str, int, int]
    #: integer parameters travel bytewise in the float (PX4) or C-cast (ArduPilot)
    params_bytewise: bool
    #: the attitude loop's proportional gains (roll, pitch, yaw) [1/s] and their defaults
    attitude_p_params: tuple[str, str, str]
    attitude_p_defaults: tuple[float, float, float]
    #: the angular acceleration limits (roll, pitch, yaw) [deg/s^2] whose half bounds the
    #: deceleration of the autopilot's angle loop, and their defaults (None: a linear loop)
    attitude_accel_params: tuple[str, str, str] | None = None
    attitude_accel_defaults: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def is_offboard(self, custom_mode: int) -> bool:
        """Whether a HEARTBEAT ``custom_mode`` is our offboard mode."""
        if self.autopilot_id == mavlink.MAV_AUTOPILOT_PX4:
            return (custom_mode >> 16) & 0xFF == PX4_OFFBOARD
        return custom_mode == ARDUPILOT_GUIDED_NOGPS

    def is_landing(self, custom_mode: int) -> bool:
        """Whether a HEARTBEAT ``custom_mode`` is the autopilot's own landing (or return)."""
        if self.autopilot_id == mavlink.MAV_AUTOPILOT_PX4:
            main, sub = (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF
            return main == PX4_AUTO and sub in (PX4_AUTO_RTL, PX4_AUTO_LAND)
        return custom_mode in (ARDUPILOT_LAND, ARDUPILOT_RTL)

    def mode_name(self, custom_mode: int) -> str:
        """Readable name of a ``custom_mode`` (for messages and logs)."""
        if self.autopilot_id == mavlink.MAV_AUTOPILOT_PX4:
            main = (custom_mode >> 16) & 0xFF
            sub = (custom_mode >> 24) & 0xFF
            name = PX4_MAIN_MODES.get(main, f"MAIN{main}")
            if main == PX4_AUTO:
                name += "." + PX4_AUTO_SUB_MODES.get(sub, f"SUB{sub}")
            return name
        return ARDUPILOT_COPTER_MODES.get(custom_mode, f"MODE{custom_mode}")

    @property
    def offboard_mode_name(self) -> str:
        if self.autopilot_id == mavlink.MAV_AUTOPILOT_PX4:
            return PX4_MAIN_MODES[PX4_OFFBOARD]
        return ARDUPILOT_COPTER_MODES[ARDUPILOT_GUIDED_NOGPS]


PX4 = Personality(
    name="PX4",
    autopilot_id=mavlink.MAV_AUTOPILOT_PX4,
    offboard_mode_params=(
        float(mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED),
        float(PX4_OFFBOARD),
        0.0,
    ),
    outputs=("attitude", "rates", "thrust_torque", "rotors"),
    hover_thrust_param="MPC_THR_HOVER",
    angle_boost_param=None,
    land_failsafe=("COM_OBL_RC_ACT", 4, mavlink.MAV_PARAM_TYPE_INT32),
    params_bytewise=True,
    attitude_p_params=("MC_ROLL_P", "MC_PITCH_P", "MC_YAW_P"),
    attitude_p_defaults=(6.5, 6.5, 2.8),
)
ARDUPILOT = Personality(
    name="ArduPilot",
    autopilot_id=mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
    offboard_mode_params=(
        float(mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED),
        float(ARDUPILOT_GUIDED_NOGPS),
        0.0,
    ),
    outputs=("attitude", "rates"),
    hover_thrust_param="MOT_THST_HOVER",
    angle_boost_param="ATC_ANGLE_BOOST",
    land_failsafe=("FS_GCS_ENABLE", 5, mavlink.MAV_PARAM_TYPE_INT8),
    params_bytewise=False,
    attitude_p_params=("ATC_ANG_RLL_P", "ATC_ANG_PIT_P", "ATC_ANG_YAW_P"),
    attitude_p_defaults=(4.5, 4.5, 4.5),
    attitude_accel_params=("ATC_ACC_R_MAX", "ATC_ACC_P_MAX", "ATC_ACC_Y_MAX"),
    attitude_accel_defaults=(1100.0, 1100.0, 270.0),
)

#: AC_AttitudeControl.h: the angle loop's deceleration bounds [deg/s^2], roll/pitch and yaw
#: (AC_ATTITUDE_ACCEL_RP_CONTROLLER_{MIN,MAX}_RADSS, AC_ATTITUDE_ACCEL_Y_CONTROLLER_...)
ARDUPILOT_DECEL_BOUNDS_DEG_S2 = ((40.0, 720.0), (40.0, 720.0), (10.0, 120.0))


def ardupilot_angle_decel_rad_s2(accel_max_deg_s2: tuple[float, float, float]) -> np.ndarray:
    """The deceleration [rad/s^2] of ArduPilot's angle loop per axis: half the axis'
    ATC_ACC_*_MAX within its bounds (``update_ang_vel_target_from_att_error``)."""
    return np.radians(
        [
            min(max(0.5 * a, lo), hi)
            for a, (lo, hi) in zip(accel_max_deg_s2, ARDUPILOT_DECEL_BOUNDS_DEG_S2, strict=True)
        ]
    )


def identify(autopilot_id: int) -> Personality | None:
    """The personality for a HEARTBEAT ``autopilot`` value, or None if unsupported."""
    for p in (PX4, ARDUPILOT):
        if p.autopilot_id == autopilot_id:
            return p
    return None


def is_vehicle_heartbeat(msg: object) -> bool:
    """A HEARTBEAT from an autopilot (not a GCS, companion, gimbal, or an INVALID one)."""
    return (
        msg.get_type() == "HEARTBEAT"
        and msg.autopilot != mavlink.MAV_AUTOPILOT_INVALID
        and msg.type
        not in (
            mavlink.MAV_TYPE_GCS,
            mavlink.MAV_TYPE_ONBOARD_CONTROLLER,
            mavlink.MAV_TYPE_GIMBAL,
            mavlink.MAV_TYPE_ADSB,
        )
    )
