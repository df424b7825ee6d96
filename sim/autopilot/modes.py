"""Flight modes as PX4 and ArduPilot Copter encode them, and what the simulator does in each.

PX4 ``custom_mode``: main mode in bits 16-23, sub mode in bits 24-31 (``px4_custom_mode``
union of src/modules/commander/px4_custom_mode.h); OFFBOARD = 6 << 16 = 393216,
POSCTL = 3 << 16 = 196608, AUTO.LOITER = (4 << 16) | (3 << 24) = 50593792.
ArduPilot Copter ``custom_mode``: the mode number (GUIDED 4, GUIDED_NOGPS 20, LAND 9 ...).
The numbers are pymavlink's (``mavutil.PX4_CUSTOM_MAIN_MODE_*`` / ``PX4_CUSTOM_SUB_MODE_*``,
``mavutil.mode_mapping_acm``); tests/test_sim_personality_facts.py pins them and fly's
own table (mcopter_offboard/offboard/autopilot.py) to the same values.

Each supported mode maps to a :class:`Behaviour` of the simulated autopilot. Without an RC
transmitter the simulator treats PX4 POSCTL and ArduPilot ALT_HOLD / LOITER / POSHOLD /
BRAKE as "sticks centred": hold the position. ArduPilot STABILIZE with no pilot is zero
throttle (motors at idle).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from pymavlink import mavutil


class SimPersonality(enum.StrEnum):
    PX4 = "px4"
    ARDUPILOT = "ardupilot"


class Behaviour(enum.Enum):
    """What the autopilot does in a mode."""

    IDLE = "idle"  # motors at idle (no pilot input)
    HOLD = "hold"  # hold the position where the mode was entered
    TAKEOFF = "takeoff"  # climb to the take-off altitude, then hold
    LAND = "land"  # descend at the land speed, disarm on the ground
    RTL = "rtl"  # fly to home at the current altitude, then land
    EXTERNAL = "external"  # follow the client's setpoints (PX4 OFFBOARD, ArduPilot GUIDED*)


@dataclass(frozen=True, slots=True)
class Mode:
    """One flight mode: its name, HEARTBEAT ``custom_mode`` and behaviour."""

    name: str
    custom_mode: int
    behaviour: Behaviour
    armable: bool = True


def px4_custom_mode(main: int, sub: int = 0) -> int:
    """PX4 ``custom_mode`` of a main / sub mode."""
    return ((main & 0xFF) << 16) | ((sub & 0xFF) << 24)


PX4_MAIN_POSCTL = mavutil.PX4_CUSTOM_MAIN_MODE_POSCTL
PX4_MAIN_AUTO = mavutil.PX4_CUSTOM_MAIN_MODE_AUTO
PX4_MAIN_OFFBOARD = mavutil.PX4_CUSTOM_MAIN_MODE_OFFBOARD
PX4_SUB_TAKEOFF = mavutil.PX4_CUSTOM_SUB_MODE_AUTO_TAKEOFF
PX4_SUB_LOITER = mavutil.PX4_CUSTOM_SUB_MODE_AUTO_LOITER
PX4_SUB_RTL = mavutil.PX4_CUSTOM_SUB_MODE_AUTO_RTL
PX4_SUB_LAND = mavutil.PX4_CUSTOM_SUB_MODE_AUTO_LAND

PX4_MODES: dict[tuple[int, int], Mode] = {
    (main, sub): Mode(name, px4_custom_mode(main, sub), behaviour, armable)
    for name, main, sub, behaviour, armable in (
        ("POSCTL", PX4_MAIN_POSCTL, 0, Behaviour.HOLD, True),
        ("AUTO.TAKEOFF", PX4_MAIN_AUTO, PX4_SUB_TAKEOFF, Behaviour.TAKEOFF, True),
        ("AUTO.LOITER", PX4_MAIN_AUTO, PX4_SUB_LOITER, Behaviour.HOLD, True),
        ("AUTO.RTL", PX4_MAIN_AUTO, PX4_SUB_RTL, Behaviour.RTL, False),
        ("AUTO.LAND", PX4_MAIN_AUTO, PX4_SUB_LAND, Behaviour.LAND, False),
        ("OFFBOARD", PX4_MAIN_OFFBOARD, 0, Behaviour.EXTERNAL, True),
    )
}
PX4_POSCTL = PX4_MODES[(PX4_MAIN_POSCTL, 0)]
PX4_TAKEOFF = PX4_MODES[(PX4_MAIN_AUTO, PX4_SUB_TAKEOFF)]
PX4_HOLD = PX4_MODES[(PX4_MAIN_AUTO, PX4_SUB_LOITER)]
PX4_RTL = PX4_MODES[(PX4_MAIN_AUTO, PX4_SUB_RTL)]
PX4_LAND = PX4_MODES[(PX4_MAIN_AUTO, PX4_SUB_LAND)]
PX4_OFFBOARD = PX4_MODES[(PX4_MAIN_OFFBOARD, 0)]

_ACM = {name: number for number, name in mavutil.mode_mapping_acm.items()}
AP_STABILIZE, AP_ALT_HOLD, AP_GUIDED = _ACM["STABILIZE"], _ACM["ALT_HOLD"], _ACM["GUIDED"]
AP_LOITER, AP_RTL, AP_LAND = _ACM["LOITER"], _ACM["RTL"], _ACM["LAND"]
AP_POSHOLD, AP_BRAKE, AP_GUIDED_NOGPS = _ACM["POSHOLD"], _ACM["BRAKE"], _ACM["GUIDED_NOGPS"]

ARDUPILOT_MODES: dict[int, Mode] = {
    mode.custom_mode: mode
    for mode in (
        Mode("STABILIZE", AP_STABILIZE, Behaviour.IDLE),
        Mode("ALT_HOLD", AP_ALT_HOLD, Behaviour.HOLD),
        Mode("GUIDED", AP_GUIDED, Behaviour.EXTERNAL),
        Mode("LOITER", AP_LOITER, Behaviour.HOLD),
        Mode("RTL", AP_RTL, Behaviour.RTL, armable=False),
        Mode("LAND", AP_LAND, Behaviour.LAND, armable=False),
        Mode("POSHOLD", AP_POSHOLD, Behaviour.HOLD),
        Mode("BRAKE", AP_BRAKE, Behaviour.HOLD),
        Mode("GUIDED_NOGPS", AP_GUIDED_NOGPS, Behaviour.EXTERNAL),
    )
}


def boot_mode(personality: SimPersonality) -> Mode:
    """Mode at power-on: PX4 POSCTL, ArduPilot STABILIZE."""
    return PX4_POSCTL if personality is SimPersonality.PX4 else ARDUPILOT_MODES[AP_STABILIZE]


def px4_mode(main: int, sub: int) -> Mode | None:
    """The PX4 mode of DO_SET_MODE param2/param3 (None: not simulated)."""
    if main in (PX4_MAIN_POSCTL, PX4_MAIN_OFFBOARD):
        sub = 0  # these main modes have no sub modes
    return PX4_MODES.get((main, sub))


def ardupilot_mode(number: int) -> Mode | None:
    """The ArduPilot Copter mode of a mode number (None: not simulated)."""
    return ARDUPILOT_MODES.get(number)


def hold_mode(personality: SimPersonality) -> Mode:
    """The mode a failsafe or a finished take-off holds in."""
    return PX4_HOLD if personality is SimPersonality.PX4 else ARDUPILOT_MODES[AP_LOITER]


def land_mode(personality: SimPersonality) -> Mode:
    """The landing mode: PX4 AUTO.LAND, ArduPilot LAND."""
    return PX4_LAND if personality is SimPersonality.PX4 else ARDUPILOT_MODES[AP_LAND]


def rtl_mode(personality: SimPersonality) -> Mode:
    """The return-to-launch mode: PX4 AUTO.RTL, ArduPilot RTL."""
    return PX4_RTL if personality is SimPersonality.PX4 else ARDUPILOT_MODES[AP_RTL]
