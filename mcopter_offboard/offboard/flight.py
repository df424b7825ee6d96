"""The offboard flight: connect, configure, stream setpoints on fresh state, fly the mission.

One thread, one loop, no blocking I/O: ``select`` on the link's socket with a timeout up
to the next deadline is the only wait. A control cycle runs when a fresh state sample
arrives (as PX4's controllers run on new sensor data); if none arrives within
``deadline_factor`` periods of the last cycle, the deadline watchdog runs a cycle anyway
(re-sending the last setpoint while the state is younger than ``max_state_age_s``) and
counts a missed deadline. Clocks: the control law and the mission run on the vehicle's
clock (the state stamps), so a lockstep simulator flies faster than real time with no
extra flag; time-outs, ages and the watchdog run on ``time.monotonic()``.

Sequence: HEARTBEAT -> identify PX4 / ArduPilot -> checks (output mode, GUID_OPTIONS,
already armed) -> thrust model parameter -> SET_MESSAGE_INTERVAL -> first state ->
arming consent -> pre-stream idle setpoints for ``prestream_s`` -> DO_SET_MODE
(OFFBOARD / GUIDED_NOGPS) -> arm -> take-off -> trajectory -> land -> disarm. The safety
reactions are described in docs/offboard.md and in :mod:`~mcopter_offboard.offboard.safety`.
"""

from __future__ import annotations

import dataclasses
import gc
import math
import signal
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..config import VehicleFile
from ..config.mission import MissionConfig
from ..control.interface import Controller, Setpoint, VehicleState
from . import errors
from .autopilot import (
    ARDUPILOT,
    ARDUPILOT_LAND,
    GUID_OPTIONS_THRUST_BIT,
    PX4,
    identify,
    is_vehicle_heartbeat,
)
from .errors import ArmingNotConfirmedError, LinkError, VehicleRefusedError
from .flightlog import FlightRecorder
from .mav import Link, mavlink
from .outputs import AttitudeOutput, Output, SentOutput
from .plan import AIRBORNE, LANDING, Phase, Plan
from .safety import Fault, SafetyMonitor, clamp_into_fence, setpoint_is_finite
from .state import StateAssembler, StateSample, tilt_cos, yaw_of
from .thrust import HoverThrustEstimator, ThrustModel
from .timesync import Timesync
from .vehicle import ACCEPTED, PENDING, Commander, PendingCommand, VehicleView, update_view

GROUND = frozenset({Phase.PRESTREAM, Phase.MODE, Phase.ARM})
STREAMING = GROUND | AIRBORNE | {Phase.DISARM, Phase.BLIND_HOLD}
TERMINAL = frozenset({Phase.DONE, Phase.STOPPED})
FENCE_MARGIN_M = 0.2
INTERRUPT_HOLD_S = 1.0
LIMIT_GRACE_S = 0.5
BLIND_HOLD_S = 0.5
GROUND_STALE_ABORT_S = 3.0
DISARM_TIMEOUT_S = 5.0
FIRST_STATE_TIMEOUT_S = 5.0
HEARTBEAT_PERIOD_S = 1.0
TIMESYNC_PERIOD_S = 0.5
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


def _log(text: str) -> None:
    print(f"mcopter-offboard: {text}", file=sys.stderr, flush=True)


@dataclass(frozen=True)
class FlyOptions:
    """How to fly: output mode, loop rate [Hz], arming consent, log directory, hooks."""

    output: str = "attitude"
    rate_hz: float = 250.0
    arm: bool = False
    confirm: Callable[[str], bool] | None = None
    log_dir: Path | None = None
    progress: Callable[[float, str], None] | None = None
    echo: Callable[[str], None] = _log
    install_signal_handlers: bool = True
    target_system: int | None = None
    #: vehicle-clock time at which the trajectory starts (the settle hover waits for it);
    #: aligns the flight with a simulator scenario's clock. None: right after take-off.
    trajectory_start_vehicle_s: float | None = None
    #: extra entries for meta.json (e.g. the simulator scenario a demo ran)
    meta_extra: dict = field(default_factory=dict)


@dataclass
class FlightResult:
    """Outcome of :meth:`Flight.run`: exit code, outcome word, one-line message, log."""

    exit_code: int
    outcome: str
    message: str
    columns: dict[str, np.ndarray] = field(default_factory=dict)
    meta: dict = field(default_factory=dict)


