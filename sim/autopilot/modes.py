"""Flight modes as PX4 and ArduPilot Copter encode them, and what the simulator does in each.

PX4 ``custom_mode``: main mode in bits 16-23, sub mode in bits 24-31 (``px4_custom_mode``
union of src/modules/commander/px4_custom_mode.h); OFFBOARD = 6 << 16 = 393216,
POSCTL = 3 << 16 = 196608, AUTO.LOITER = (4 << 16) | (3 << 24) = 50593792.
ArduPilot Copter ``custom_mode``: the mode number (GUIDED 4, GUIDED_NOGPS 20, LAND 9 ...).

Each supported mode maps to a :class:`Behaviour` of the simulated autopilot. Without an RC
transmitter the simulator treats PX4 POSCTL and ArduPilot ALT_HOLD / LOITER / POSHOLD /
BRAKE as "sticks centred": hold the position. ArduPilot STABILIZE with no pilot is zero
throttle (motors at idle).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass


class Personality(enum.StrEnum):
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


PX4_MAIN_POSCTL, PX4_MAIN_AUTO, PX4_MAIN_OFFBOARD = 3, 4, 6
PX4_SUB_TAKEOFF, PX4_SUB_LOITER, PX4_SUB_RTL, PX4_SUB_LAND = 2, 3, 5, 6

PX4_MODES: dict[tuple[int, int], Mode] = {
    (3, 0): Mode("POSCTL", px4_custom_mode(3), Behaviour.HOLD),
    (4, 2): Mode("AUTO.TAKEOFF", px4_custom_mode(4, 2), Behaviour.TAKEOFF),
    (4, 3): Mode("AUTO.LOITER", px4_custom_mode(4, 3), Behaviour.HOLD),
    (4, 5): Mode("AUTO.RTL", px4_custom_mode(4, 5), Behaviour.RTL, armable=False),
    (4, 6): Mode("AUTO.LAND", px4_custom_mode(4, 6), Behaviour.LAND, armable=False),
    (6, 0): Mode("OFFBOARD", px4_custom_mode(6), Behaviour.EXTERNAL),
}
PX4_POSCTL = PX4_MODES[(3, 0)]
PX4_TAKEOFF = PX4_MODES[(4, 2)]
PX4_HOLD = PX4_MODES[(4, 3)]
PX4_RTL = PX4_MODES[(4, 5)]
PX4_LAND = PX4_MODES[(4, 6)]
PX4_OFFBOARD = PX4_MODES[(6, 0)]

AP_STABILIZE, AP_ALT_HOLD, AP_GUIDED, AP_LOITER, AP_RTL = 0, 2, 4, 5, 6
AP_LAND, AP_POSHOLD, AP_BRAKE, AP_GUIDED_NOGPS = 9, 16, 17, 20

ARDUPILOT_MODES: dict[int, Mode] = {
    0: Mode("STABILIZE", 0, Behaviour.IDLE),
    2: Mode("ALT_HOLD", 2, Behaviour.HOLD),
    4: Mode("GUIDED", 4, Behaviour.EXTERNAL),
    5: Mode("LOITER", 5, Behaviour.HOLD),
    6: Mode("RTL", 6, Behaviour.RTL, armable=False),
    9: Mode("LAND", 9, Behaviour.LAND, armable=False),
    16: Mode("POSHOLD", 16, Behaviour.HOLD),
    17: Mode("BRAKE", 17, Behaviour.HOLD),
    20: Mode("GUIDED_NOGPS", 20, Behaviour.EXTERNAL),
}


def boot_mode(personality: Personality) -> Mode:
    """Mode at power-on: PX4 POSCTL, ArduPilot STABILIZE."""
    return PX4_POSCTL if personality is Personality.PX4 else ARDUPILOT_MODES[AP_STABILIZE]


def px4_mode(main: int, sub: int) -> Mode | None:
    """The PX4 mode of DO_SET_MODE param2/param3 (None: not simulated)."""
    if main == PX4_MAIN_OFFBOARD:
        sub = 0
    if main == PX4_MAIN_POSCTL:
        sub = 0
    return PX4_MODES.get((main, sub))


def ardupilot_mode(number: int) -> Mode | None:
    """The ArduPilot Copter mode of a mode number (None: not simulated)."""
    return ARDUPILOT_MODES.get(number)


def hold_mode(personality: Personality) -> Mode:
    """The mode a failsafe or a finished take-off holds in."""
    return PX4_HOLD if personality is Personality.PX4 else ARDUPILOT_MODES[AP_LOITER]


def land_mode(personality: Personality) -> Mode:
    return PX4_LAND if personality is Personality.PX4 else ARDUPILOT_MODES[AP_LAND]


def rtl_mode(personality: Personality) -> Mode:
    return PX4_RTL if personality is Personality.PX4 else ARDUPILOT_MODES[AP_RTL]
