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
  bit 3 of GUID_OPTIONS. Thrust model parameter: MOT_THST_EXPO (PX4: THR_MDL_FAC).
"""

from __future__ import annotations

from dataclasses import dataclass

from .mav import mavlink

PX4_MAIN_MODES = {
    1: "MANUAL",
    2: "ALTCTL",
    3: "POSCTL",
    4: "AUTO",
    5: "ACRO",
    6: "OFFBOARD",
    7: "STABILIZED",
    8: "RATTITUDE",
}
PX4_AUTO_SUB_MODES = {2: "TAKEOFF", 3: "LOITER", 4: "MISSION", 5: "RTL", 6: "LAND"}
PX4_OFFBOARD = 6
ARDUPILOT_COPTER_MODES = {
    0: "STABILIZE",
    2: "ALT_HOLD",
    3: "AUTO",
    4: "GUIDED",
    5: "LOITER",
    6: "RTL",
    9: "LAND",
    16: "POSHOLD",
    17: "BRAKE",
    20: "GUIDED_NOGPS",
}
ARDUPILOT_GUIDED_NOGPS = 20
ARDUPILOT_LAND = 9
#: GUID_OPTIONS bit 3: SET_ATTITUDE_TARGET ``thrust`` is thrust, not a climb rate.
GUID_OPTIONS_THRUST_BIT = 8


@dataclass(frozen=True, slots=True)
class Personality:
    """How to drive one autopilot family in offboard control."""

    name: str
    autopilot_id: int
    offboard_mode_params: tuple[float, float, float]
    outputs: tuple[str, ...]
    thrust_model_param: str
    #: the attitude loop's proportional gains (roll, pitch, yaw) [1/s] and their defaults
    attitude_p_params: tuple[str, str, str]
    attitude_p_defaults: tuple[float, float, float]

    def is_offboard(self, custom_mode: int) -> bool:
        """Whether a HEARTBEAT ``custom_mode`` is our offboard mode."""
        if self.autopilot_id == mavlink.MAV_AUTOPILOT_PX4:
            return (custom_mode >> 16) & 0xFF == PX4_OFFBOARD
        return custom_mode == ARDUPILOT_GUIDED_NOGPS

    def mode_name(self, custom_mode: int) -> str:
        """Readable name of a ``custom_mode`` (for messages and logs)."""
        if self.autopilot_id == mavlink.MAV_AUTOPILOT_PX4:
            main = (custom_mode >> 16) & 0xFF
            sub = (custom_mode >> 24) & 0xFF
            name = PX4_MAIN_MODES.get(main, f"MAIN{main}")
            if main == 4:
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
    thrust_model_param="THR_MDL_FAC",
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
    thrust_model_param="MOT_THST_EXPO",
    attitude_p_params=("ATC_ANG_RLL_P", "ATC_ANG_PIT_P", "ATC_ANG_YAW_P"),
    attitude_p_defaults=(4.5, 4.5, 4.5),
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
