"""The simulated autopilot's commander: arming, modes, what the cascade follows, failsafes.

The commander owns the vehicle's phase: armed or not, the mode (:mod:`.modes`) and its
behaviour, the client's newest setpoint, the take-off / land / return targets, the
failsafe, the ground state (the land detector with ``firmware``). :meth:`SimCommander.update`
runs its checks once per physics step; :meth:`SimCommander.target` says what the control
cascade (:mod:`.cascade`) follows. Commands answer a :class:`Result` (MAV_RESULT and the
refusal's STATUSTEXT); announcements queue as :class:`Announcement`.

Rules (PX4 personality): OFFBOARD needs > 2 Hz of setpoints (the newest younger than 0.5 s
and than COM_OF_LOSS_T); in OFFBOARD a setpoint gap of COM_OF_LOSS_T triggers the failsafe:
Hold for COM_FAIL_ACT_T, then COM_OBL_RC_ACT (0, 1, 2, 4: Land; 3: Return; 5: Hold; 6:
motors off; 7: disarm; with no RC in the simulator the RC fallbacks 0-2 land). Auto-disarm
COM_DISARM_LAND after landing, COM_DISARM_PRFLT without take-off. ArduPilot personality:
setpoints only in GUIDED / GUIDED_NOGPS; GUID_TIMEOUT without an attitude (or velocity)
target levels the vehicle and holds the altitude; LAND disarms 1 s after touch-down,
DISARM_DELAY otherwise; with ``firmware`` the GCS failsafe FS_GCS_ENABLE / FS_GCS_TIMEOUT.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from . import quat
from .cascade import IDLE, CascadeTarget, Estimate
from .firmware import (
    AP_LAND_TRIGGER_S,
    AP_LOW_THROTTLE_FRACTION,
    PX4_LOW_THROTTLE_FRACTION,
    LandDetector,
)
from .modes import (
    AP_GUIDED,
    AP_GUIDED_NOGPS,
    AP_LAND,
    ARDUPILOT_MODES,
    PX4_TAKEOFF,
    Behaviour,
    Mode,
    SimPersonality,
    boot_mode,
    hold_mode,
    land_mode,
    rtl_mode,
)
from .params import ParamStore
from .position_control import NAN, PositionGains, PositionTarget
from .quat import Quat, Vec
from .setpoints import ActuatorSetpoint, AttitudeSetpoint, ClientSetpoint, RotorSetpoint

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
class Result:
    """A command's MAV_RESULT and the STATUSTEXT explaining a refusal ("" none)."""

    code: int
    text: str = ""


@dataclass(frozen=True, slots=True)
class Announcement:
    """A STATUSTEXT the vehicle announces (severity MAV_SEVERITY_*); ``px4_event`` names
    the PX4 event (:mod:`mcopter_sim.mavlink.events`) that carries it, with its arguments."""

    severity: int
    text: str
    px4_event: str = ""
    args: tuple[int, ...] = ()


