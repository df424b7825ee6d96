"""Set-up, before any setpoint is streamed: find the vehicle, check it, ask for telemetry.

Steps (each wait bounded in time, blocking is fine here): HEARTBEAT of a vehicle (the
``target_system`` if given) -> identify PX4 / ArduPilot -> PX4 without ``--px4-events``:
its event metadata from the vehicle (:mod:`..vehicle.metadata`, at most
``metadata.FETCH_TIMEOUT_S``; on failure one line and on) -> checks (output mode possible,
not armed, ArduPilot's GUID_OPTIONS thrust bit, SET_ACTUATOR_CONTROL_TARGET support) ->
thrust input (the hover thrust parameter, ArduPilot's angle boost) -> the autopilot's
attitude P gains (rates output, and attitude output with ``autopilot.attitude_lead``) ->
SET_MESSAGE_INTERVAL (ODOMETRY, else ATTITUDE_QUATERNION +
LOCAL_POSITION_NED, at the loop rate; EXTENDED_SYS_STATE at 10 Hz; HIGHRES_IMU at
``IMU_INTERVAL_US``, the landing's support evidence (:mod:`.support`); unused default
streams off) -> first state sample. A SIGINT / SIGTERM during set-up raises
:class:`SetupInterrupted`; every expected failure is an :class:`~..errors.OffboardError`.
Times are ``time.monotonic()`` [s].
"""

from __future__ import annotations

import signal
import time
from collections.abc import Callable

from ...config import AutopilotInterfaceConfig, VehicleConfig
from ...config.mission import MissionConfig
from .. import errors
from ..errors import LinkError, VehicleRefusedError, no_heartbeat_message
from ..link.mav import mavlink
from ..output.outputs import Output, configured_attitude_output
from ..output.thrust import ThrustModel
from ..vehicle.autopilot import (
    ARDUPILOT,
    GUID_OPTIONS_THRUST_BIT,
    PX4,
    identify,
    is_vehicle_heartbeat,
)
from ..vehicle.exchange import Exchange
from ..vehicle.metadata import LinkPort, MetadataError, fetch_event_catalog
from ..vehicle.view import ACCEPTED, PendingCommand, param_wire, update_view

FIRST_STATE_TIMEOUT_S = 5.0
#: ArduCopter keeps its motors at minimum this long after arming (ARMING_DELAY_SEC) [s]
ARDUCOPTER_ARMING_DELAY_S = 2.0
#: PX4's default onboard-link streams the controller does not read.
UNUSED_STREAMS = tuple(
    getattr(mavlink, f"MAVLINK_MSG_ID_{name}")
    for name in (
        "ATTITUDE", "ATTITUDE_QUATERNION", "GLOBAL_POSITION_INT",
        "LOCAL_POSITION_NED", "GPS_RAW_INT", "VFR_HUD", "ATTITUDE_TARGET",
        "POSITION_TARGET_LOCAL_NED", "SERVO_OUTPUT_RAW",
    )
)  # fmt: skip
#: HIGHRES_IMU interval [us]: 50 Hz, PX4's default on the onboard link (the accelerometer
#: that tells a vehicle resting on the ground from one falling, :mod:`.support`)
IMU_INTERVAL_US = 20000.0
#: AUTOPILOT_VERSION.flight_custom_version of mcopter-sim.
SIMULATOR_CUSTOM_VERSION = b"mcopter"


class SetupInterrupted(errors.OffboardError):
    """SIGINT / SIGTERM before any setpoint was streamed."""

    def __init__(self, signum: int) -> None:
        name = signal.Signals(signum).name
        super().__init__(f"{name} during set-up: nothing was streamed, the vehicle is untouched")
        self.exit_code = errors.EXIT_SIGTERM if signum == signal.SIGTERM else errors.EXIT_SIGINT


