"""The simulated autopilot: commander (arming, modes, failsafes) + PX4-style cascade.

One :meth:`Autopilot.step` per physics step turns the measured state and the client's
setpoints into rotor speed commands. Loop rates (multiples of the physics step):
rate + attitude loop at ``rate_loop_hz`` (default 500 Hz: every 2nd step at 1 kHz),
position loop at ``position_loop_hz`` (default 100 Hz), commander checks every step.

Pipeline, by what is being followed:

- position (auto modes, SET_POSITION_TARGET_LOCAL_NED): position control -> attitude +
  thrust -> attitude control -> rates -> rate control -> torque -> allocation;
- attitude (SET_ATTITUDE_TARGET type_mask 7 ...): attitude control -> ...;
- rates (type_mask 128): rate control -> ...;
- thrust + torque (SET_ACTUATOR_CONTROL_TARGET group 0): allocation;
- rotor speeds (SET_ACTUATOR_CONTROL_TARGET group 1): straight to the rotors.

Collective thrust ``u`` is linear in force, ``T = u T_max`` (T_max every rotor at
``omega_max``): both autopilots invert their thrust curve parameter on the motors (PX4
THR_MDL_FAC in FunctionMotors::updateValues, ArduPilot MOT_THST_EXPO in
AP_Motors_Thrust_Linearization.cpp), which, set right, makes the input linear. Commander
rules (PX4 personality): OFFBOARD needs > 2 Hz of setpoints (the newest younger than 0.5 s
and than COM_OF_LOSS_T); in OFFBOARD a setpoint gap of COM_OF_LOSS_T triggers the failsafe:
Hold for COM_FAIL_ACT_T, then COM_OBL_RC_ACT (0, 1, 2, 4: Land; 3: Return; 5: Hold; 6:
motors off; 7: disarm; with no RC in the simulator the RC fallbacks 0-2 land). Auto-disarm
COM_DISARM_LAND after landing, COM_DISARM_PRFLT without take-off. ArduPilot personality:
setpoints only in GUIDED / GUIDED_NOGPS; GUID_TIMEOUT without an attitude (or velocity)
target levels the vehicle and holds the altitude; LAND disarms 1 s after touch-down,
DISARM_DELAY otherwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mcopter_offboard.config import VehicleConfig

from . import quat
from .allocation import Allocation
from .ardupilot_input import AttitudeTarget, InputShaping
from .attitude_control import AttitudeGains, rate_setpoint
from .firmware import (
    AP_LAND_TRIGGER_S,
    AP_LOW_THROTTLE_FRACTION,
    PX4_LOW_THROTTLE_FRACTION,
    LandDetector,
    angle_boost,
    inverse_thrust_curve,
    spool_fraction,
    thrust_curve,
)
from .modes import (
    AP_GUIDED,
    AP_GUIDED_NOGPS,
    AP_LAND,
    ARDUPILOT_MODES,
    PX4_TAKEOFF,
    Behaviour,
    Mode,
    Personality,
    boot_mode,
    hold_mode,
    land_mode,
    rtl_mode,
)
from .params import ParamStore
from .position_control import NAN, NAN3, PositionController, PositionGains, PositionTarget
from .quat import Quat, Vec
from .rate_control import RateController, RateGains
from .setpoints import ActuatorSetpoint, AttitudeSetpoint, RotorSetpoint, Setpoint

# MAV_RESULT values (kept here so the autopilot does not depend on the MAVLink layer)
ACCEPTED, TEMPORARILY_REJECTED, DENIED, UNSUPPORTED, FAILED = 0, 1, 2, 3, 4
# MAV_SEVERITY values
SEV_CRITICAL, SEV_INFO = 2, 6
# MAV_STATE values
STATE_STANDBY, STATE_ACTIVE, STATE_CRITICAL, STATE_EMERGENCY = 3, 4, 5, 6
# MAV_LANDED_STATE values
LANDED_ON_GROUND, LANDED_IN_AIR, LANDED_TAKEOFF, LANDED_LANDING = 1, 2, 3, 4
#: OFFBOARD entry: the newest setpoint must be younger than this (a > 2 Hz stream) [s].
ENTRY_MAX_AGE_S = 0.5
#: Tolerance when comparing simulated times [s].
TIME_TOL_S = 1e-9
#: GUID_OPTIONS bit 3: SET_ATTITUDE_TARGET thrust is thrust, not a climb rate.
GUID_OPTIONS_THRUST = 8
#: PX4 navigation_mode_t OFFBOARD (event commander_modeswitch_not_avail's argument).
PX4_NAV_MODE_OFFBOARD = 7


@dataclass(frozen=True, slots=True)
class Estimate:
    """The state the autopilot believes (from the sensor model): ENU / FLU, SI."""

    p: Vec
    v: Vec
    q: Quat
    w: Vec


@dataclass(frozen=True, slots=True)
class Result:
    """A command's MAV_RESULT and the STATUSTEXT explaining a refusal ("" none)."""

    code: int
    text: str = ""