class SimCommander:
    """The phase of one simulated PX4- or ArduPilot-like vehicle."""

    def __init__(
        self,
        personality: SimPersonality,
        params: ParamStore,
        dt_s: float,
        *,
        initial: Estimate,
        reset_loops: Callable[[], None],
        firmware: bool = False,
    ) -> None:
        """``reset_loops``: zeroes the cascade's integrators (on arming, disarming, a crash);
        ``firmware``: the real firmware's behaviours of :mod:`.firmware`."""
        self.personality = personality
        self.params = params
        self.dt_s = float(dt_s)
        self.firmware = firmware
        self._reset_loops = reset_loops
        self.land_detector = LandDetector(personality)
        self._gcs_heartbeat_t: float | None = None
        self.events: list[Announcement] = []
        self.est = initial
        self.home: Vec = initial.p_enu_m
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
        self.setpoint: ClientSetpoint | None = None
        self.setpoint_t = -math.inf
        self._guided_t = -math.inf  # ArduPilot: last angle / velocity target
        # auto-mode targets
        self._hold = PositionTarget()
        self._ground_idle = True
        self._takeoff_z = 0.0
        self._land_xy = (0.0, 0.0)
        self._rtl_landing = False

    def update(
        self, t: float, est: Estimate, landed: bool, crashed: bool, thrust: float, hover: float
    ) -> None:
        """One physics step at ``t``: the ground state (the plant's ``landed`` / ``crashed``,
        or with ``firmware`` the land detector on the cascade's last normalised ``thrust``
        and the ``hover`` thrust), then the mode transitions and failsafes."""
        self.est = est
        self._k += 1
        self._track_ground(t, landed, crashed, thrust, hover)
        self._commander(t)

    # -- what the cascade follows ----------------------------------------------------
    def target(self, t: float, q_enu_flu_sp: Quat, gains: PositionGains) -> CascadeTarget | None:
        """The cascade's target now (None: disarmed). ``q_enu_flu_sp``: the cascade's last
        attitude setpoint (ArduPilot's GUID_TIMEOUT keeps its heading); ``gains``: its
        position gains (take-off climb and return approach are shaped by MPC_Z_P / _XY_P)."""
        if not self.armed:
            return None
        b = self.behaviour
        sp = self.setpoint
        if b is Behaviour.EXTERNAL and isinstance(sp, RotorSetpoint):
            return sp
        landing = b is Behaviour.LAND or (b is Behaviour.RTL and self._rtl_landing)
        if (
            b is Behaviour.IDLE
            or (b is Behaviour.HOLD and self._ground_idle)
            or (landing and self.landed)
        ):
            return IDLE
        if b is Behaviour.EXTERNAL and isinstance(sp, ActuatorSetpoint):
            return sp
        if b is Behaviour.EXTERNAL and isinstance(sp, AttitudeSetpoint):
            return self._guided_timeout(sp, t, q_enu_flu_sp)
        return self._position_target(sp, t, gains)

    def _position_target(
        self, sp: ClientSetpoint | None, t: float, gains: PositionGains
    ) -> PositionTarget:
        b = self.behaviour
        h = self._hold
        p_now = self.est.p_enu_m
        if b is Behaviour.EXTERNAL and isinstance(sp, PositionTarget):
            if (
                not self.is_px4
                and not _finite3(sp.p_enu_m)
                and t - self._guided_t > self._timeout()
            ):
                return PositionTarget(v_enu_m_s=(0.0, 0.0, 0.0), yaw_enu_rad=sp.yaw_enu_rad)
            return sp
        if b is Behaviour.TAKEOFF:
            up = self.params.value("MPC_TKO_SPEED", 1.5)
            vz = min(max(gains.z_p * (self._takeoff_z - p_now[2]), -up), up)
            return PositionTarget(
                p_enu_m=(h.p_enu_m[0], h.p_enu_m[1], NAN),
                v_enu_m_s=(NAN, NAN, vz),
                yaw_enu_rad=h.yaw_enu_rad,
            )
        if b is Behaviour.LAND or (b is Behaviour.RTL and self._rtl_landing):
            speed = (
                self.params.value("MPC_LAND_SPEED", 0.7)
                if self.is_px4
                else self.params.value("LAND_SPEED", 50.0) / 100.0
            )
            x, y = self._land_xy
            return PositionTarget(
                p_enu_m=(x, y, NAN), v_enu_m_s=(NAN, NAN, -speed), yaw_enu_rad=h.yaw_enu_rad
            )
        if b is Behaviour.RTL:
            cruise = (
                self.params.value("MPC_XY_CRUISE", 5.0)
                if self.is_px4
                else self.params.value("WPNAV_SPEED", 1000.0) / 100.0
            )
            dx, dy = h.p_enu_m[0] - p_now[0], h.p_enu_m[1] - p_now[1]
            d = math.hypot(dx, dy)
            k = min(1.0, cruise / (gains.xy_p * d)) if d > 0 else 1.0
            p = (p_now[0] + k * dx, p_now[1] + k * dy, h.p_enu_m[2])
            return PositionTarget(p_enu_m=p, yaw_enu_rad=h.yaw_enu_rad)
        return h

    def _timeout(self) -> float:
        return self.params.value("GUID_TIMEOUT", 3.0)

    def _guided_timeout(self, sp: AttitudeSetpoint, t: float, q_sp: Quat) -> AttitudeSetpoint:
        """ArduPilot: no angle target for GUID_TIMEOUT -> level, current yaw, climb 0."""
        if self.is_px4 or t - self._guided_t <= self._timeout():
            return sp
        yaw = quat.yaw_of(q_sp)
        return AttitudeSetpoint(quat.from_yaw(yaw), thrust_norm=None, climb_rate_m_s=0.0)

    # -- state queries ---------------------------------------------------------------
    @property
    def behaviour(self) -> Behaviour:
        return self.mode.behaviour

    @property
    def is_px4(self) -> bool:
        return self.personality is SimPersonality.PX4

    def offboard_signal_ok(self, t: float, *, for_entry: bool = False) -> bool:
        """PX4: the newest setpoint is younger than COM_OF_LOSS_T (lost at a gap of exactly
        COM_OF_LOSS_T, as PX4's ``now < timestamp + COM_OF_LOSS_T``); for entering
        OFFBOARD also younger than 0.5 s (a > 2 Hz stream, as PX4's docs require)."""
        limit = self.params.value("COM_OF_LOSS_T", 1.0)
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
        """The end of the last physics step seen [s]."""
        return self._k * self.dt_s

    def _say(self, severity: int, text: str, event: str = "", args: tuple[int, ...] = ()) -> None:
        self.events.append(Announcement(severity, text, event, args))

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
        self.home = self.est.p_enu_m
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
                z = self.home[2] + self.params.value("MIS_TAKEOFF_ALT", 2.5)
            if z <= self.est.p_enu_m[2] - 10.0:
                return self._refuse("Takeoff denied: altitude below the vehicle")
            self._enter(PX4_TAKEOFF, t)
            self._takeoff_z = z
            return Result(ACCEPTED)
        if self.mode is not ARDUPILOT_MODES[AP_GUIDED]:
            return self._refuse("Takeoff denied: not in GUIDED")
        if not self.landed or not math.isfinite(altitude_m) or altitude_m <= 0.0:
            return self._refuse("Takeoff denied")
        p = self.est.p_enu_m
        self.setpoint = PositionTarget(
            p_enu_m=(p[0], p[1], self.home[2] + altitude_m), yaw_enu_rad=NAN
        )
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

    def submit(self, sp: ClientSetpoint, t: float) -> bool:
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
            isinstance(sp, PositionTarget) and not _finite3(sp.p_enu_m)
        ):
            self._guided_t = t
        return True

    def gcs_heartbeat(self, t: float) -> None:
        """A HEARTBEAT of the GCS system (ArduPilot MAV_GCS_SYSID) at time ``t``."""
        self._gcs_heartbeat_t = t

    def guided_reinit(self, t: float) -> None:
        """ArduPilot's ``mode_guided.init(true)`` on an invalid target: hold position."""
        if self.behaviour is Behaviour.EXTERNAL and not self.is_px4:
            p = self.est.p_enu_m
            self.setpoint = PositionTarget(p_enu_m=p, yaw_enu_rad=quat.yaw_of(self.est.q_enu_flu))
            self.setpoint_t = t

    # -- mode entry ------------------------------------------------------------------
    def _enter(self, mode: Mode, t: float) -> None:
        self.mode = mode
        self.failsafe = None
        p, yaw = self.est.p_enu_m, quat.yaw_of(self.est.q_enu_flu)
        b = mode.behaviour
        if b is Behaviour.HOLD:
            self._hold = PositionTarget(p_enu_m=p, yaw_enu_rad=yaw)
            self._ground_idle = self.landed
        elif b is Behaviour.TAKEOFF:
            self._takeoff_z = self.home[2] + self.params.value("MIS_TAKEOFF_ALT", 2.5)
            self._hold = PositionTarget(p_enu_m=p, yaw_enu_rad=yaw)
        elif b is Behaviour.LAND:
            self._land_xy = (p[0], p[1])
            self._hold = PositionTarget(p_enu_m=p, yaw_enu_rad=yaw)
        elif b is Behaviour.RTL:
            self._rtl_landing = False
            self._hold = PositionTarget(p_enu_m=(self.home[0], self.home[1], p[2]), yaw_enu_rad=yaw)
        elif b is Behaviour.EXTERNAL and not self.is_px4:
            if mode is ARDUPILOT_MODES[AP_GUIDED_NOGPS]:
                self.setpoint = AttitudeSetpoint(
                    quat.from_yaw(yaw), climb_rate_m_s=0.0, thrust_norm=None
                )
            else:
                self.setpoint = PositionTarget(p_enu_m=p, yaw_enu_rad=yaw)
            self.setpoint_t = t
            self._guided_t = t

    def _detected_landed(self, t: float, on_ground: bool, thrust: float, hover: float) -> bool:
        """Firmware: the land detector's verdict (:class:`.firmware.LandDetector`) with the
        cascade's last normalised thrust ``thrust`` and the hover thrust ``hover``."""
        if self.is_px4:
            lo = self.params.value("MPC_THR_MIN", 0.05)
            low = thrust < lo + PX4_LOW_THROTTLE_FRACTION * (hover - lo)
        else:
            low = thrust <= AP_LOW_THROTTLE_FRACTION * hover
        self.land_detector.update(
            t,
            on_ground=on_ground,
            low_thrust=low or not self.armed,
            v_enu=self.est.v_enu_m_s,
            w_flu=self.est.w_flu_rad_s,
            trigger_s=self.params.value("LNDMC_TRIG_TIME", 1.0)
            if self.is_px4
            else AP_LAND_TRIGGER_S,
        )
        return self.land_detector.landed

    def _track_ground(
        self, t: float, landed: bool, crashed: bool, thrust: float, hover: float
    ) -> None:
        if self.firmware:
            landed = self._detected_landed(t, landed, thrust, hover)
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
        p = self.params.value
        if self.is_px4:
            lost = self.behaviour is Behaviour.EXTERNAL and not self.offboard_signal_ok(t)
            if lost and (self.armed or not self.firmware):  # SIH: no failsafe disarmed
                self._enter(hold_mode(self.personality), t)
                self.failsafe = "offboard"
                self._failsafe_t = t
                self._say(SEV_CRITICAL, "Failsafe activated: no offboard signal, holding")
            if self.failsafe == "offboard" and t - self._failsafe_t >= p("COM_FAIL_ACT_T", 5.0):
                self._offboard_loss_action(t, int(p("COM_OBL_RC_ACT", 0)))
        if self.behaviour is Behaviour.TAKEOFF and abs(self.est.p_enu_m[2] - self._takeoff_z) < 0.2:
            self._enter(hold_mode(self.personality), t)
            self._hold = PositionTarget(
                p_enu_m=(*self._hold.p_enu_m[:2], self._takeoff_z),
                yaw_enu_rad=self._hold.yaw_enu_rad,
            )
            self._say(SEV_INFO, "Takeoff complete")
        if self.behaviour is Behaviour.RTL and not self._rtl_landing:
            dx, dy = self.est.p_enu_m[0] - self.home[0], self.est.p_enu_m[1] - self.home[1]
            if math.hypot(dx, dy) < 0.5:
                self._rtl_landing = True
                self._land_xy = (self.home[0], self.home[1])
        if self.firmware and not self.is_px4:
            self._gcs_failsafe(t)
        if self.armed:
            self._auto_disarm(t)

    def _gcs_failsafe(self, t: float) -> None:
        """ArduCopter events.cpp failsafe_gcs_check: FS_GCS_ENABLE, FS_GCS_TIMEOUT."""
        action = int(self.params.value("FS_GCS_ENABLE", 0))
        last = self._gcs_heartbeat_t
        if not action or not self.armed or last is None or self.failsafe == "gcs":
            return
        if t - last < self.params.value("FS_GCS_TIMEOUT", 5.0):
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
                limit = self.params.value("COM_DISARM_PRFLT", 10.0)
                if limit > 0 and t - self.armed_t >= limit:
                    self.disarm(reason="auto-disarm (no takeoff)")
            else:
                limit = self.params.value("COM_DISARM_LAND", 2.0)
                if limit >= 0 and on_ground >= limit:
                    self.disarm(reason="landing")
            return
        if self.mode is ARDUPILOT_MODES[AP_LAND] and self.took_off and on_ground >= 1.0:
            self.disarm(reason="landing")
            return
        limit = self.params.value("DISARM_DELAY", 10)
        if limit > 0 and on_ground >= limit:
            self.disarm(reason="auto-disarm")


def _finite3(v: Vec) -> bool:
    return all(math.isfinite(c) for c in v)