class Handshake:
    """The set-up steps over one :class:`~..vehicle.exchange.Exchange`, for one output mode."""

    def __init__(
        self,
        exchange: Exchange,
        vehicle: VehicleConfig,
        interface: AutopilotInterfaceConfig,
        mission: MissionConfig,
        *,
        output_mode: str,
        rate_hz: float,
        target_system: int | None,
        echo: Callable[[str], None],
        interrupts: list[int],
    ) -> None:
        """``interrupts``: the signals received so far (appended by the flight)."""
        self.exchange = exchange
        self.link = exchange.link
        self.view = exchange.view
        self.vehicle = vehicle
        self.interface = interface
        self.mission = mission
        self.cfg = mission.offboard
        self.output_mode = output_mode
        self.rate_hz = rate_hz
        self.target_system = target_system
        self.echo = echo
        self.interrupts = interrupts
        #: streams turned off by :meth:`request_telemetry`, given back by :meth:`restore_streams`
        self._quieted: list[int] = []
        #: parameters changed by :meth:`arm_land_failsafe`: (name, old value, type)
        self._changed: list[tuple[str, float, int]] = []

    # -- the vehicle ----------------------------------------------------------------------------
    def connect(self) -> None:
        """Wait for the HEARTBEAT of a supported vehicle and adopt it as the target."""
        timeout = self.cfg.heartbeat_timeout_s
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self._check_interrupt()
            self.exchange.periodic(time.monotonic())
            self.link.wait(min(0.05, max(0.0, deadline - time.monotonic())))
            for rx, msg in self.link.recv():
                if self._adopt_vehicle(msg, rx):
                    self._fetch_event_metadata()
                    return
            if self.link.closed_by_peer:
                raise LinkError(f"{self.link.spec.url}: connection closed by the peer")
        raise LinkError(
            no_heartbeat_message(self.link.spec.url, timeout, self.link.stats.rejected_signatures)
        )

    def _adopt_vehicle(self, msg: object, rx: float) -> bool:
        if not is_vehicle_heartbeat(msg):
            return False
        wanted = self.target_system
        if wanted is not None and msg.get_srcSystem() != wanted:
            return False
        personality = identify(msg.autopilot)
        if personality is None:
            name = mavlink.enums["MAV_AUTOPILOT"].get(msg.autopilot)
            raise VehicleRefusedError(
                f"vehicle {msg.get_srcSystem()} runs {name.name if name else msg.autopilot}: "
                "only PX4 and ArduPilot are supported"
            )
        self.view.system = msg.get_srcSystem()
        self.view.component = msg.get_srcComponent()
        self.view.personality = personality
        update_view(self.view, msg, rx)
        self.echo(
            f"vehicle {self.view.system}/{self.view.component}: {personality.name}, "
            f"mode {self.view.mode_name}, {'armed' if self.view.armed else 'disarmed'}"
        )
        return True

    def _fetch_event_metadata(self) -> None:
        """PX4 with no event metadata given: fetch it from the vehicle, as QGC does."""
        if self.view.personality is not PX4 or len(self.view.events) > 0:
            return

        def tick() -> None:
            self._check_interrupt()
            self.exchange.periodic(time.monotonic())
            if self.link.closed_by_peer:
                raise LinkError(f"{self.link.spec.url}: connection closed by the peer")

        port = LinkPort(
            self.link, on_message=lambda rx, msg: update_view(self.view, msg, rx), tick=tick
        )
        try:
            got = fetch_event_catalog(port, self.view.system, self.view.component)
        except MetadataError as e:
            self.echo(
                f"PX4 event metadata not available ({e}): refusal reasons will show as event ids"
            )
            return
        self.view.events = got.catalog
        self.echo(f"PX4 event metadata: {len(got.catalog)} events from the vehicle ({got.uri})")

    def check_vehicle(self) -> None:
        """Refuse an output the autopilot cannot take, an armed vehicle, a bad GUID_OPTIONS."""
        p = self.view.personality
        mode = self.output_mode
        if mode not in p.outputs:
            raise VehicleRefusedError(
                f"output {mode!r} is not possible with {p.name} (it takes {', '.join(p.outputs)})"
            )
        if self.view.armed:
            raise VehicleRefusedError(
                "vehicle is already armed: land and disarm it before starting an offboard flight"
            )
        if p is ARDUPILOT:
            self._check_guid_options()
        if mode in ("thrust_torque", "rotors"):
            self._check_actuator_support(mode)

    def _check_guid_options(self) -> None:
        value = self._read_param("GUID_OPTIONS")
        if value is None:
            raise VehicleRefusedError(
                "ArduPilot did not answer the GUID_OPTIONS request: cannot tell whether "
                "SET_ATTITUDE_TARGET thrust is a thrust or a climb rate, refusing to fly"
            )
        options = int(value)
        if not options & GUID_OPTIONS_THRUST_BIT:
            raise VehicleRefusedError(
                f"ArduPilot GUID_OPTIONS = {options} lacks bit 3 (value 8): the "
                "SET_ATTITUDE_TARGET thrust would be read as a climb rate. Set "
                f"GUID_OPTIONS = {options | GUID_OPTIONS_THRUST_BIT} and reboot, then retry"
            )

    def _check_actuator_support(self, mode: str) -> None:
        """SET_ACTUATOR_CONTROL_TARGET: PX4 up to 1.13 (group 0) and mcopter-sim only."""
        self._command_blocking(
            mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION
        )
        self._wait_for(lambda: self.view.version is not None, 2 * self.cfg.command_timeout_s)
        version = self.view.version
        if version is None:
            raise VehicleRefusedError(
                f"output {mode!r}: the vehicle did not send AUTOPILOT_VERSION, cannot tell "
                "whether it still takes SET_ACTUATOR_CONTROL_TARGET"
            )
        sw = int(version.flight_sw_version)
        major, minor = (sw >> 24) & 0xFF, (sw >> 16) & 0xFF
        custom = bytes(int(c) & 0xFF for c in version.flight_custom_version)
        simulator = custom.rstrip(b"\x00") == SIMULATOR_CUSTOM_VERSION
        if mode == "rotors" and not simulator:
            raise VehicleRefusedError("output 'rotors' exists only on mcopter-sim")
        if (major, minor) == (0, 0) and not simulator:
            raise VehicleRefusedError(
                f"output {mode!r}: the vehicle reports version 0.0.0 (a build without a "
                "version tag), so whether it still takes SET_ACTUATOR_CONTROL_TARGET (PX4 "
                "removed it in 1.14) cannot be told; use attitude or rates"
            )
        if (major, minor) >= (1, 14) and not simulator:
            raise VehicleRefusedError(
                f"output {mode!r}: PX4 {major}.{minor} no longer takes "
                "SET_ACTUATOR_CONTROL_TARGET (removed in 1.14); use attitude or rates"
            )

    # -- thrust model and output ----------------------------------------------------------------
    def thrust_model(self) -> ThrustModel:
        """The map from Newtons to the normalised thrust the autopilot takes.

        Both autopilots take a thrust linear in force and linearise their motors themselves
        (PX4: THR_MDL_FAC inverted per motor in FunctionMotors::updateValues, mixer_module;
        ArduPilot: MOT_THST_EXPO inverted in AP_Motors_Thrust_Linearization.cpp), so the
        map is linear, ``u = T / T_max`` with ``T_max = m g / u_hover``: the hover thrust
        configured (``autopilot.hover_thrust``), else the autopilot's MPC_THR_HOVER /
        MOT_THST_HOVER, else the vehicle file's m g / maximum thrust. The online
        hover-thrust estimate corrects it in flight.
        """
        weight_n = self.vehicle.mass_kg * self.vehicle.gravity_m_s2
        hover = self.interface.hover_thrust
        if hover is None:
            name = self.view.personality.hover_thrust_param
            value = self._read_param(name)
            if value is not None and 0.0 < value < 1.0:
                hover = float(value)
            else:
                hover = weight_n / self.vehicle.max_thrust_n
                self.echo(f"{name} not readable: hover thrust {hover:.3f} from the vehicle file")
        return ThrustModel(weight_n / hover)

    def angle_boost(self) -> bool:
        """Whether the autopilot boosts the thrust with tilt (ArduPilot ATC_ANGLE_BOOST)."""
        name = self.view.personality.angle_boost_param
        if name is None:
            return False
        value = self._read_param(name)
        if value is None:
            self.echo(f"{name} not readable: assuming its default (on)")
            return True
        return value != 0.0

    def spool_delay_s(self) -> float:
        """From the arming ACK to thrust [s]: ArduCopter holds its motors at minimum for
        ARMING_DELAY_SEC = 2 s (ArduCopter/config.h, motors.cpp), then spools up over
        MOT_SPOOL_TIME (default 0.5 s); PX4 takes thrust at once."""
        if self.view.personality is not ARDUPILOT:
            return 0.0
        spool = self._read_param("MOT_SPOOL_TIME")
        return ARDUCOPTER_ARMING_DELAY_S + (spool if spool is not None and spool >= 0 else 0.5)

    def make_output(self, thrust_model: ThrustModel) -> Output:
        """The message builder of the output mode, addressed to the adopted vehicle."""
        mode = self.output_mode
        target = (self.view.system, self.view.component)
        s = self.mission.safety
        if mode in ("attitude", "rates"):
            return configured_attitude_output(
                mode,
                self.link.mav,
                target,
                thrust_model,
                interface=self.interface,
                personality=self.view.personality,
                read_param=self._param_or,
                max_tilt_rad=s.max_tilt_rad,
                max_rate_rad_s=s.max_rate_rad_s,
                angle_boost_compensation=self.angle_boost(),
            )
        from ..output.actuators import ActuatorOutput

        return ActuatorOutput(mode, self.link.mav, target, self.vehicle, thrust_model)

    def _param_or(self, name: str, default: float) -> float:
        """A positive parameter of the vehicle, or ``default`` if it is not answered."""
        value = self._read_param(name, attempts=2)
        return value if value is not None and value > 0 else default

    # -- failsafe ------------------------------------------------------------------------------
    def arm_land_failsafe(self) -> None:
        """Set the autopilot's failsafe that lands if this process dies (``--failsafe-land``):
        PX4 COM_OBL_RC_ACT = 4, ArduPilot FS_GCS_ENABLE = 5; given back by
        :meth:`restore_params`. A vehicle that does not confirm it is refused."""
        name, value, kind = self.view.personality.land_failsafe
        old = self._read_param(name)
        if old is None:
            raise VehicleRefusedError(f"--failsafe-land: the vehicle did not answer {name}")
        if old != value:
            if self._set_param(name, value, kind) != value:
                raise VehicleRefusedError(f"--failsafe-land: the vehicle did not set {name}")
            self._changed.append((name, old, kind))
        self.echo(f"failsafe: {name} = {value} (lands if this process stops streaming)")

    def restore_params(self) -> None:
        """Give back what :meth:`arm_land_failsafe` changed (each confirmed or reported)."""
        for name, old, kind in self._changed:
            got = self._set_param(name, old, kind, interruptible=False)
            if got != old:
                self.echo(f"could not restore {name} = {old:g}: set it back by hand")
        self._changed.clear()

    def _set_param(
        self, name: str, value: float, kind: int, *, interruptible: bool = True
    ) -> float | None:
        """PARAM_SET, resent until the vehicle echoes a PARAM_VALUE; the value echoed."""
        self.view.params.pop(name, None)
        wire = param_wire(self.view, value, kind)
        for _ in range(1 + self.cfg.command_retries):
            msg = self.link.mav.param_set_encode(
                self.view.system, self.view.component, name.encode("ascii"), wire, kind
            )
            self.link.send(msg)
            timeout = self.cfg.command_timeout_s
            if self._wait_for(lambda: name in self.view.params, timeout, interruptible):
                return self.view.params[name]
        return None

    # -- telemetry ------------------------------------------------------------------------------
    def request_telemetry(self) -> None:
        """State streams at the loop rate, the landed state at 10 Hz, the IMU at 50 Hz, unused
        streams off."""
        interval_us = 1.0e6 / self.rate_hz
        odo = self._command_blocking(
            mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_ODOMETRY, interval_us
        )
        pair = (
            mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION,
            mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
        )
        if odo.status != ACCEPTED:
            for msg_id in pair:
                self._command_blocking(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, interval_us)
        self._command_blocking(
            mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, 1e5
        )
        self._command_blocking(
            mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
            mavlink.MAVLINK_MSG_ID_HIGHRES_IMU,
            IMU_INTERVAL_US,
        )
        if self.cfg.quiet_streams:
            unused = [m for m in UNUSED_STREAMS if odo.status == ACCEPTED or m not in pair]
            for msg_id in unused:
                pc = self._command_blocking(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, -1)
                if pc.status == ACCEPTED:
                    self._quieted.append(msg_id)

    def restore_streams(self) -> None:
        """Give the link its default streams back (best effort, nothing waited for)."""
        for msg_id in self._quieted:
            msg = self.link.mav.command_long_encode(
                self.view.system, self.view.component, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
                0, msg_id, 0, 0, 0, 0, 0, 0,
            )  # fmt: skip
            self.link.send(msg)
        self._quieted.clear()

    def wait_first_state(self) -> None:
        """Wait up to ``FIRST_STATE_TIMEOUT_S`` for the first state sample, else LinkError."""
        states = self.exchange.states
        if not self._wait_for(lambda: states.latest is not None, FIRST_STATE_TIMEOUT_S):
            raise LinkError(
                f"no state telemetry from the vehicle within {FIRST_STATE_TIMEOUT_S:g} s "
                "(neither ODOMETRY nor ATTITUDE_QUATERNION + LOCAL_POSITION_NED)"
            )

    # -- bounded blocking waits -----------------------------------------------------------------
    def _read_param(self, name: str, attempts: int | None = None) -> float | None:
        self.view.params.pop(name, None)
        for _ in range(attempts or 1 + self.cfg.command_retries):
            msg = self.link.mav.param_request_read_encode(
                self.view.system, self.view.component, name.encode("ascii"), -1
            )
            self.link.send(msg)
            if self._wait_for(lambda: name in self.view.params, self.cfg.command_timeout_s):
                return self.view.params[name]
        return None

    def _command_blocking(self, command: int, *params: float) -> PendingCommand:
        pc = self.exchange.commander.send(command, *params, now_mono_s=time.monotonic())
        limit = self.cfg.command_timeout_s * (self.cfg.command_retries + 2)
        self._wait_for(lambda: pc.done, limit)
        return pc

    def _wait_for(
        self, predicate: Callable[[], bool], timeout_s: float, interruptible: bool = True
    ) -> bool:
        deadline = time.monotonic() + timeout_s
        while True:
            if predicate():
                return True
            now = time.monotonic()
            if now >= deadline:
                return False
            if interruptible:
                self._check_interrupt()
            self.exchange.pump(min(0.02, deadline - now))
            self.exchange.periodic(time.monotonic())
            if self.link.closed_by_peer:
                raise LinkError(f"{self.link.spec.url}: connection closed by the peer")

    def _check_interrupt(self) -> None:
        if self.interrupts:
            raise SetupInterrupted(self.interrupts[0])
