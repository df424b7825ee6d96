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
already armed) -> thrust model parameter -> attitude P gains -> SET_MESSAGE_INTERVAL ->
first state (all in :mod:`.handshake`) -> arming consent -> pre-stream idle setpoints for
``prestream_s`` -> DO_SET_MODE (OFFBOARD / GUIDED_NOGPS) -> arm (:mod:`.ground`) ->
take-off -> trajectory -> land (:mod:`.control_step` on each fresh state) -> disarm
(:mod:`.ground`). The safety reactions are described in docs/offboard.md and in
:mod:`.reactions`. Here: the loop, the deadline watchdog, take-off, signals, and each
cycle's log row (:mod:`..log.cyclelog`); the messages go through :mod:`..vehicle.exchange` and the
setpoints through :mod:`..output.setpoints`.
"""

from __future__ import annotations

import dataclasses
import gc
import math
import signal
import statistics
import sys
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...config import VehicleFile
from ...config.mission import MissionConfig
from ...control.interface import Controller
from ...logschema import reference_columns, setpoint_columns
from .. import errors
from ..errors import ArmingNotConfirmedError
from ..link.mav import Link
from ..link.timesync import Timesync
from ..log.cyclelog import (
    Timing,
    sent_columns,
    state_columns,
)
from ..log.flightlog import FlightRecorder
from ..output.limits import OutputLimits
from ..output.setpoints import SetpointStream
from ..output.thrust import HoverThrustEstimator, ThrustModel
from ..phase import (
    AIRBORNE,
    AIRBORNE_NOT_LANDING,
    GROUND,
    STREAMING,
    TERMINAL,
    Event,
    Events,
    Kind,
    Phase,
    PhaseMachine,
)
from ..vehicle.events import EventCatalog
from ..vehicle.exchange import Exchange
from ..vehicle.state import StateAssembler, StateSample, yaw_of
from ..vehicle.view import Commander, VehicleView
from .control_step import ControlStep
from .ground import GroundSequence
from .handshake import Handshake
from .plan import Plan
from .reactions import Reactions
from .safety import SafetyMonitor

INTERRUPT_HOLD_S = 1.0
#: state sample intervals whose median sets the watchdog's period
STATE_RATE_WINDOW = 32
#: the longest period adopted from the delivered state rate (20 Hz) [s]
MAX_ADOPTED_PERIOD_S = 0.05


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
    #: set the autopilot's failsafe that lands when we stop streaming (given back at the end)
    failsafe_land: bool = False
    #: PX4 event metadata, to tell EVENT messages (refusal reasons) in words
    events: EventCatalog = field(default_factory=EventCatalog.empty)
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
        self.interface = vehicle_file.autopilot
        self.mission = mission
        self.controller = controller
        self.options = options
        self.nominal_period_s = 1.0 / options.rate_hz
        #: the watchdog's period: the nominal one, or the delivered state's if longer [s]
        self.period_s = self.nominal_period_s
        self._intervals: deque[float] = deque(maxlen=STATE_RATE_WINDOW)
        self.cfg = mission.offboard
        self.view = VehicleView(events=options.events)
        self.states = StateAssembler(mission.safety.plausibility)
        self.timesync = Timesync()
        self.recorder = FlightRecorder()
        self.timing = Timing()
        self.safety = SafetyMonitor(mission.safety)
        self.limits = OutputLimits(mission.safety, self.vehicle.max_thrust_n)
        commander = Commander(link, self.view, self.cfg.command_timeout_s, self.cfg.command_retries)
        self.exchange = Exchange(link, self.view, commander, self.states, self.timesync)
        self._interrupts: list[int] = []
        self._interrupts_handled = 0
        self.handshake = Handshake(
            self.exchange,
            self.vehicle,
            vehicle_file.autopilot,
            mission,
            output_mode=options.output,
            rate_hz=options.rate_hz,
            target_system=options.target_system,
            echo=options.echo,
            interrupts=self._interrupts,
        )
        self.t_start_mono = time.monotonic()
        #: the one owner of the phase and the result (the rooms report events to it)
        self.machine = PhaseMachine()
        self.plan: Plan | None = None
        self.thrust_model: ThrustModel | None = None
        #: arming accepted -> the motors produce thrust [s] (ArduPilot's arming delay)
        self.spool_delay_s = 0.0
        self.hover: HoverThrustEstimator | None = None
        #: built by _configure (it needs the output mode and the thrust model)
        self.stream: SetpointStream | None = None
        # built by _build_phases when streaming starts
        self.ground: GroundSequence | None = None
        self.reactions: Reactions | None = None
        self.control: ControlStep | None = None
        self._last_used_stamp: float | None = None

    # =========================================================================================
    # public
    # =========================================================================================
    def run(self) -> FlightResult:
        """Fly; expected set-up failures raise :class:`~..errors.OffboardError`."""
        restore = self._install_signals()
        try:
            self.handshake.connect()
            self._configure()
            self._consent()
            if self.options.failsafe_land:
                self.handshake.arm_land_failsafe()
            self._loop()
        except Exception as exc:
            self._hand_over_after(exc)
            raise
        finally:
            self.handshake.restore_streams()
            self.handshake.restore_params()
            restore()
        return self.result()

    def _hand_over_after(self, exc: Exception) -> None:
        """A bug in flight: once setpoints streamed (the vehicle may be armed or in the
        air), the autopilot lands with its own estimator (on the ground it also disarms:
        PX4 COM_DISARM_LAND, ArduCopter LAND); before that there is nothing to hand over."""
        if self.reactions is None:
            return
        reason = f"internal error ({type(exc).__name__}: {exc})"
        self.reactions.autopilot_land(reason, Events(self.machine.phase))

    def request_interrupt(self, signum: int = signal.SIGINT) -> None:
        """What SIGINT / SIGTERM do (also callable from another thread in tests)."""
        self._interrupts.append(signum)

    # =========================================================================================
    # set-up (before any setpoint is streamed: blocking waits are fine, bounded in time)
    # =========================================================================================
    def _configure(self) -> None:
        hs = self.handshake
        hs.check_vehicle()
        self.thrust_model = hs.thrust_model()
        self.hover = HoverThrustEstimator(
            self.thrust_model, self.vehicle.mass_kg, self.vehicle.gravity_m_s2
        )
        output = hs.make_output(self.thrust_model)
        self.spool_delay_s = hs.spool_delay_s()
        hs.request_telemetry()
        hs.wait_first_state()
        self.stream = SetpointStream(self.link, output, self.hover, self.t_start_mono)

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

    # =========================================================================================
    # the loop
    # =========================================================================================
    def _loop(self) -> None:
        self._build_phases()
        gc.collect()
        gc.freeze()  # what set-up built is permanent: collections in flight stay short
        try:
            self._stream()
        finally:
            gc.unfreeze()

    def _build_phases(self) -> None:
        """The phase handlers (they need what set-up found)."""
        echo = self.options.echo
        self.ground = GroundSequence(self.exchange, self.stream, self.cfg.prestream_s)
        self.reactions = Reactions(self.exchange, self.stream, self.mission, self.controller, echo)
        self.control = ControlStep(
            mission=self.mission,
            controller=self.controller,
            safety=self.safety,
            limits=self.limits,
            hover=self.hover,
            stream=self.stream,
            reactions=self.reactions,
            view=self.view,
            hover_correction=self.interface.hover_correction,
            feedforward_lead_s=(
                self.interface.attitude_time_constant_s if self.stream.stabilised else 0.0
            ),
            echo=echo,
        )

    def _stream(self) -> None:
        machine = self.machine
        next_deadline = time.monotonic()
        machine.start_streaming(next_deadline)
        while machine.phase not in TERMINAL:
            now = time.monotonic()
            wake = min(next_deadline, self.exchange.next_heartbeat_mono_s)
            samples = self.exchange.pump(max(0.0, wake - now))
            now = time.monotonic()
            self.exchange.periodic(now)
            self._report(self.reactions.watch_link(now, machine.phase))
            self._handle_interrupts()
            if machine.phase in TERMINAL:
                break
            sample = self._select_sample(samples)
            if sample is not None:
                self._cycle(now, sample)
                next_deadline = time.monotonic() + self.cfg.deadline_factor * self.period_s
            elif now >= next_deadline:
                if machine.phase in STREAMING and self.timing.state_cycles > 0:
                    self.timing.missed_deadlines += 1
                self._cycle(now, None)
                next_deadline = time.monotonic() + self.period_s

    def _select_sample(self, samples: list[StateSample]) -> StateSample | None:
        if not samples:
            return None
        self.timing.superseded += len(samples) - 1
        sample = samples[-1]
        last = self._last_used_stamp
        if last is not None and sample.stamp_s - last < 0.5 * self.nominal_period_s:
            return None
        if last is not None:
            self._adopt_state_rate(sample.stamp_s - last)
        self._last_used_stamp = sample.stamp_s
        return sample

    def _adopt_state_rate(self, interval_s: float) -> None:
        """The loop runs at the state rate the vehicle delivers: the watchdog's period is the
        median of the last ``STATE_RATE_WINDOW`` sample intervals (vehicle clock), never
        shorter than ``1 / --rate`` (PX4 sends ODOMETRY at its estimator's 125 Hz whatever
        interval is asked)."""
        self._intervals.append(interval_s)
        if len(self._intervals) == self._intervals.maxlen:
            median = statistics.median(self._intervals)
            self.period_s = min(max(self.nominal_period_s, median), MAX_ADOPTED_PERIOD_S)

    def _cycle(self, now: float, sample: StateSample | None) -> None:
        """One control cycle on a fresh sample (or, with None, on the watchdog)."""
        latest = self.states.latest
        age = self.timesync.sample_age_s(now, latest.oldest_rx_mono_s, latest.stamp_s)
        row: dict[str, object] = {"state_age_s": age, "trigger": 0 if sample else 1}
        self.stream.yaw_rad = yaw_of(latest.state.q_enu_flu)
        phase, since = self.machine.phase, self.machine.phase_since_mono_s
        stale = self.safety.check_age(age) if phase in STREAMING else None
        events = Events(phase)
        if phase in GROUND:
            event = self.ground.step(stale, latest, phase, since)
            if self._report(event) and event.kind is Kind.ARMED:
                self._take_off(latest)
        elif phase == Phase.DISARM:
            self._report(self.ground.disarm_cycle(now, since))
        elif phase == Phase.BLIND_HOLD:
            fresh = self.reactions.blind_cycle(now, stale, sample, self.plan, events)
            self.machine.apply(events)
            if fresh:
                self._control_step(sample, {})
        elif phase == Phase.AUTOPILOT_LAND:
            self._report(self.reactions.autopilot_land_cycle(now))
        elif phase in AIRBORNE:
            if stale is not None:
                self.reactions.enter_blind_hold(now, stale, events)
                self.machine.apply(events)
            elif sample is None:
                self.stream.resend()
            else:
                self._control_step(sample, row)
        self._record(now, latest, sample, row)

    # -- airborne ---------------------------------------------------------------------------
    def _take_off(self, latest: StateSample) -> None:
        self.reactions.armed_at(self.view.heartbeats, latest.stamp_s)
        self.controller.reset()
        self.hover.reset()
        self.safety.reset()
        self.limits.reset()
        start = self.options.trajectory_start_vehicle_s
        t0 = latest.stamp_s + self.spool_delay_s
        self.plan = Plan(self.mission, latest.state.p_enu, t0, start)
        if start is not None and self.plan.trajectory_t0_s > start + 1e-9:
            self.options.echo(
                f"take-off ends at vehicle time {self.plan.trajectory_t0_s:.2f} s, after the "
                f"requested trajectory start {start:.2f} s: starting late"
            )
        self.options.echo(
            f"armed in {self.view.personality.offboard_mode_name}: taking off from "
            f"({', '.join(f'{c:.2f}' for c in latest.state.p_enu)}) m"
        )

    def _control_step(self, sample: StateSample, row: dict) -> None:
        """The control step on ``sample``; what it sent goes into the log ``row``."""
        events = Events(self.machine.phase)
        result = self.control.run(sample, self.plan, events)
        self.machine.apply(events)
        if result.touchdown:
            self._report(self.ground.start_disarm())
        sent = result.sent
        if sent is None:
            return
        row.update(reference_columns(sent.ref))
        row.update(setpoint_columns(sent.sp))
        row["out_thrust_n"] = sent.thrust_n
        try:  # the log's extra: a law whose diagnostics() fails still flies
            diag = self.controller.diagnostics()
        except Exception:
            diag = None
        self.recorder.add_diagnostics(diag, row)
        self._progress(sample.state.t_s)

    # -- interrupts -------------------------------------------------------------------------------
    def _handle_interrupts(self) -> None:
        n = len(self._interrupts)
        if n == self._interrupts_handled:
            return
        self._interrupts_handled = n
        signum = self._interrupts[-1]
        code = errors.EXIT_SIGTERM if signum == signal.SIGTERM else errors.EXIT_SIGINT
        name = signal.Signals(signum).name
        phase = self.machine.phase
        if n >= 2:
            self._report(
                Event(
                    Kind.STOP,
                    code=code,
                    outcome="stopped",
                    text=f"second {name}: setpoint streaming stopped at once, "
                    "the autopilot's offboard-loss failsafe is in charge",
                )
            )
            return
        if phase in GROUND:
            self._report(self.ground.abort(code, "interrupted", f"{name} before take-off"))
        elif phase in AIRBORNE_NOT_LANDING:
            st = self.states.latest.state
            self.reactions.hold_then_land(self.plan, st, INTERRUPT_HOLD_S, Phase.LAND)
            text = f"{name}: landed and disarmed"
            self._report(Event(Kind.INTERRUPTED, code=code, outcome="interrupted", text=text))
            self.options.echo(f"{name}: landing here ({name} again stops streaming at once)")
        else:
            text = f"{name} while {phase.name}"
            self._report(Event(Kind.INTERRUPTED, code=code, outcome="interrupted", text=text))
            self.options.echo(
                f"{name} while {phase.name}: it goes on to the ground and the disarm "
                f"({name} again stops streaming at once)"
            )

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

    # -- progress, recording ----------------------------------------------------------------
    def _progress(self, t_v: float) -> None:
        if self.options.progress is not None and self.plan is not None:
            t0 = self.plan.segments[0].t0_s
            frac = (t_v - t0) / max(self.plan.nominal_end_s - t0, 1e-9)
            self.options.progress(min(max(frac, 0.0), 1.0), self.machine.phase.name)

    def _record(
        self, now: float, latest: StateSample, sample: StateSample | None, row: dict
    ) -> None:
        sent_mono = self.stream.sent_mono_s
        sent = self.stream.last_sent
        self.timing.cycles += 1
        phase = self.machine.phase
        plan = self.plan
        starts = (plan.start_s, plan.trajectory_t0_s) if plan else (math.nan, math.nan)
        row.update(state_columns(now, latest, phase, starts, self.hover, self.timesync))
        if sent_mono >= now and sent is not None:
            row.update(sent_columns(sent, sent_mono - now))
            if sample is not None:
                latency = sent_mono - sample.rx_mono_s
                row["latency_s"] = latency
                self.timing.add_state_cycle(latency, sent_mono - now)
        self.recorder.add(row)

    def _report(self, event: Event | None) -> bool:
        """``event`` (if any) to the phase machine; True if its table took it."""
        return event is not None and self.machine.handle(event)

    def result(self) -> FlightResult:
        """The result and the log so far (``meta.json``'s fields)."""
        status = self.machine
        columns = self.recorder.arrays()
        meta = {
            "vehicle": self.vehicle.name,
            "mission": self.mission.name,
            "controller": getattr(self.controller, "name", type(self.controller).__name__),
            "output": self.options.output,
            "rate_hz": self.options.rate_hz,
            "loop_rate_hz": 1.0 / self.period_s,
            "connect": self.link.spec.url,
            "autopilot": self.view.personality.name if self.view.personality else None,
            "signed": self.link.signed,
            "outcome": status.outcome,
            "exit_code": status.exit_code,
            "message": status.message,
            "faults": status.faults,
            "thrust_model": {
                "max_thrust_n": self.thrust_model.max_thrust_n if self.thrust_model else None,
            },
            "hover_thrust_norm": self.hover.hover_thrust if self.hover else None,
            "thrust_scale": self.hover.scale if self.hover else None,
            "state_source": self.states.source,
            "states_rejected": self.states.rejected,
            "states_repeated": self.states.repeats,
            "states_implausible": self.states.implausible,
            "link_latency_max_s": self.exchange.latency_max_s,
            "timing": self.timing.summary(),
            "link": dataclasses.asdict(self.link.stats),
            "trajectory_t0_vehicle_s": self.plan.trajectory_t0_s if self.plan else None,
            "trajectory_duration_s": self.plan.trajectory_duration_s if self.plan else None,
            "statustexts": list(self.view.texts),
        }
        meta.update(self.options.meta_extra)
        return FlightResult(status.exit_code, status.outcome, status.message, columns, meta)


__all__ = ["Flight", "FlightResult", "FlyOptions"]
