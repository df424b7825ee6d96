"""The simulated vehicle's parameters: names, types, defaults, limits, values.

PX4 personality: the PX4 names of everything the simulator models (offboard failsafe
COM_*, thrust model THR_MDL_FAC, hover thrust MPC_THR_HOVER, the attitude / rate /
position gains MC_* and MPC_*). ArduPilot personality: GUID_OPTIONS, GUID_TIMEOUT,
WPNAV_SPEED_UP/DN, LAND_SPEED, MOT_THST_EXPO, MOT_THST_HOVER, DISARM_DELAY (its inner
loops are the same PX4-modelled ones, with PX4 default gains, not exposed). Both: SIM_*
(read-only facts about the simulated vehicle, and robustness counters SIM_ERR_*).

Values are floats (type ``"f"``, MAV_PARAM_TYPE_REAL32) or ints (``"i"``,
MAV_PARAM_TYPE_INT32); how they are encoded on the wire is the MAVLink layer's business.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class ParamSpec:
    """One parameter. ``getter`` makes it read-only and live (its value is computed)."""

    name: str
    default: float
    kind: str = "f"  # "f" REAL32, "i" INT32
    lo: float = -math.inf
    hi: float = math.inf
    doc: str = ""
    getter: Callable[[], float] | None = None
    readonly: bool = False

    def __post_init__(self) -> None:
        if not 1 <= len(self.name) <= 16:
            raise ValueError(f"parameter name {self.name!r} must have 1..16 characters")
        if self.kind not in ("f", "i"):
            raise ValueError(f"parameter {self.name}: kind must be 'f' or 'i'")


class ParamStore:
    """Ordered parameters with validated writes; ``version`` counts accepted changes."""

    def __init__(self, specs: Iterable[ParamSpec]) -> None:
        self._specs: dict[str, ParamSpec] = {}
        self._values: dict[str, float] = {}
        for spec in specs:
            if spec.name in self._specs:
                raise ValueError(f"duplicate parameter {spec.name}")
            self._specs[spec.name] = spec
            self._values[spec.name] = spec.default
        self._order = list(self._specs)
        self.version = 0

    def __contains__(self, name: str) -> bool:
        return name in self._specs

    def __len__(self) -> int:
        return len(self._order)

    @property
    def names(self) -> list[str]:
        return list(self._order)

    def spec(self, name: str) -> ParamSpec:
        return self._specs[name]

    def index(self, name: str) -> int:
        return self._order.index(name)

    def name_at(self, index: int) -> str | None:
        return self._order[index] if 0 <= index < len(self._order) else None

    def get(self, name: str) -> float:
        """Current value (an int value for ``"i"`` parameters)."""
        spec = self._specs[name]
        value = spec.getter() if spec.getter is not None else self._values[name]
        return int(value) if spec.kind == "i" else float(value)

    def __getitem__(self, name: str) -> float:
        return self.get(name)

    def value(self, name: str, default: float) -> float:
        """:meth:`get`, or ``default`` for a parameter this personality does not have."""
        return self.get(name) if name in self._specs else default

    def set(self, name: str, value: float) -> bool:
        """Write ``value``; False (and no change) if unknown, read-only, non-finite,
        non-integer for an int, or outside [lo, hi]."""
        spec = self._specs.get(name)
        if spec is None or spec.readonly or spec.getter is not None:
            return False
        if not isinstance(value, int | float) or not math.isfinite(value):
            return False
        if spec.kind == "i":
            if value != int(value):
                return False
            value = int(value)
        if not spec.lo <= value <= spec.hi:
            return False
        if self._values[name] != value:
            self._values[name] = float(value) if spec.kind == "f" else value
            self.version += 1
        return True

    def force(self, name: str, value: float) -> None:
        """Set without the read-only check (the simulator's own derived values)."""
        self._values[name] = value
        self.version += 1


def _f(name: str, default: float, lo: float, hi: float, doc: str) -> ParamSpec:
    return ParamSpec(name, float(default), "f", lo, hi, doc)


def _i(name: str, default: int, lo: int, hi: int, doc: str) -> ParamSpec:
    return ParamSpec(name, default, "i", lo, hi, doc)


def px4_specs(hover_thrust: float) -> list[ParamSpec]:
    """PX4 parameters the simulator models, with PX4's defaults."""
    return [
        _f("COM_OF_LOSS_T", 1.0, 0.0, 60.0, "offboard loss timeout [s]"),
        _i("COM_OBL_RC_ACT", 0, 0, 7, "offboard loss action (0-2,4 land, 3 RTL, 5 hold, ...)"),
        _f("COM_FAIL_ACT_T", 5.0, 0.0, 25.0, "failsafe action delay, held in Hold [s]"),
        _f("COM_DISARM_LAND", 2.0, -1.0, 20.0, "auto-disarm after landing [s] (<0 off)"),
        _f("COM_DISARM_PRFLT", 10.0, -1.0, 20.0, "auto-disarm without take-off [s] (<0 off)"),
        _f("THR_MDL_FAC", 0.0, 0.0, 1.0, "motor curve f (PX4 inverts it: the input stays linear)"),
        _f("MPC_THR_HOVER", hover_thrust, 0.05, 0.95, "normalised hover thrust"),
        _f("MPC_THR_MIN", 0.05, 0.0, 0.5, "min collective thrust in position control"),
        _f("MPC_THR_MAX", 1.0, 0.5, 1.0, "max collective thrust in position control"),
        _f("MPC_XY_P", 0.95, 0.0, 2.0, "horizontal position P [1/s]"),
        _f("MPC_Z_P", 1.0, 0.0, 2.0, "vertical position P [1/s]"),
        _f("MPC_XY_VEL_P_ACC", 1.8, 1.2, 5.0, "horizontal velocity P [1/s]"),
        _f("MPC_XY_VEL_I_ACC", 0.4, 0.0, 60.0, "horizontal velocity I [1/s^2]"),
        _f("MPC_XY_VEL_D_ACC", 0.2, 0.1, 2.0, "horizontal velocity D"),
        _f("MPC_Z_VEL_P_ACC", 4.0, 2.0, 15.0, "vertical velocity P [1/s]"),
        _f("MPC_Z_VEL_I_ACC", 2.0, 0.2, 3.0, "vertical velocity I [1/s^2]"),
        _f("MPC_Z_VEL_D_ACC", 0.0, 0.0, 2.0, "vertical velocity D"),
        _f("MPC_XY_VEL_MAX", 12.0, 0.0, 20.0, "max horizontal speed [m/s]"),
        _f("MPC_XY_CRUISE", 5.0, 3.0, 20.0, "horizontal speed of RTL [m/s]"),
        _f("MPC_Z_VEL_MAX_UP", 3.0, 0.5, 8.0, "max climb rate [m/s]"),
        _f("MPC_Z_VEL_MAX_DN", 1.5, 0.5, 4.0, "max descent rate [m/s]"),
        _f("MPC_TILTMAX_AIR", 45.0, 20.0, 89.0, "max tilt in position control [deg]"),
        _f("MPC_LAND_SPEED", 0.7, 0.6, 5.0, "landing descent rate [m/s]"),
        _f("MPC_TKO_SPEED", 1.5, 1.0, 5.0, "take-off climb rate [m/s]"),
        _f("MIS_TAKEOFF_ALT", 2.5, 0.0, 100.0, "take-off altitude above home [m]"),
        _f("MC_ROLL_P", 6.5, 0.0, 12.0, "roll attitude P [1/s]"),
        _f("MC_PITCH_P", 6.5, 0.0, 12.0, "pitch attitude P [1/s]"),
        _f("MC_YAW_P", 2.8, 0.0, 5.0, "yaw attitude P [1/s]"),
        _f("MC_YAW_WEIGHT", 0.4, 0.0, 1.0, "yaw weight of the attitude error"),
        _f("MC_ROLLRATE_MAX", 220.0, 0.0, 1800.0, "max roll rate [deg/s]"),
        _f("MC_PITCHRATE_MAX", 220.0, 0.0, 1800.0, "max pitch rate [deg/s]"),
        _f("MC_YAWRATE_MAX", 200.0, 0.0, 1800.0, "max yaw rate [deg/s]"),
        _f("MC_ROLLRATE_P", 0.15, 0.01, 0.5, "roll rate P"),
        _f("MC_ROLLRATE_I", 0.2, 0.0, 1.0, "roll rate I"),
        _f("MC_ROLLRATE_D", 0.003, 0.0, 0.01, "roll rate D"),
        _f("MC_ROLLRATE_FF", 0.0, 0.0, 1.0, "roll rate feedforward"),
        _f("MC_PITCHRATE_P", 0.15, 0.01, 0.6, "pitch rate P"),
        _f("MC_PITCHRATE_I", 0.2, 0.0, 1.0, "pitch rate I"),
        _f("MC_PITCHRATE_D", 0.003, 0.0, 0.01, "pitch rate D"),
        _f("MC_PITCHRATE_FF", 0.0, 0.0, 1.0, "pitch rate feedforward"),
        _f("MC_YAWRATE_P", 0.2, 0.0, 0.6, "yaw rate P"),
        _f("MC_YAWRATE_I", 0.1, 0.0, 1.0, "yaw rate I"),
        _f("MC_YAWRATE_D", 0.0, 0.0, 1.0, "yaw rate D"),
        _f("MC_YAWRATE_FF", 0.0, 0.0, 1.0, "yaw rate feedforward"),
        _f("MC_RR_INT_LIM", 0.3, 0.0, 1.0, "roll rate integrator limit"),
        _f("MC_PR_INT_LIM", 0.3, 0.0, 1.0, "pitch rate integrator limit"),
        _f("MC_YR_INT_LIM", 0.3, 0.0, 1.0, "yaw rate integrator limit"),
        _i("MAV_SYS_ID", 1, 1, 1, "MAVLink system id (fixed)"),
    ]


def ardupilot_specs(hover_thrust: float) -> list[ParamSpec]:
    """ArduPilot Copter parameters the simulator models, with ArduPilot's defaults."""
    return [
        _i("GUID_OPTIONS", 0, 0, 0xFFFF, "bit 3 (8): SET_ATTITUDE_TARGET thrust is thrust"),
        _f("GUID_TIMEOUT", 3.0, 0.1, 5.0, "guided setpoint timeout [s]"),
        _f("WPNAV_SPEED_UP", 250.0, 10.0, 1000.0, "climb rate of thrust = 1 [cm/s]"),
        _f("WPNAV_SPEED_DN", 150.0, 10.0, 500.0, "descent rate of thrust = 0 [cm/s]"),
        _f("WPNAV_SPEED", 1000.0, 20.0, 2000.0, "horizontal speed of RTL [cm/s]"),
        _f("LAND_SPEED", 50.0, 30.0, 200.0, "landing descent rate [cm/s]"),
        _f("PILOT_TKOFF_ALT", 0.0, 0.0, 1000.0, "take-off altitude of STABILIZE [cm]"),
        _f("MOT_THST_EXPO", 0.65, -1.0, 1.0, "motor curve f (ArduPilot inverts it: input linear)"),
        _f("MOT_THST_HOVER", hover_thrust, 0.125, 0.6875, "normalised hover thrust"),
        _i("DISARM_DELAY", 10, 0, 127, "auto-disarm after landing [s] (0 off)"),
        _i("SYSID_THISMAV", 1, 1, 1, "MAVLink system id (fixed)"),
    ]


def firmware_specs(px4: bool) -> list[ParamSpec]:
    """The parameters of ``mcopter-sim --firmware`` (:mod:`.firmware`), with the firmware's
    defaults; SIM_THR_CURVE is the simulated motor's own thrust curve (SIH: linear;
    ArduCopter SITL: propExpo 0.65)."""
    curve = _f("SIM_THR_CURVE", 0.0 if px4 else 0.65, -1.0, 1.0, "motor curve (force of u)")
    lag = _f("SIM_MOT_TAU", 0.0, 0.0, 1.0, "motor force lag (SIH_T_TAU) [s], 0: none")
    if px4:
        return [
            curve,
            lag,
            _f("LNDMC_TRIG_TIME", 1.0, 0.1, 10.0, "land detector trigger time [s]"),
        ]
    return [
        curve,
        lag,
        _i("ATC_ANGLE_BOOST", 1, 0, 1, "GUIDED_NOGPS thrust divided by cos(tilt)"),
        _f("ATC_RAT_RLL_P", 0.135, 0.0, 2.0, "roll rate P"),
        _f("ATC_RAT_RLL_I", 0.135, 0.0, 2.0, "roll rate I"),
        _f("ATC_RAT_RLL_D", 0.0036, 0.0, 0.05, "roll rate D"),
        _f("ATC_RAT_RLL_FF", 0.0, 0.0, 0.5, "roll rate feedforward"),
        _f("ATC_RAT_RLL_IMAX", 0.5, 0.0, 1.0, "roll rate integrator limit"),
        _f("ATC_RAT_RLL_FLTE", 0.0, 0.0, 100.0, "roll rate error filter [Hz] (0 off)"),
        _f("ATC_RAT_PIT_P", 0.135, 0.0, 2.0, "pitch rate P"),
        _f("ATC_RAT_PIT_I", 0.135, 0.0, 2.0, "pitch rate I"),
        _f("ATC_RAT_PIT_D", 0.0036, 0.0, 0.05, "pitch rate D"),
        _f("ATC_RAT_PIT_FF", 0.0, 0.0, 0.5, "pitch rate feedforward"),
        _f("ATC_RAT_PIT_IMAX", 0.5, 0.0, 1.0, "pitch rate integrator limit"),
        _f("ATC_RAT_PIT_FLTE", 0.0, 0.0, 100.0, "pitch rate error filter [Hz] (0 off)"),
        _f("ATC_RAT_YAW_P", 0.18, 0.0, 2.0, "yaw rate P"),
        _f("ATC_RAT_YAW_I", 0.018, 0.0, 2.0, "yaw rate I"),
        _f("ATC_RAT_YAW_D", 0.0, 0.0, 0.05, "yaw rate D"),
        _f("ATC_RAT_YAW_FF", 0.0, 0.0, 0.5, "yaw rate feedforward"),
        _f("ATC_RAT_YAW_IMAX", 0.5, 0.0, 1.0, "yaw rate integrator limit"),
        _f("ATC_RAT_YAW_FLTE", 2.5, 0.0, 100.0, "yaw rate error filter [Hz] (0 off)"),
        _f("ATC_RAT_RLL_FLTD", 20.0, 0.0, 100.0, "rate derivative filter [Hz]"),
        _f("ATC_ANG_RLL_P", 4.5, 3.0, 12.0, "roll angle P [1/s]"),
        _f("ATC_ANG_PIT_P", 4.5, 3.0, 12.0, "pitch angle P [1/s]"),
        _f("ATC_ANG_YAW_P", 4.5, 3.0, 12.0, "yaw angle P [1/s]"),
        _f("ATC_ACC_R_MAX", 1100.0, 0.0, 3000.0, "roll acceleration limit [deg/s^2] (0 off)"),
        _f("ATC_ACC_P_MAX", 1100.0, 0.0, 3000.0, "pitch acceleration limit [deg/s^2] (0 off)"),
        _f("ATC_ACC_Y_MAX", 270.0, 0.0, 1800.0, "yaw acceleration limit [deg/s^2] (0 off)"),
        _f("ATC_INPUT_TC", 0.15, 0.0, 1.0, "attitude input time constant [s]"),
        _i("ATC_RATE_FF_ENAB", 1, 0, 1, "inputs shaped, fed forward, integrated"),
        _f("MOT_SPOOL_TIME", 0.5, 0.05, 2.0, "spool-up time after the arming delay [s]"),
        _i("FS_GCS_ENABLE", 0, 0, 7, "GCS failsafe action (0 off, 1 RTL, 5 LAND, ...)"),
        _f("FS_GCS_TIMEOUT", 5.0, 2.0, 120.0, "GCS failsafe timeout [s]"),
        _i("MAV_GCS_SYSID", 255, 1, 255, "system id of the GCS"),
    ]