@dataclass(frozen=True, slots=True)
class Event:
    """A STATUSTEXT the vehicle announces (severity MAV_SEVERITY_*); ``px4_event`` names
    the PX4 event (:mod:`mcopter_sim.mavlink.events`) that carries it, with its arguments."""

    severity: int
    text: str
    px4_event: str = ""
    args: tuple[int, ...] = ()


class Autopilot:
    """PX4- or ArduPilot-like autopilot of one simulated vehicle."""

    def __init__(
        self,
        vehicle: VehicleConfig,
        personality: Personality,
        params: ParamStore,
        dt_s: float,
        *,
        initial: Estimate,
        rate_loop_hz: float = 500.0,
        position_loop_hz: float = 100.0,
        firmware: bool = False,
    ) -> None:
        self.vehicle = vehicle
        #: the real firmware's behaviours of :mod:`.firmware` (``mcopter-sim --firmware``)
        self.firmware = firmware
        self.land_detector = LandDetector(personality)
        self._gcs_heartbeat_t: float | None = None
        self.personality = personality
        self.params = params
        self.dt_s = float(dt_s)
        self.alloc = Allocation.from_vehicle(vehicle)
        self.n = vehicle.n_rotors
        self.g = vehicle.gravity_m_s2
        self._k_rate = max(1, round(1.0 / (rate_loop_hz * self.dt_s)))
        self._k_pos = max(self._k_rate, round(1.0 / (position_loop_hz * self.dt_s)))
        self._k_pos -= self._k_pos % self._k_rate
        self.rate_ctrl = RateController()
        self.pos_ctrl = PositionController(gravity_m_s2=self.g)
        self.att_gains = AttitudeGains()
        self.input_shaping = InputShaping()
        #: ArduCopter firmware: the attitude target its inputs steer (None: not in use)
        self._ap_target: AttitudeTarget | None = None
        self._param_version = -1
        self._refresh_params()
        self.events: list[Event] = []
        self.est = initial
        self.home: Vec = initial.p
        self.armed = False
        self.armed_t = 0.0
        self.took_off = False
        self.landed = True
        self.crashed = False
        self._landed_since: float | None = 0.0
        self._k = 0
        self.mode: Mode = boot_mode(personality)
        self.failsafe: str | None = None
        self._failsafe_t = 0.0
        # setpoints
        self.setpoint: Setpoint | None = None
        self.setpoint_t = -math.inf
        self._guided_t = -math.inf  # ArduPilot: last angle / velocity target
        # auto-mode targets
        self._hold = PositionTarget()
        self._ground_idle = True
        self._takeoff_z = 0.0
        self._land_xy = (0.0, 0.0)
        self._rtl_landing = False
        # outputs of the last loop (telemetry)
        self.q_sp: Quat = initial.q
        self.rates_sp: Vec = (0.0, 0.0, 0.0)
        self.thrust_sp = 0.0
        self.position_sp: PositionTarget | None = None
        self.omega: list[float] = [0.0] * self.n
        #: firmware: the rotors' force fractions commanded and (after SIM_MOT_TAU) produced
        self._force_cmd: list[float] = [0.0] * self.n
        self._force: list[float] = [0.0] * self.n
        self.saturated = False
        self._att_cmd: tuple[Quat, float, float | None, Vec | None] | None = None

    # -- parameters ------------------------------------------------------------------
    def _p(self, name: str, default: float) -> float:
        return self.params.get(name) if name in self.params else default

    def _refresh_params(self) -> None:
        if self.params.version == self._param_version:
            return
        self._param_version = self.params.version
        p = self._p
        if self.personality is Personality.PX4:
            self.rate_ctrl.gains = RateGains(
                p=(p("MC_ROLLRATE_P", 0.15), p("MC_PITCHRATE_P", 0.15), p("MC_YAWRATE_P", 0.2)),
                i=(p("MC_ROLLRATE_I", 0.2), p("MC_PITCHRATE_I", 0.2), p("MC_YAWRATE_I", 0.1)),
                d=(p("MC_ROLLRATE_D", 0.003), p("MC_PITCHRATE_D", 0.003), p("MC_YAWRATE_D", 0)),
                ff=(p("MC_ROLLRATE_FF", 0), p("MC_PITCHRATE_FF", 0), p("MC_YAWRATE_FF", 0)),
                int_lim=(p("MC_RR_INT_LIM", 0.3), p("MC_PR_INT_LIM", 0.3), p("MC_YR_INT_LIM", 0.3)),
            )
            self.att_gains = AttitudeGains(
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
            )
            self.pos_ctrl.gains = PositionGains(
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
            )
        else:
            self.pos_ctrl.gains = PositionGains(
                z_vel_max_up=p("WPNAV_SPEED_UP", 250.0) / 100.0,
                z_vel_max_dn=p("WPNAV_SPEED_DN", 150.0) / 100.0,
                xy_vel_max=p("WPNAV_SPEED", 1000.0) / 100.0,
            )
            if self.firmware:
                self._refresh_ardupilot_attitude()

    def _refresh_ardupilot_attitude(self) -> None:
        """Firmware: ArduCopter's rate PIDs (ATC_RAT_*, in the cascade's torque units
        through the two normalisations of :mod:`.allocation`, the yaw error low-passed at
        ATC_RAT_YAW_FLTE), its angle P gains (ATC_ANG_*_P, no yaw weighting: its
        thrust-heading split equals the full error for small angles) and input shaping."""
        p = self._p
        unit = self.alloc.ardupilot_torque_per_unit_nm / self.alloc.torque_per_unit_nm

        def rate(term: str, defaults: Vec) -> Vec:
            """ATC_RAT_{RLL,PIT,YAW}_<term> in the cascade's (PX4's) torque units."""
            names = ("ATC_RAT_RLL_", "ATC_RAT_PIT_", "ATC_RAT_YAW_")
            k = [p(n + term, d) for n, d in zip(names, defaults, strict=True)]
            return (k[0] * unit[0], k[1] * unit[1], k[2] * unit[2])

        self.rate_ctrl.gains = RateGains(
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
        )
        self.att_gains = AttitudeGains(
            p=(p("ATC_ANG_RLL_P", 4.5), p("ATC_ANG_PIT_P", 4.5), p("ATC_ANG_YAW_P", 4.5)),
            yaw_weight=1.0,
            rate_max=AttitudeGains().rate_max,
        )
        self.input_shaping = InputShaping(
            accel_max_rad_s2=(
                math.radians(p("ATC_ACC_R_MAX", 1100.0)),
                math.radians(p("ATC_ACC_P_MAX", 1100.0)),
                math.radians(p("ATC_ACC_Y_MAX", 270.0)),
            ),
            input_tc_s=p("ATC_INPUT_TC", 0.15),
            feedforward=bool(p("ATC_RATE_FF_ENAB", 1)),
        )

    @property
    def hover_thrust(self) -> float:
        name = "MPC_THR_HOVER" if self.personality is Personality.PX4 else "MOT_THST_HOVER"
        return self._p(name, 0.5)

    def true_hover_thrust(self) -> float:
        """Normalised thrust that holds the nominal weight (the input is linear in force)."""
        return self.vehicle.mass_kg * self.g / self.vehicle.max_thrust_n

    # -- state queries ---------------------------------------------------------------
    @property
    def behaviour(self) -> Behaviour:
        return self.mode.behaviour

    @property
    def is_px4(self) -> bool:
        return self.personality is Personality.PX4

    def offboard_signal_ok(self, t: float, *, for_entry: bool = False) -> bool:
        """PX4: the newest setpoint is younger than COM_OF_LOSS_T (lost at a gap of exactly
        COM_OF_LOSS_T, as PX4's ``now < timestamp + COM_OF_LOSS_T``); for entering
        OFFBOARD also younger than 0.5 s (a > 2 Hz stream, as PX4's docs require)."""
        limit = self._p("COM_OF_LOSS_T", 1.0)
        if for_entry:
            limit = min(limit, ENTRY_MAX_AGE_S)
        return t - self.setpoint_t < limit - TIME_TOL_S

    @property
    def system_status(self) -> int:
        """HEARTBEAT system_status (MAV_STATE)."""
        if self.crashed:
            return STATE_EMERGENCY
        if self.failsafe is not None:
            return STATE_CRITICAL
        if self.is_px4:
            return STATE_ACTIVE if self.armed else STATE_STANDBY
        return STATE_ACTIVE if self.armed and not self.landed else STATE_STANDBY

    @property
    def landed_state(self) -> int:
        """EXTENDED_SYS_STATE landed_state (MAV_LANDED_STATE)."""
        if self.landed:
            return LANDED_ON_GROUND
        b = self.behaviour
        if b is Behaviour.TAKEOFF:
            return LANDED_TAKEOFF
        if b is Behaviour.LAND or (b is Behaviour.RTL and self._rtl_landing):
            return LANDED_LANDING
        return LANDED_IN_AIR

    def prearm_ok(self) -> bool:
        """Whether an unforced arm would pass the pre-arm checks now (SYS_STATUS bit)."""
        if self.crashed or not self.mode.armable:
            return False
        if self.is_px4 and self.behaviour is Behaviour.EXTERNAL:
            return self.offboard_signal_ok(self.t_last_seen)
        return True

    @property
    def t_last_seen(self) -> float:
        return self._k * self.dt_s

    def _say(self, severity: int, text: str, event: str = "", args: tuple[int, ...] = ()) -> None:
        self.events.append(Event(severity, text, event, args))

    # -- commands --------------------------------------------------------------------
    def _refuse(self, text: str, event: str = "", args: tuple[int, ...] = ()) -> Result:
        code = TEMPORARILY_REJECTED if self.is_px4 else FAILED
        self._say(SEV_CRITICAL, text, event, args)
        return Result(code, text)

    def arm(self, t: float, force: bool = False) -> Result:
        """COMPONENT_ARM_DISARM param1 = 1; ``force`` skips the pre-arm checks."""
        if self.armed:
            return Result(ACCEPTED)
        if not force:
            if self.crashed:
                return self._refuse("Arming denied: vehicle crashed")
            if not self.mode.armable:
                return self._refuse(f"Arming denied: {self.mode.name} not armable")
            if (
                self.is_px4
                and self.behaviour is Behaviour.EXTERNAL
                and not self.offboard_signal_ok(t)
            ):
                # commander's refusal (Commander.cpp arm()); SIH sends only this EVENT
                return self._refuse(
                    "Arming denied: no offboard signal", "commander_arm_denied_resolve_failures"
                )
        self.armed = True
        self.armed_t = t
        self.took_off = not self.landed
        self.home = self.est.p
        self._reset_loops()
        self._enter(self.mode, t)
        self._say(SEV_INFO, "Armed by external command" + (" (forced)" if force else ""))
        return Result(ACCEPTED)

    def disarm(self, force: bool = False, reason: str = "external command") -> Result:
        """COMPONENT_ARM_DISARM param1 = 0; refused in the air unless ``force``."""
        if not self.armed:
            return Result(ACCEPTED)
        if not force and not self.landed:
            return self._refuse(
                "Disarming denied: not landed", "commander_disarm_denied_not_landed"
            )
        self.armed = False
        self._reset_loops()
        self._say(SEV_INFO, f"Disarmed by {reason}")
        return Result(ACCEPTED)

    def set_mode(self, mode: Mode, t: float) -> Result:
        """DO_SET_MODE / SET_MODE to a simulated mode."""
        if (
            self.is_px4
            and mode.behaviour is Behaviour.EXTERNAL
            and not self.offboard_signal_ok(t, for_entry=True)
            and (self.armed or not self.firmware)  # SIH: disarmed, OFFBOARD is ACCEPTED
        ):
            return self._refuse(
                "Switching to OFFBOARD is currently not available",
                "commander_modeswitch_not_avail",
                (0, PX4_NAV_MODE_OFFBOARD),
            )
        self._enter(mode, t)
        return Result(ACCEPTED)

    def takeoff(self, t: float, altitude_m: float, origin_alt_m: float) -> Result:
        """MAV_CMD_NAV_TAKEOFF. PX4: param7 AMSL (NaN: MIS_TAKEOFF_ALT above home), switches
        to AUTO.TAKEOFF; ArduPilot: in GUIDED, param7 above home."""
        if not self.armed:
            return self._refuse("Takeoff denied: disarmed")
        if self.is_px4:
            if math.isfinite(altitude_m):
                z = altitude_m - origin_alt_m
            else:
                z = self.home[2] + self._p("MIS_TAKEOFF_ALT", 2.5)
            if z <= self.est.p[2] - 10.0:
                return self._refuse("Takeoff denied: altitude below the vehicle")
            self._enter(PX4_TAKEOFF, t)
            self._takeoff_z = z
            return Result(ACCEPTED)
        if self.mode is not ARDUPILOT_MODES[AP_GUIDED]:
            return self._refuse("Takeoff denied: not in GUIDED")
        if not self.landed or not math.isfinite(altitude_m) or altitude_m <= 0.0:
            return self._refuse("Takeoff denied")
        p = self.est.p
        self.setpoint = PositionTarget(p=(p[0], p[1], self.home[2] + altitude_m), yaw=NAN)
        self.setpoint_t = t
        return Result(ACCEPTED)

    def land(self, t: float) -> Result:
        self._enter(land_mode(self.personality), t)
        return Result(ACCEPTED)

    def return_to_launch(self, t: float) -> Result:
        self._enter(rtl_mode(self.personality), t)
        return Result(ACCEPTED)

    # -- setpoints -------------------------------------------------------------------
    def accepts_setpoints(self) -> bool:
        """PX4 always listens (the stream is the offboard signal); ArduPilot only in GUIDED."""
        return self.is_px4 or self.behaviour is Behaviour.EXTERNAL

    def submit(self, sp: Setpoint, t: float) -> bool:
        """A decoded setpoint at time ``t``; False if this personality/mode ignores it."""
        if not self.accepts_setpoints():
            return False
        if (not self.is_px4 or self.firmware) and isinstance(sp, ActuatorSetpoint | RotorSetpoint):
            return False  # PX4 >= 1.14 ignores SET_ACTUATOR_CONTROL_TARGET (firmware README)
        if (
            self.firmware
            and self.mode is ARDUPILOT_MODES[AP_GUIDED_NOGPS]
            and not isinstance(sp, AttitudeSetpoint)
        ):
            return False  # mode_guided_nogps.cpp: angle control only
        self.setpoint = sp
        self.setpoint_t = t
        if isinstance(sp, AttitudeSetpoint) or (
            isinstance(sp, PositionTarget) and not _finite3(sp.p)
        ):
            self._guided_t = t
        return True

    def gcs_heartbeat(self, t: float) -> None:
        """A HEARTBEAT of the GCS system (ArduPilot MAV_GCS_SYSID) at time ``t``."""
        self._gcs_heartbeat_t = t

    def guided_reinit(self, t: float) -> None:
        """ArduPilot's ``mode_guided.init(true)`` on an invalid target: hold position."""
        if self.behaviour is Behaviour.EXTERNAL and not self.is_px4:
            p = self.est.p
            self.setpoint = PositionTarget(p=p, yaw=quat.yaw_of(self.est.q))
            self.setpoint_t = t

    # -- mode entry ------------------------------------------------------------------
    def _enter(self, mode: Mode, t: float) -> None:
        self.mode = mode
        self.failsafe = None
        p, yaw = self.est.p, quat.yaw_of(self.est.q)
        b = mode.behaviour
        if b is Behaviour.HOLD:
            self._hold = PositionTarget(p=p, yaw=yaw)
            self._ground_idle = self.landed
        elif b is Behaviour.TAKEOFF:
            self._takeoff_z = self.home[2] + self._p("MIS_TAKEOFF_ALT", 2.5)
            self._hold = PositionTarget(p=p, yaw=yaw)
        elif b is Behaviour.LAND:
            self._land_xy = (p[0], p[1])
            self._hold = PositionTarget(p=p, yaw=yaw)
        elif b is Behaviour.RTL:
            self._rtl_landing = False
            self._hold = PositionTarget(p=(self.home[0], self.home[1], p[2]), yaw=yaw)
        elif b is Behaviour.EXTERNAL and not self.is_px4:
            if mode is ARDUPILOT_MODES[AP_GUIDED_NOGPS]:
                self.setpoint = AttitudeSetpoint(quat.from_yaw(yaw), climb_rate=0.0, thrust=None)
            else:
                self.setpoint = PositionTarget(p=p, yaw=yaw)
            self.setpoint_t = t
            self._guided_t = t

    def _reset_loops(self) -> None:
        self.rate_ctrl.reset()
        self.pos_ctrl.reset()

    # -- the loop --------------------------------------------------------------------
    def step(self, t: float, est: Estimate, landed: bool, crashed: bool) -> list[float]:
        """One physics step at time ``t``: commander checks, loops when due, rotor speeds."""
        self.est = est
        self._k += 1
        self._refresh_params()
        self._track_ground(t, landed, crashed)
        self._commander(t)
        if not self.armed:
            self.omega = [0.0] * self.n
            self._force = [0.0] * self.n
            self.thrust_sp = 0.0
            return self.omega
        sp = self.setpoint
        if self.behaviour is Behaviour.EXTERNAL and isinstance(sp, RotorSetpoint):
            self.omega = list(sp.omega)
            return self.omega
        spool = self._spool(t)
        if spool == 0.0:  # ArduCopter's arming delay: motors shut down
            self._idle()
            self.omega = [0.0] * self.n
            return self.omega
        if self._k % self._k_rate == 0:
            self._control(t)
        if self.firmware and self._p("SIM_MOT_TAU", 0.0) > 0.0:
            self.omega = self._lag_motors(self._p("SIM_MOT_TAU", 0.0))
        if spool < 1.0:
            return [w * math.sqrt(spool) for w in self.omega]
        return self.omega

    def _lag_motors(self, tau_s: float) -> list[float]:
        """Firmware: SIH's motor, a first-order lag of each rotor's force (SIH_T_TAU), not
        of its speed; the rotor speeds that give the lagged forces."""
        a = 1.0 - math.exp(-self.dt_s / tau_s)
        self._force = [f + a * (c - f) for f, c in zip(self._force, self._force_cmd, strict=True)]
        return self.alloc.rotor_speeds(self._force).tolist()

    def _spool(self, t: float) -> float:
        """ArduPilot firmware: the motors' share of their output (arming delay, spool-up)."""
        if not self.firmware or self.is_px4:
            return 1.0
        return spool_fraction(t - self.armed_t, self._p("MOT_SPOOL_TIME", 0.5))

    def _detected_landed(self, t: float, on_ground: bool) -> bool:
        """Firmware: the land detector's verdict (:class:`.firmware.LandDetector`)."""
        hover = self.hover_thrust
        if self.is_px4:
            lo = self._p("MPC_THR_MIN", 0.05)
            low = self.thrust_sp < lo + PX4_LOW_THROTTLE_FRACTION * (hover - lo)
        else:
            low = self.thrust_sp <= AP_LOW_THROTTLE_FRACTION * hover
        self.land_detector.update(
            t,
            on_ground=on_ground,
            low_thrust=low or not self.armed,
            v_enu=self.est.v,
            w_flu=self.est.w,
            trigger_s=self._p("LNDMC_TRIG_TIME", 1.0) if self.is_px4 else AP_LAND_TRIGGER_S,
        )
        return self.land_detector.landed

    def _track_ground(self, t: float, landed: bool, crashed: bool) -> None:
        if self.firmware:
            landed = self._detected_landed(t, landed)
        if crashed and not self.crashed:
            self.crashed = True
            self._say(SEV_CRITICAL, "Crash detected: motors stopped")
            if self.armed:
                self.armed = False
                self._reset_loops()
        if landed and not self.landed:
            self._landed_since = t
            if self.armed:
                self._say(SEV_INFO, "Landing detected")
        elif not landed and self.landed:
            self._landed_since = None
            if self.armed and not self.took_off:
                self._say(SEV_INFO, "Takeoff detected")
            self.took_off = self.took_off or self.armed
        self.landed = landed

    def _commander(self, t: float) -> None:
        p = self._p
        if self.is_px4:
            lost = self.behaviour is Behaviour.EXTERNAL and not self.offboard_signal_ok(t)
            if lost and (self.armed or not self.firmware):  # SIH: no failsafe disarmed
                self._enter(hold_mode(self.personality), t)
                self.failsafe = "offboard"
                self._failsafe_t = t
                self._say(SEV_CRITICAL, "Failsafe activated: no offboard signal, holding")
            if self.failsafe == "offboard" and t - self._failsafe_t >= p("COM_FAIL_ACT_T", 5.0):
                self._offboard_loss_action(t, int(p("COM_OBL_RC_ACT", 0)))
        if self.behaviour is Behaviour.TAKEOFF and abs(self.est.p[2] - self._takeoff_z) < 0.2:
            self._enter(hold_mode(self.personality), t)
            self._hold = PositionTarget(p=(*self._hold.p[:2], self._takeoff_z), yaw=self._hold.yaw)
            self._say(SEV_INFO, "Takeoff complete")
        if self.behaviour is Behaviour.RTL and not self._rtl_landing:
            dx, dy = self.est.p[0] - self.home[0], self.est.p[1] - self.home[1]
            if math.hypot(dx, dy) < 0.5:
                self._rtl_landing = True
                self._land_xy = (self.home[0], self.home[1])
        if self.firmware and not self.is_px4:
            self._gcs_failsafe(t)
        if self.armed:
            self._auto_disarm(t)

    def _gcs_failsafe(self, t: float) -> None:
        """ArduCopter events.cpp failsafe_gcs_check: FS_GCS_ENABLE, FS_GCS_TIMEOUT."""
        action = int(self._p("FS_GCS_ENABLE", 0))
        last = self._gcs_heartbeat_t
        if not action or not self.armed or last is None or self.failsafe == "gcs":
            return
        if t - last < self._p("FS_GCS_TIMEOUT", 5.0):
            return
        self._say(SEV_CRITICAL, "GCS Failsafe")
        if self.landed:
            self.disarm(force=True, reason="GCS failsafe")
        elif action == 1:
            self._enter(rtl_mode(self.personality), t)
        else:
            self._enter(land_mode(self.personality), t)
        self.failsafe = "gcs"

    def _offboard_loss_action(self, t: float, action: int) -> None:
        if action == 3:
            self._enter(rtl_mode(self.personality), t)
            self._say(SEV_CRITICAL, "Failsafe: returning")
        elif action == 5:
            self.failsafe = "offboard-hold"
            self._say(SEV_CRITICAL, "Failsafe: holding")
            return
        elif action == 6:
            self.disarm(force=True, reason="failsafe (terminate)")
        elif action == 7:
            self.disarm(force=True, reason="failsafe")
        else:
            self._enter(land_mode(self.personality), t)
            self._say(SEV_CRITICAL, "Failsafe: landing")
        self.failsafe = "offboard-action"

    def _auto_disarm(self, t: float) -> None:
        if self._landed_since is None:
            return
        on_ground = t - max(self._landed_since, self.armed_t)
        if self.is_px4:
            if not self.took_off:
                limit = self._p("COM_DISARM_PRFLT", 10.0)
                if limit > 0 and t - self.armed_t >= limit:
                    self.disarm(reason="auto-disarm (no takeoff)")
            else:
                limit = self._p("COM_DISARM_LAND", 2.0)
                if limit >= 0 and on_ground >= limit:
                    self.disarm(reason="landing")
            return
        if self.mode is ARDUPILOT_MODES[AP_LAND] and self.took_off and on_ground >= 1.0:
            self.disarm(reason="landing")
            return
        limit = self._p("DISARM_DELAY", 10)
        if limit > 0 and on_ground >= limit:
            self.disarm(reason="auto-disarm")

    def _control(self, t: float) -> None:
        """Rate tick: build the attitude command for the behaviour, run the cascade."""
        dt = self.dt_s * self._k_rate
        b = self.behaviour
        sp = self.setpoint
        landing = b is Behaviour.LAND or (b is Behaviour.RTL and self._rtl_landing)
        if (
            b is Behaviour.IDLE
            or (b is Behaviour.HOLD and self._ground_idle)
            or (landing and self.landed)
        ):
            self._idle()
            return
        if b is Behaviour.EXTERNAL and sp is not None:
            if isinstance(sp, ActuatorSetpoint):
                self._allocate(sp.torque, sp.thrust)
                self.position_sp = None
                return
            if isinstance(sp, AttitudeSetpoint):
                sp = self._guided_timeout(sp, t)
                if isinstance(sp, AttitudeSetpoint):
                    self._follow_attitude(sp, dt)
                    return
        target = self._position_target(sp, t)
        if self._k % self._k_pos == 0 or self._att_cmd is None:
            cmd = self.pos_ctrl.update(
                target,
                self.est.p,
                self.est.v,
                quat.yaw_of(self.est.q),
                self.dt_s * self._k_pos,
                self.hover_thrust,
                self.landed,
            )
            self._att_cmd = (cmd.q_sp, cmd.thrust, cmd.yaw_rate_ff, None)
            self.position_sp = PositionTarget(
                p=target.p, v=self.pos_ctrl.vel_sp, a=target.a, yaw=target.yaw
            )
        q_sp, thrust, yaw_ff, _ = self._att_cmd
        self._attitude(q_sp, thrust, yaw_ff, None, dt)

    def _position_target(self, sp: Setpoint | None, t: float) -> PositionTarget:
        b = self.behaviour
        h = self._hold
        if b is Behaviour.EXTERNAL and isinstance(sp, PositionTarget):
            if not self.is_px4 and not _finite3(sp.p) and t - self._guided_t > self._timeout():
                return PositionTarget(v=(0.0, 0.0, 0.0), yaw=sp.yaw)
            return sp
        if b is Behaviour.TAKEOFF:
            up = self._p("MPC_TKO_SPEED", 1.5)
            vz = min(max(self.pos_ctrl.gains.z_p * (self._takeoff_z - self.est.p[2]), -up), up)
            return PositionTarget(p=(h.p[0], h.p[1], NAN), v=(NAN, NAN, vz), yaw=h.yaw)
        if b is Behaviour.LAND or (b is Behaviour.RTL and self._rtl_landing):
            speed = (
                self._p("MPC_LAND_SPEED", 0.7)
                if self.is_px4
                else self._p("LAND_SPEED", 50.0) / 100.0
            )
            x, y = self._land_xy
            return PositionTarget(p=(x, y, NAN), v=(NAN, NAN, -speed), yaw=h.yaw)
        if b is Behaviour.RTL:
            cruise = (
                self._p("MPC_XY_CRUISE", 5.0)
                if self.is_px4
                else self._p("WPNAV_SPEED", 1000.0) / 100.0
            )
            dx, dy = h.p[0] - self.est.p[0], h.p[1] - self.est.p[1]
            d = math.hypot(dx, dy)
            k = min(1.0, cruise / (self.pos_ctrl.gains.xy_p * d)) if d > 0 else 1.0
            p = (self.est.p[0] + k * dx, self.est.p[1] + k * dy, h.p[2])
            return PositionTarget(p=p, yaw=h.yaw)
        return h

    def _timeout(self) -> float:
        return self._p("GUID_TIMEOUT", 3.0)

    def _guided_timeout(self, sp: AttitudeSetpoint, t: float) -> AttitudeSetpoint:
        """ArduPilot: no angle target for GUID_TIMEOUT -> level, current yaw, climb 0."""
        if self.is_px4 or t - self._guided_t <= self._timeout():
            return sp
        yaw = quat.yaw_of(self.q_sp)
        return AttitudeSetpoint(quat.from_yaw(yaw), thrust=None, climb_rate=0.0)

    def _follow_attitude(self, sp: AttitudeSetpoint, dt: float) -> None:
        """Attitude or rate target with thrust or (ArduPilot) a climb rate."""
        self.position_sp = None
        if sp.climb_rate is not None:
            if self.landed and sp.climb_rate <= 0.0:
                self._idle()
                return
            target = PositionTarget(v=(NAN, NAN, sp.climb_rate))
            cmd = self.pos_ctrl.update(
                target, self.est.p, self.est.v, 0.0, dt, self.hover_thrust, self.landed
            )
            cos_tilt = max(quat.dcm_z(self.est.q)[2], 0.5)
            thrust = min(cmd.thrust_vector[2] / cos_tilt, 1.0)
        else:
            thrust = sp.thrust if sp.thrust is not None else 0.0
            if self.firmware and not self.is_px4 and self._p("ATC_ANGLE_BOOST", 0):
                thrust = angle_boost(thrust, quat.dcm_z(self.est.q)[2])
        if self.firmware and not self.is_px4:
            self._rates(self._ardupilot_input(sp, dt), thrust, dt)
            return
        if sp.q is None:
            self.q_sp = self.est.q
            self._rates(sp.rates or (0.0, 0.0, 0.0), thrust, dt)
            return
        self._attitude(sp.q, thrust, sp.yaw_rate_ff, sp.rates, dt)

    def _ardupilot_input(self, sp: AttitudeSetpoint, dt: float) -> Vec:
        """Firmware: the rate loop's setpoint from ArduCopter's attitude target, which a
        quaternion or a body-rate input steers (:mod:`.ardupilot_input`), relaxed to the
        attitude while landed."""
        if self._ap_target is None or self.landed:
            self._ap_target = AttitudeTarget.relaxed(self.est.q)
        w = sp.rates or (0.0, 0.0, 0.0)
        args = (self.est.q, self.att_gains, self.input_shaping, dt)
        if sp.q is None:
            self._ap_target, w_sp = self._ap_target.rate_input(w, *args)
        else:
            self._ap_target, w_sp = self._ap_target.quaternion_input(sp.q, w, *args)
        self.q_sp = self._ap_target.q_target_enu_flu
        return w_sp

    def _attitude(
        self, q_sp: Quat, thrust: float, yaw_ff: float | None, rates_ff: Vec | None, dt: float
    ) -> None:
        self.q_sp = q_sp
        w_sp = rate_setpoint(self.est.q, q_sp, yaw_ff, self.att_gains)
        if rates_ff is not None:
            w_sp = (w_sp[0] + rates_ff[0], w_sp[1] + rates_ff[1], w_sp[2] + rates_ff[2])
        self._rates(w_sp, thrust, dt)

    def _rates(self, w_sp: Vec, thrust: float, dt: float) -> None:
        self.rates_sp = w_sp
        landed = self.landed and thrust < self.hover_thrust
        torque = self.rate_ctrl.update(w_sp, self.est.w, dt, landed)
        self._allocate(torque, thrust)

    def _allocate(self, torque: Vec, thrust: float) -> None:
        u = min(max(thrust, 0.0), 1.0)
        self.thrust_sp = u
        t_rotor, saturated = self.alloc.allocate(torque, u)
        self.saturated = saturated
        if self.firmware:
            t_rotor = [self.motor_force_fraction(x) for x in t_rotor]
            self._force_cmd = list(t_rotor)
        self.omega = self.alloc.rotor_speeds(t_rotor).tolist()

    def motor_force_fraction(self, t_rotor: float) -> float:
        """Firmware: the force fraction a rotor gives for allocated thrust ``t_rotor``: the
        firmware's inversion of its curve (THR_MDL_FAC / MOT_THST_EXPO) through the
        simulated motor's own curve SIM_THR_CURVE (linear when the two agree)."""
        name = "THR_MDL_FAC" if self.is_px4 else "MOT_THST_EXPO"
        command = inverse_thrust_curve(t_rotor, self._p(name, 0.0))
        return thrust_curve(command, self._p("SIM_THR_CURVE", 0.0))

    def _idle(self) -> None:
        """Armed on the ground: motors at idle, loops reset."""
        self._reset_loops()
        self._att_cmd = None
        self._ap_target = None
        self.thrust_sp = 0.0
        self.rates_sp = (0.0, 0.0, 0.0)
        self._force_cmd = [0.0] * self.n
        self.omega = [self.alloc.omega_min_rad_s] * self.n


def _finite3(v: Vec) -> bool:
    return all(math.isfinite(c) for c in v)


__all__ = [
    "ACCEPTED",
    "DENIED",
    "FAILED",
    "GUID_OPTIONS_THRUST",
    "NAN3",
    "TEMPORARILY_REJECTED",
    "UNSUPPORTED",
    "Autopilot",
    "Estimate",
    "Event",
    "Result",
]
