"""Set-up, before any setpoint is streamed: find the vehicle, check it, ask for telemetry.

Steps (each wait bounded in time, blocking is fine here): HEARTBEAT of a vehicle (the
``target_system`` if given) -> identify PX4 / ArduPilot -> checks (output mode possible,
not armed, ArduPilot's GUID_OPTIONS thrust bit, SET_ACTUATOR_CONTROL_TARGET support) ->
thrust model parameter -> the autopilot's attitude P gains (attitude output with
``offboard.attitude_lead``) -> SET_MESSAGE_INTERVAL (ODOMETRY, else ATTITUDE_QUATERNION +
LOCAL_POSITION_NED, at the loop rate; EXTENDED_SYS_STATE at 10 Hz; unused default streams
off) -> first state sample. A SIGINT / SIGTERM during set-up raises
:class:`SetupInterrupted`; every expected failure is an :class:`~.errors.OffboardError`.
Times are ``time.monotonic()`` [s].
"""

from __future__ import annotations

import signal
import time
from collections.abc import Callable

from ..config import VehicleConfig
from ..config.mission import MissionConfig
from . import errors
from .autopilot import ARDUPILOT, GUID_OPTIONS_THRUST_BIT, identify, is_vehicle_heartbeat
from .errors import LinkError, VehicleRefusedError
from .exchange import Exchange
from .mav import mavlink
from .outputs import AttitudeOutput, Output
from .thrust import ThrustModel
from .vehicle import ACCEPTED, PendingCommand, update_view

FIRST_STATE_TIMEOUT_S = 5.0
#: PX4's default onboard-link streams the controller does not read.
UNUSED_STREAMS = tuple(
    getattr(mavlink, f"MAVLINK_MSG_ID_{name}")
    for name in (
        "ATTITUDE", "ATTITUDE_QUATERNION", "HIGHRES_IMU", "GLOBAL_POSITION_INT",
        "LOCAL_POSITION_NED", "GPS_RAW_INT", "VFR_HUD", "ATTITUDE_TARGET",
        "POSITION_TARGET_LOCAL_NED", "SERVO_OUTPUT_RAW",
    )
)  # fmt: skip
#: AUTOPILOT_VERSION.flight_custom_version of mcopter-sim.
SIMULATOR_CUSTOM_VERSION = b"mcopter"


class SetupInterrupted(errors.OffboardError):
    """SIGINT / SIGTERM before any setpoint was streamed."""

    def __init__(self, signum: int) -> None:
        name = signal.Signals(signum).name
        super().__init__(f"{name} during set-up: nothing was streamed, the vehicle is untouched")
        self.exit_code = errors.EXIT_SIGTERM if signum == signal.SIGTERM else errors.EXIT_SIGINT


class Handshake:
    """The set-up steps over one :class:`~.exchange.Exchange`, for one output mode."""

    def __init__(
        self,
        exchange: Exchange,
        vehicle: VehicleConfig,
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
        self.mission = mission
        self.cfg = mission.offboard
        self.output_mode = output_mode
        self.rate_hz = rate_hz
        self.target_system = target_system
        self.echo = echo
        self.interrupts = interrupts
        #: streams turned off by :meth:`request_telemetry`, given back by :meth:`restore_streams`
        self._quieted: list[int] = []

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
                    return
            if self.link.closed_by_peer:
                raise LinkError(f"{self.link.spec.url}: connection closed by the peer")
        raise LinkError(
            f"no HEARTBEAT from a vehicle on {self.link.spec.url} within {timeout:g} s "
            "(is it running? udpin listens for a vehicle that sends, udpout sends first)"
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
        if (major, minor) >= (1, 14) and not simulator:
            raise VehicleRefusedError(
                f"output {mode!r}: PX4 {major}.{minor} no longer takes "
                "SET_ACTUATOR_CONTROL_TARGET (removed in 1.14); use attitude or rates"
            )

    # -- thrust model and output ----------------------------------------------------------------
    def thrust_factor(self) -> float:
        """The thrust model factor: configured, else the autopilot's parameter, else default."""
        if self.cfg.thrust_model_factor is not None:
            return float(self.cfg.thrust_model_factor)
        name = self.view.personality.thrust_model_param
        value = self._read_param(name)
        if value is None or not 0.0 <= value <= 1.0:
            fallback = self.cfg.default_thrust_model_factor
            self.echo(f"{name} not readable: thrust model factor {fallback:g} assumed")
            return fallback
        return float(value)

    def make_output(self, thrust_model: ThrustModel) -> Output:
        """The message builder of the output mode, addressed to the adopted vehicle."""
        mode = self.output_mode
        target = (self.view.system, self.view.component)
        s = self.mission.safety
        if mode in ("attitude", "rates"):
            lead = (
                self._autopilot_attitude_p()
                if mode == "attitude" and self.cfg.attitude_lead
                else None
            )
            return AttitudeOutput(
                mode,
                self.link.mav,
                target,
                thrust_model,
                max_tilt_rad=s.max_tilt_rad,
                max_rate_rad_s=s.max_rate_rad_s,
                attitude_gain=self.cfg.attitude_gain,
                autopilot_p=lead,
            )
        from .actuators import ActuatorOutput

        return ActuatorOutput(mode, self.link.mav, target, self.vehicle, thrust_model)

    def _autopilot_attitude_p(self) -> tuple[float, float, float]:
        """The autopilot's attitude P gains (its defaults if a parameter is not answered)."""
        p = self.view.personality
        gains = []
        for name, default in zip(p.attitude_p_params, p.attitude_p_defaults, strict=True):
            value = self._read_param(name, attempts=2)
            gains.append(value if value is not None and value > 0 else default)
        return tuple(gains)

    # -- telemetry ------------------------------------------------------------------------------
    def request_telemetry(self) -> None:
        """State streams at the loop rate, the landed state at 10 Hz, unused streams off."""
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

    def _wait_for(self, predicate: Callable[[], bool], timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while True:
            if predicate():
                return True
            now = time.monotonic()
            if now >= deadline:
                return False
            self._check_interrupt()
            self.exchange.pump(min(0.02, deadline - now))
            self.exchange.periodic(time.monotonic())
            if self.link.closed_by_peer:
                raise LinkError(f"{self.link.spec.url}: connection closed by the peer")

    def _check_interrupt(self) -> None:
        if self.interrupts:
            raise SetupInterrupted(self.interrupts[0])