@dataclass
class _Timing:
    cycles: int = 0
    state_cycles: int = 0
    missed_deadlines: int = 0
    superseded: int = 0
    latencies: list = field(default_factory=list)
    computes: list = field(default_factory=list)

    def summary(self) -> dict:
        lat = np.array(self.latencies) * 1e3
        comp = np.array(self.computes) * 1e3

        def pct(a: np.ndarray, q: float) -> float:
            return float(np.percentile(a, q)) if a.size else float("nan")

        return {
            "cycles": self.cycles,
            "state_cycles": self.state_cycles,
            "missed_deadlines": self.missed_deadlines,
            "superseded_samples": self.superseded,
            "latency_ms_p50": pct(lat, 50),
            "latency_ms_p99": pct(lat, 99),
            "latency_ms_max": float(lat.max()) if lat.size else float("nan"),
            "compute_ms_p50": pct(comp, 50),
            "compute_ms_p99": pct(comp, 99),
        }


class Flight:
    """One flight over one link; :meth:`run` returns a :class:`FlightResult`."""

    def __init__(
        self,
        link: Link,
        vehicle_file: VehicleFile,
        mission: MissionConfig,
        controller: Controller,
        options: FlyOptions,
    ) -> None:
        self.link = link
        self.vehicle = vehicle_file.vehicle
        self.mission = mission
        self.controller = controller
        self.options = options
        self.period_s = 1.0 / options.rate_hz
        self.cfg = mission.offboard
        self.view = VehicleView()
        self.states = StateAssembler()
        self.timesync = Timesync()
        self.recorder = FlightRecorder()
        self.timing = _Timing()
        self.safety = SafetyMonitor(mission.safety, self.vehicle.max_thrust_n)
        self.commander = Commander(
            link, self.view, self.cfg.command_timeout_s, self.cfg.command_retries
        )
        self.t_start_mono = time.monotonic()
        self.phase = Phase.PRESTREAM
        self.plan: Plan | None = None
        self.output: Output | None = None
        self.thrust_model: ThrustModel | None = None
        self.hover: HoverThrustEstimator | None = None
        self.exit_code = errors.EXIT_OK
        self.outcome = "landed"
        self.message = ""
        self._interrupts: list[int] = []
        self._interrupts_handled = 0
        self._next_heartbeat = 0.0
        self._next_timesync = 0.0
        self._last_msg: object | None = None
        self._last_sent: SentOutput | None = None
        self._last_thrust_n = 0.0
        self._last_used_stamp: float | None = None
        self._pending: PendingCommand | None = None
        self._phase_since_mono = 0.0
        self._prestream_t0: float | None = None
        self._touchdown_since: float | None = None
        self._limit_since: float | None = None
        self._blind_since_mono: float | None = None
        self._land_deadline_mono = math.inf
        self._yaw_last = 0.0
        self._faults: list[str] = []
        self._sent_mono = -math.inf
        self._heartbeats_at_arming = 0
        self._quieted: list[int] = []
        self._ground_stale_since: float | None = None

    # =========================================================================================
    # public
    # =========================================================================================
    def run(self) -> FlightResult:
        """Fly; expected set-up failures raise :class:`~.errors.OffboardError`."""
        restore = self._install_signals()
        try:
            self._connect()
            self._configure()
            self._consent()
            self._loop()
        finally:
            self._restore_streams()
            restore()
        return self._result()

    def request_interrupt(self, signum: int = signal.SIGINT) -> None:
        """What SIGINT / SIGTERM do (also callable from another thread in tests)."""
        self._interrupts.append(signum)

    # =========================================================================================
    # set-up (before any setpoint is streamed: blocking waits are fine, bounded in time)
    # =========================================================================================
    def _connect(self) -> None:
        timeout = self.cfg.heartbeat_timeout_s
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self._setup_interrupt_check()
            self._periodic(time.monotonic())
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
        wanted = self.options.target_system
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
        self.options.echo(
            f"vehicle {self.view.system}/{self.view.component}: {personality.name}, "
            f"mode {self.view.mode_name}, {'armed' if self.view.armed else 'disarmed'}"
        )
        return True

    def _configure(self) -> None:
        p = self.view.personality
        mode = self.options.output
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
        self.thrust_model = ThrustModel(self.vehicle.max_thrust_n, self._thrust_factor())
        self.hover = HoverThrustEstimator(
            self.thrust_model, self.vehicle.mass_kg, self.vehicle.gravity_m_s2
        )
        self.output = self._make_output()
        self._request_telemetry()
        self._wait_first_state()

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

    def _thrust_factor(self) -> float:
        if self.cfg.thrust_model_factor is not None:
            return float(self.cfg.thrust_model_factor)
        name = self.view.personality.thrust_model_param
        value = self._read_param(name)
        if value is None or not 0.0 <= value <= 1.0:
            fallback = self.cfg.default_thrust_model_factor
            self.options.echo(f"{name} not readable: thrust model factor {fallback:g} assumed")
            return fallback
        return float(value)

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

    def _request_telemetry(self) -> None:
        interval_us = 1.0e6 / self.options.rate_hz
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

    def _restore_streams(self) -> None:
        """Give the link its default streams back (best effort, nothing waited for)."""
        for msg_id in self._quieted:
            msg = self.link.mav.command_long_encode(
                self.view.system, self.view.component, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
                0, msg_id, 0, 0, 0, 0, 0, 0,
            )  # fmt: skip
            self.link.send(msg)
        self._quieted.clear()

    def _command_blocking(self, command: int, *params: float) -> PendingCommand:
        pc = self.commander.send(command, *params, now_mono_s=time.monotonic())
        limit = self.cfg.command_timeout_s * (self.cfg.command_retries + 2)
        self._wait_for(lambda: pc.done, limit)
        return pc

    def _wait_first_state(self) -> None:
        if not self._wait_for(lambda: self.states.latest is not None, FIRST_STATE_TIMEOUT_S):
            raise LinkError(
                f"no state telemetry from the vehicle within {FIRST_STATE_TIMEOUT_S:g} s "
                "(neither ODOMETRY nor ATTITUDE_QUATERNION + LOCAL_POSITION_NED)"
            )

    def _consent(self) -> None:
        if self.options.arm:
            return
        question = (
            f"Arm {self.view.personality.name} vehicle {self.view.system} and fly mission "
            f"'{self.mission.name}' ({self.options.output} output at {self.options.rate_hz:g} Hz)?"
        )
        if self.options.confirm is not None and self.options.confirm(question):
            return
        raise ArmingNotConfirmedError(
            "arming not confirmed: pass --arm, or answer 'yes' on an interactive terminal"
        )

    def _wait_for(self, predicate: Callable[[], bool], timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while True:
            if predicate():
                return True
            now = time.monotonic()
            if now >= deadline:
                return False
            self._setup_interrupt_check()
            self._pump(min(0.02, deadline - now))
            self._periodic(time.monotonic())
            if self.link.closed_by_peer:
                raise LinkError(f"{self.link.spec.url}: connection closed by the peer")

    def _setup_interrupt_check(self) -> None:
        if self._interrupts:
            raise _SetupInterrupted(self._interrupts[0])

    def _autopilot_attitude_p(self) -> tuple[float, float, float]:
        """The autopilot's attitude P gains (its defaults if a parameter is not answered)."""
        p = self.view.personality
        gains = []
        for name, default in zip(p.attitude_p_params, p.attitude_p_defaults, strict=True):
            value = self._read_param(name, attempts=2)
            gains.append(value if value is not None and value > 0 else default)
        return tuple(gains)

    def _make_output(self) -> Output:
        mode = self.options.output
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
                self.thrust_model,
                max_tilt_rad=s.max_tilt_rad,
                max_rate_rad_s=s.max_rate_rad_s,
                attitude_gain=self.cfg.attitude_gain,
                autopilot_p=lead,
            )
        from .actuators import ActuatorOutput

        return ActuatorOutput(mode, self.link.mav, target, self.vehicle, self.thrust_model)

    # =========================================================================================
    # message pump and periodic duties (used by set-up and loop)
    # =========================================================================================
    def _pump(self, timeout_s: float) -> list[StateSample]:
        """Wait up to ``timeout_s`` for data, handle every message; return new samples."""
        samples: list[StateSample] = []
        if not self.link.wait(timeout_s):
            return samples
        for rx, msg in self.link.recv():
            sample = self._dispatch(msg, rx)
            if sample is not None:
                samples.append(sample)
        return samples

    def _dispatch(self, msg: object, rx: float) -> StateSample | None:
        if msg.get_srcSystem() != self.view.system or self.view.system == 0:
            return None
        update_view(self.view, msg, rx)
        kind = msg.get_type()
        if kind == "COMMAND_ACK":
            if getattr(msg, "target_system", 0) in (0, self.link.mav.srcSystem):
                self.commander.on_ack(msg, rx)
            return None
        if kind == "TIMESYNC":
            reply = self.timesync.on_timesync(msg.tc1, msg.ts1, rx)
            if reply is not None:
                self.link.send(self.link.mav.timesync_encode(*reply))
            return None
        return self.states.on_message(msg, rx)

    def _periodic(self, now: float) -> None:
        if now >= self._next_heartbeat:
            self._next_heartbeat = now + HEARTBEAT_PERIOD_S
            self.link.send(
                self.link.mav.heartbeat_encode(
                    mavlink.MAV_TYPE_ONBOARD_CONTROLLER,
                    mavlink.MAV_AUTOPILOT_INVALID,
                    0,
                    0,
                    mavlink.MAV_STATE_ACTIVE,
                )
            )
        if now >= self._next_timesync and self.view.system:
            self._next_timesync = now + TIMESYNC_PERIOD_S
            self.link.send(self.link.mav.timesync_encode(*self.timesync.request(now)))
        self.commander.poll(now)

    # =========================================================================================
    # the loop
    # =========================================================================================
    def _loop(self) -> None:
        gc.collect()
        gc.freeze()  # what set-up built is permanent: collections in flight stay short
        try:
            self._stream()
        finally:
            gc.unfreeze()

    def _stream(self) -> None:
        self.phase = Phase.PRESTREAM
        self._phase_since_mono = next_deadline = time.monotonic()
        while self.phase not in TERMINAL:
            now = time.monotonic()
            samples = self._pump(max(0.0, min(next_deadline, self._next_heartbeat) - now))
            now = time.monotonic()
            self._periodic(now)
            self._watch_link(now)
            self._handle_interrupts()
            if self.phase in TERMINAL:
                break
            sample = self._select_sample(samples)
            if sample is not None:
                self._cycle(now, sample)
                next_deadline = time.monotonic() + self.cfg.deadline_factor * self.period_s
            elif now >= next_deadline:
                if self.phase in STREAMING and self.timing.state_cycles > 0:
                    self.timing.missed_deadlines += 1
                self._cycle(now, None)
                next_deadline = time.monotonic() + self.period_s

    def _select_sample(self, samples: list[StateSample]) -> StateSample | None:
        if not samples:
            return None
        self.timing.superseded += len(samples) - 1
        sample = samples[-1]
        last = self._last_used_stamp
        if last is not None and sample.stamp_s - last < 0.5 * self.period_s:
            return None
        self._last_used_stamp = sample.stamp_s
        return sample

    def _watch_link(self, now: float) -> None:
        if self.phase in TERMINAL:
            return
        silent = now - self.view.last_message_mono_s
        if self.link.closed_by_peer or silent > self.mission.safety.link_timeout_s:
            why = "connection closed" if self.link.closed_by_peer else f"nothing for {silent:.1f} s"
            self._stop(
                errors.EXIT_LINK_LOST,
                "link_lost",
                f"link lost ({why}) in phase {self.phase.name}: setpoint streaming stopped, "
                "the autopilot's own failsafe is in charge",
            )
            return
        self._watch_vehicle_mode()

    def _watch_vehicle_mode(self) -> None:
        """In flight, a mode change or a disarm not made by us ends offboard control.

        Mode switch and arming proceed on their COMMAND_ACK; the first HEARTBEAT after the
        arming ACK must then show the offboard mode and armed, as every later one."""
        if self.phase not in AIRBORNE and self.phase != Phase.BLIND_HOLD:
            return
        if self.view.heartbeats <= self._heartbeats_at_arming:
            if time.monotonic() - self.view.last_heartbeat_mono_s > 3.0:
                self._stop(errors.EXIT_MODE_CHANGED, "no_heartbeat", "no HEARTBEAT since arming")
            return
        if not self.view.armed:
            if self.phase in LANDING:
                self._set_phase(Phase.DONE)  # the autopilot's landing detector disarmed
                return
            self._stop(
                errors.EXIT_MODE_CHANGED,
                "disarmed",
                "vehicle disarmed in flight: streaming stopped",
            )
        elif not self.view.in_offboard:
            self._stop(
                errors.EXIT_MODE_CHANGED,
                "mode_changed",
                f"vehicle left {self.view.personality.offboard_mode_name} for "
                f"{self.view.mode_name} (pilot or autopilot): streaming stopped",
            )

    # -----------------------------------------------------------------------------------------
    def _cycle(self, now: float, sample: StateSample | None) -> None:
        """One control cycle on a fresh sample (or, with None, on the watchdog)."""
        latest = self.states.latest
        age = self.timesync.sample_age_s(now, latest.oldest_rx_mono_s, latest.stamp_s)
        row: dict[str, object] = {"state_age_s": age, "trigger": 0 if sample else 1}
        self._yaw_last = yaw_of(latest.state.q_enu_flu)
        stale = self.safety.check_age(age) if self.phase in STREAMING else None
        if self.phase in GROUND:
            self._ground_cycle(stale, latest)
        elif self.phase == Phase.DISARM:
            self._disarm_cycle(now)
        elif self.phase == Phase.BLIND_HOLD:
            self._blind_cycle(now, stale, sample)
        elif self.phase == Phase.AUTOPILOT_LAND:
            self._autopilot_land_cycle(now)
        elif self.phase in AIRBORNE:
            if stale is not None:
                self._enter_blind_hold(now, stale)
            elif sample is None:
                self._resend()
            else:
                self._control_cycle(sample, row)
        self._record(now, latest, sample, row)

    # -- ground -----------------------------------------------------------------------------
    def _ground_cycle(self, stale: Fault | None, latest: StateSample) -> None:
        """On the ground: stream idle setpoints; advance mode and arming on fresh state only
        (stale state waits, up to GROUND_STALE_ABORT_S, then the flight is called off)."""
        self._send_idle()
        if stale is not None:
            now = time.monotonic()
            if self._ground_stale_since is None:
                self._ground_stale_since = now
            elif now - self._ground_stale_since > GROUND_STALE_ABORT_S:
                self._abort_on_ground(errors.EXIT_SETUP, "stale", f"before take-off: {stale}")
            return
        self._ground_stale_since = None
        t_v = latest.stamp_s
        if self.phase == Phase.PRESTREAM:
            self._prestream_step(t_v)
        elif self.phase == Phase.MODE:
            self._mode_step()
        elif self.phase == Phase.ARM:
            self._arm_step(latest)

    def _prestream_step(self, t_v: float) -> None:
        if self._prestream_t0 is None:
            self._prestream_t0 = t_v
        wall = time.monotonic() - self._phase_since_mono
        if wall > self.cfg.prestream_s + 10.0:
            self._abort_on_ground(
                errors.EXIT_SETUP, "clock", "the vehicle clock does not advance while streaming"
            )
            return
        if t_v - self._prestream_t0 < self.cfg.prestream_s:
            return
        if self.view.in_offboard:
            self._start_arming()
            return
        params = self.view.personality.offboard_mode_params
        self._pending = self.commander.send(
            mavlink.MAV_CMD_DO_SET_MODE, *params, now_mono_s=time.monotonic()
        )
        self._set_phase(Phase.MODE)

    def _mode_step(self) -> None:
        pc = self._pending
        if pc.status == PENDING:
            return
        name = self.view.personality.offboard_mode_name
        if pc.status != ACCEPTED:
            self._refused(f"vehicle refused {name}: {pc.describe()}")
        else:  # the next HEARTBEAT must confirm it (see _watch_vehicle_mode)
            self._start_arming()

    def _start_arming(self) -> None:
        self._pending = self.commander.send(
            mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1.0, 0.0, now_mono_s=time.monotonic()
        )
        self._set_phase(Phase.ARM)

    def _arm_step(self, latest: StateSample) -> None:
        pc = self._pending
        if pc.status == PENDING:
            return
        if pc.status != ACCEPTED:
            self._refused(f"vehicle refused to arm: {pc.describe()}")
        else:
            self._heartbeats_at_arming = self.view.heartbeats
            self._take_off(latest)

    def _refused(self, text: str) -> None:
        last = self.view.last_text()
        self._abort_on_ground(errors.EXIT_SETUP, "refused", text + (f" ({last})" if last else ""))

    def _take_off(self, latest: StateSample) -> None:
        self.controller.reset()
        self.hover.reset()
        self.safety.reset()
        start = self.options.trajectory_start_vehicle_s
        self.plan = Plan(self.mission, latest.state.p_enu, latest.stamp_s, start)
        if start is not None and self.plan.trajectory_t0_s > start + 1e-9:
            self.options.echo(
                f"take-off ends at vehicle time {self.plan.trajectory_t0_s:.2f} s, after the "
                f"requested trajectory start {start:.2f} s: starting late"
            )
        self.options.echo(
            f"armed in {self.view.personality.offboard_mode_name}: taking off from "
            f"({', '.join(f'{c:.2f}' for c in latest.state.p_enu)}) m"
        )
        self._set_phase(Phase.TAKEOFF)

    def _abort_on_ground(self, code: int, outcome: str, text: str) -> None:
        if self.view.armed:
            self._disarm(time.monotonic())
            self._wait_for_disarm(1.0)
        self._stop(code, outcome, text)

    def _wait_for_disarm(self, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while self.view.armed and time.monotonic() < deadline:
            self._pump(0.02)
            self._periodic(time.monotonic())

    # -- airborne ---------------------------------------------------------------------------
    def _control_cycle(self, sample: StateSample, row: dict) -> None:
        st = sample.state
        phase, ref = self.plan.reference(st.t_s)
        if phase != self.phase:
            self._set_phase(phase)
        if self.phase in LANDING and self._landing_done(st):
            return
        fault = self.safety.check_state(st)
        if fault is None:
            self._limit_since = None
        elif self._react(fault, st):
            phase, ref = self.plan.reference(st.t_s)
            self._set_phase(phase)
        if self.phase not in AIRBORNE:
            return
        sp = self._run_controller(st, ref)
        if sp is None:
            return
        thrust, thrust_fault = self.safety.limit_thrust(sp.thrust_n, st.t_s)
        if thrust_fault is not None:
            self._react(thrust_fault, st)
        self._hover_update(st)
        cmd = self.hover.corrected_thrust_n(thrust) if self.cfg.hover_correction else thrust
        self._last_thrust_n = thrust
        self._send(*self.output.setpoint(sp, cmd, st.q_enu_flu, self._time_ms()))
        row.update(_reference_row(ref))
        row.update(_setpoint_row(sp))
        row["out_thrust_n"] = cmd
        self.recorder.add_diagnostics(_diagnostics(self.controller), row)
        self._progress(st.t_s)

    def _run_controller(self, st: VehicleState, ref: object) -> Setpoint | None:
        """The law's setpoint; on an exception or NaN: reset, hold/land, and try once more."""
        for attempt in range(2):
            try:
                sp = self.controller.update(st, ref)
                if setpoint_is_finite(sp):
                    return sp
                problem = "non-finite setpoint"
            except Exception as exc:  # a controller fault is a safety event, not a crash
                problem = f"{type(exc).__name__}: {exc}"
            fault = Fault("controller", problem)
            if attempt == 1 or not self._react(fault, st):
                self._autopilot_land(f"controller fault after reset: {problem}")
                return None
            self.controller.reset()
            phase, ref = self.plan.reference(st.t_s)
            self._set_phase(phase)
        return None

    def _react(self, fault: Fault, st: VehicleState) -> bool:
        """Turn a fault into a hold-then-land; True if the plan changed (re-evaluate)."""
        if self.phase in (Phase.TAKEOFF, Phase.SETTLE, Phase.TRAJECTORY):
            self._note_fault(fault)
            self._hold_then_land(st, self.mission.safety.hold_s, Phase.FAULT_LAND)
            if self.exit_code == errors.EXIT_OK:
                self.exit_code, self.outcome = errors.EXIT_FAULT_LANDED, f"fault_{fault.kind}"
                self.message = f"{fault}: held, then landed"
            self._limit_since = None
            return True
        if fault.kind == "controller":
            self._note_fault(fault)
            return True  # caller resets and retries once, then hands over
        if fault.kind in ("tilt", "rate"):
            if self._limit_since is None:
                self._limit_since = st.t_s
            if st.t_s - self._limit_since > LIMIT_GRACE_S:
                self._autopilot_land(f"{fault} persists while holding/landing")
        return False

    def _hold_then_land(self, st: VehicleState, hold_s: float, landing: Phase) -> None:
        """Re-plan: hold where the vehicle is (kept inside the geofence), then land."""
        point = clamp_into_fence(st.p_enu, self.mission.safety.geofence, FENCE_MARGIN_M)
        self.plan.hold_then_land(st.t_s, point, hold_s, landing)

    def _note_fault(self, fault: Fault) -> None:
        text = f"{self.phase.name}: {fault}"
        self._faults.append(text)
        self.options.echo(f"safety: {text}")

    def _landing_done(self, st: VehicleState) -> bool:
        land = self.mission.land
        height = st.p_enu[2] - self.plan.ground_enu[2]
        down = height < land.touchdown_height_m and abs(st.v_enu[2]) < land.touchdown_speed_m_s
        if down or self.view.on_ground:
            if self._touchdown_since is None:
                self._touchdown_since = st.t_s
        else:
            self._touchdown_since = None
        if self._touchdown_since is None or st.t_s - self._touchdown_since < land.touchdown_s:
            if self.plan.segment_at(st.t_s).t0_s + land.timeout_s < st.t_s:
                self._autopilot_land("touchdown not detected in time")
                return True
            return False
        self.options.echo(f"touchdown at height {height:.3f} m: disarming")
        self._pending = self._disarm(time.monotonic())
        self._set_phase(Phase.DISARM)
        self._send_idle()
        return True

    def _hover_update(self, st: VehicleState) -> None:
        airborne = st.p_enu[2] - self.plan.ground_enu[2] > 0.15
        self.hover.update(
            st.t_s, float(st.v_enu[2]), self._last_thrust_n, tilt_cos(st.q_enu_flu), airborne
        )

    def _disarm_cycle(self, now: float) -> None:
        self._send_idle()
        if not self.view.armed:
            self._set_phase(Phase.DONE)
        elif now - self._phase_since_mono > DISARM_TIMEOUT_S:
            self.message = (self.message + "; " if self.message else "") + (
                "the vehicle did not confirm the disarm"
            )
            self._set_phase(Phase.DONE)
        elif self._pending is not None and self._pending.done and self._pending.status != ACCEPTED:
            self._pending = self._disarm(now)

    # -- stale state, autopilot landing --------------------------------------------------------
    def _enter_blind_hold(self, now: float, stale: Fault) -> None:
        self._note_fault(stale)
        if not self.output.stabilised:
            self._autopilot_land(f"{stale} (no open-loop hold with {self.output.mode} output)")
            return
        self._blind_since_mono = now
        self._set_phase(Phase.BLIND_HOLD)
        self._send_level_hold()

    def _blind_cycle(self, now: float, stale: Fault | None, sample: StateSample | None) -> None:
        if stale is None and sample is not None:
            st = sample.state
            self.options.echo("state is fresh again: holding, then landing")
            self.controller.reset()
            self._hold_then_land(st, self.mission.safety.hold_s, Phase.FAULT_LAND)
            self._set_stop_code(
                errors.EXIT_FAULT_LANDED, "fault_stale", "state went stale: held, then landed"
            )
            self._set_phase(Phase.HOLD)
            self._control_cycle(sample, {})
            return
        if now - self._blind_since_mono > BLIND_HOLD_S:
            self._autopilot_land("state stayed stale")
            return
        self._send_level_hold()

    def _autopilot_land(self, reason: str) -> None:
        """Stop streaming and ask the autopilot to land with its own estimator."""
        self.options.echo(f"safety: {reason}: handing the landing to the autopilot")
        now = time.monotonic()
        if self.view.personality is PX4:
            nan = float("nan")
            self._pending = self.commander.send(
                mavlink.MAV_CMD_NAV_LAND, 0.0, 0.0, 0.0, nan, nan, nan, nan, now_mono_s=now
            )
        else:
            self._pending = self.commander.send(
                mavlink.MAV_CMD_DO_SET_MODE,
                float(mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED),
                float(ARDUPILOT_LAND),
                now_mono_s=now,
            )
        self.exit_code, self.outcome = errors.EXIT_AUTOPILOT_LAND, "autopilot_land"
        self.message = f"{reason}: landing handed to the autopilot"
        self._land_deadline_mono = now + self.mission.land.timeout_s
        self._set_phase(Phase.AUTOPILOT_LAND)

    def _autopilot_land_cycle(self, now: float) -> None:
        if not self.view.armed:
            self._set_phase(Phase.DONE)
        elif now > self._land_deadline_mono:
            self.message += "; the vehicle had not disarmed when we stopped waiting"
            self._set_phase(Phase.DONE)

    # -- interrupts -------------------------------------------------------------------------------
    def _handle_interrupts(self) -> None:
        n = len(self._interrupts)
        if n == self._interrupts_handled:
            return
        self._interrupts_handled = n
        signum = self._interrupts[-1]
        code = errors.EXIT_SIGTERM if signum == signal.SIGTERM else errors.EXIT_SIGINT
        name = signal.Signals(signum).name
        if n >= 2:
            self._stop(
                code,
                "stopped",
                f"second {name}: setpoint streaming stopped at once, "
                "the autopilot's offboard-loss failsafe is in charge",
            )
            return
        if self.phase in GROUND:
            self._abort_on_ground(code, "interrupted", f"{name} before take-off")
        elif self.phase in (Phase.TAKEOFF, Phase.SETTLE, Phase.TRAJECTORY, Phase.HOLD):
            st = self.states.latest.state
            self._hold_then_land(st, INTERRUPT_HOLD_S, Phase.LAND)
            self._set_stop_code(code, "interrupted", f"{name}: landed and disarmed")
            self.options.echo(f"{name}: landing here ({name} again stops streaming at once)")
        else:
            self._set_stop_code(code, "interrupted", f"{name} while {self.phase.name}")

    def _set_stop_code(self, code: int, outcome: str, text: str) -> None:
        if self.exit_code in (errors.EXIT_OK, errors.EXIT_FAULT_LANDED):
            self.exit_code, self.outcome, self.message = code, outcome, text

    def _install_signals(self) -> Callable[[], None]:
        if not self.options.install_signal_handlers or (
            threading.current_thread() is not threading.main_thread()
        ):
            return lambda: None
        saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
        for s in saved:
            signal.signal(s, lambda signum, _frame: self.request_interrupt(signum))

        def restore() -> None:
            for s, handler in saved.items():
                signal.signal(s, handler)

        return restore

    # -- sending, stopping, recording ----------------------------------------------------------
    def _send(self, msg: object, sent: SentOutput) -> None:
        self.link.send(msg)
        self._last_msg, self._last_sent = msg, sent
        self._sent_mono = self.link.last_write_mono_s

    def _send_idle(self) -> None:
        """On the ground: level at the last heading, no thrust."""
        self._send(*self.output.idle(self._yaw_last, self._time_ms()))

    def _send_level_hold(self) -> None:
        """Without state: level at the last heading, the estimated hover thrust."""
        hover = self.hover.hover_thrust
        self._send(*self.output.level_hold(self._yaw_last, hover, self._time_ms()))

    def _disarm(self, now: float) -> PendingCommand:
        return self.commander.send(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0.0, 0.0, now_mono_s=now)

    def _resend(self) -> None:
        if self._last_msg is not None:
            self.link.send(self._last_msg)
            self._sent_mono = self.link.last_write_mono_s

    def _stop(self, code: int, outcome: str, text: str) -> None:
        self.exit_code, self.outcome, self.message = code, outcome, text
        self._set_phase(Phase.STOPPED)

    def _set_phase(self, phase: Phase) -> None:
        if phase != self.phase:
            self.phase = phase
            self._phase_since_mono = time.monotonic()

    def _time_ms(self) -> int:
        return int((time.monotonic() - self.t_start_mono) * 1000.0)

    def _progress(self, t_v: float) -> None:
        if self.options.progress is not None and self.plan is not None:
            t0 = self.plan.segments[0].t0_s
            frac = (t_v - t0) / max(self.plan.nominal_end_s - t0, 1e-9)
            self.options.progress(min(max(frac, 0.0), 1.0), self.phase.name)

    def _record(
        self, now: float, latest: StateSample, sample: StateSample | None, row: dict
    ) -> None:
        sent_now = self._sent_mono >= now
        self.timing.cycles += 1
        st = latest.state
        row.update(
            t_mono_s=now,
            t_vehicle_s=latest.stamp_s,
            t_mission_s=st.t_s - self.plan.segments[0].t0_s if self.plan else math.nan,
            t_traj_s=self.plan.trajectory_time(st.t_s) if self.plan else math.nan,
            phase=int(self.phase),
            p_enu=st.p_enu,
            v_enu=st.v_enu,
            q_enu_flu=st.q_enu_flu,
            w_flu=st.w_flu,
            hover_thrust_norm=self.hover.hover_thrust,
            thrust_scale=self.hover.scale,
            timesync_offset_s=self.timesync.offset_s
            if self.timesync.offset_s is not None
            else math.nan,
            timesync_synced=float(self.timesync.synced),
        )
        if sent_now and self._last_sent is not None:
            s = self._last_sent
            row.update(
                out_thrust_norm=s.thrust_norm,
                out_q_enu_flu=s.q_enu_flu,
                out_w_flu=s.w_flu,
                out_controls=s.controls,
                compute_s=self._sent_mono - now,
            )
            if sample is not None:
                latency = self._sent_mono - sample.rx_mono_s
                row["latency_s"] = latency
                self.timing.state_cycles += 1
                self.timing.latencies.append(latency)
                self.timing.computes.append(self._sent_mono - now)
        self.recorder.add(row)

    def _result(self) -> FlightResult:
        columns = self.recorder.arrays()
        meta = {
            "vehicle": self.vehicle.name,
            "mission": self.mission.name,
            "controller": getattr(self.controller, "name", type(self.controller).__name__),
            "output": self.options.output,
            "rate_hz": self.options.rate_hz,
            "connect": self.link.spec.url,
            "autopilot": self.view.personality.name if self.view.personality else None,
            "signed": self.link.signed,
            "outcome": self.outcome,
            "exit_code": self.exit_code,
            "message": self.message,
            "faults": self._faults,
            "thrust_model": {
                "max_thrust_n": self.thrust_model.max_thrust_n if self.thrust_model else None,
                "factor": self.thrust_model.factor if self.thrust_model else None,
            },
            "hover_thrust_norm": self.hover.hover_thrust if self.hover else None,
            "thrust_scale": self.hover.scale if self.hover else None,
            "state_source": self.states.source,
            "states_rejected": self.states.rejected,
            "timing": self.timing.summary(),
            "link": dataclasses.asdict(self.link.stats),
            "trajectory_t0_vehicle_s": self.plan.trajectory_t0_s if self.plan else None,
            "trajectory_duration_s": self.plan.trajectory_duration_s if self.plan else None,
            "statustexts": list(self.view.texts),
        }
        meta.update(self.options.meta_extra)
        return FlightResult(self.exit_code, self.outcome, self.message, columns, meta)


class _SetupInterrupted(errors.OffboardError):
    """SIGINT / SIGTERM before any setpoint was streamed."""

    def __init__(self, signum: int) -> None:
        name = signal.Signals(signum).name
        super().__init__(f"{name} during set-up: nothing was streamed, the vehicle is untouched")
        self.exit_code = errors.EXIT_SIGTERM if signum == signal.SIGTERM else errors.EXIT_SIGINT


def _reference_row(ref: object) -> dict:
    return {
        "ref_p_enu": ref.p_enu,
        "ref_v_enu": ref.v_enu,
        "ref_a_enu": ref.a_enu,
        "ref_j_enu": ref.j_enu,
        "ref_yaw_rad": ref.yaw_rad,
        "ref_yaw_rate_rad_s": ref.yaw_rate_rad_s,
    }


def _setpoint_row(sp: Setpoint) -> dict:
    return {
        "sp_thrust_n": sp.thrust_n,
        "sp_torque_flu_nm": sp.torque_flu_nm,
        "sp_q_enu_flu_d": sp.q_enu_flu_d,
        "sp_w_flu_d": sp.w_flu_d,
        "sp_rotor_speeds_rad_s": sp.rotor_speeds_rad_s,
        "sp_saturated": float(sp.saturated),
    }


def _diagnostics(controller: object) -> object:
    fn = getattr(controller, "diagnostics", None)
    if not callable(fn):
        return None
    try:
        return fn()
    except Exception:
        return None


__all__ = ["Flight", "FlightResult", "FlyOptions"]
