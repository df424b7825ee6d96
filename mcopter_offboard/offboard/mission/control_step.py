"""The control step of an airborne cycle on a fresh state sample (world ENU, body FLU, SI).

Before the plan starts (the autopilot's arming delay and spool-up): idle setpoints. Until
lift-off (``LIFTOFF_HEIGHT_M`` above the take-off point, or the autopilot's landed state
IN_AIR) the law is reset every step: nothing winds up on the ground. Then: phase and
reference from the :class:`~.plan.Plan` at the state's vehicle time -> in a landing phase,
touchdown detection (below ``land.touchdown_height_m`` above the take-off point and slower
than ``land.touchdown_speed_m_s`` vertically, or the autopilot's landed state, for
``land.touchdown_s``: reported, the loop disarms; none ``land.timeout_s`` into the current
landing segment, or the vehicle ``land.max_height_error_m`` above the descent reference and
not descending for ``NOT_DESCENDING_GRACE_S``: the autopilot lands) -> tilt / rate /
geofence check -> the flight-quality monitors (tracking error after lift-off, ground
proximity while settling or on the trajectory, link latency, an implausible state
re-anchored: on the mission as planned, hold then land) -> the control law (on an
exception or a non-finite setpoint: reset, hold-then-land and one retry, then the
autopilot lands) -> thrust [N] (the law's collective
thrust for an output the autopilot stabilises, what the rotor allocation leaves for the
actuator outputs) clipped by the safety monitor and corrected by the hover-thrust estimate
-> the setpoint sent.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from ...config.mission import MissionConfig
from ...control.interface import Controller, Reference, Setpoint, VehicleState
from ..output.setpoints import SetpointStream
from ..output.thrust import HoverThrustEstimator
from ..phase import AIRBORNE, LANDING, NOMINAL, Event, Events, Kind, Phase
from ..vehicle.state import StateSample, tilt_cos
from ..vehicle.view import VehicleView
from .plan import Plan
from .reactions import Reactions
from .safety import Fault, SafetyMonitor, setpoint_is_finite

#: height above the take-off point from which the hover-thrust estimator learns [m]
HOVER_LEARN_HEIGHT_M = 0.15
#: above the descent reference by ``land.max_height_error_m`` and not descending this
#: long: the autopilot lands [s]
NOT_DESCENDING_GRACE_S = 2.0
#: height above the take-off point that counts as lift-off [m]
LIFTOFF_HEIGHT_M = 0.05


@dataclass(frozen=True, slots=True)
class Commanded:
    """What a control step sent: the reference tracked, the law's setpoint, and the thrust
    [N] sent (after safety clipping and, with ``autopilot.hover_correction``, the hover-thrust
    correction; logged as ``out_thrust_n``)."""

    ref: Reference
    sp: Setpoint
    thrust_n: float


@dataclass(frozen=True, slots=True)
class StepResult:
    """What a control step did: what it sent (None: no setpoint of the law), touchdown."""

    sent: Commanded | None = None
    #: touchdown detected for long enough: the vehicle is to be disarmed
    touchdown: bool = False


NOTHING_SENT = StepResult()
TOUCHDOWN = StepResult(touchdown=True)


class ControlStep:
    """Runs the control law of one flight on each fresh airborne sample."""

    def __init__(
        self,
        *,
        mission: MissionConfig,
        controller: Controller,
        safety: SafetyMonitor,
        hover: HoverThrustEstimator,
        stream: SetpointStream,
        reactions: Reactions,
        view: VehicleView,
        echo: Callable[[str], None],
        hover_correction: bool,
        feedforward_lead_s: float = 0.0,
    ) -> None:
        """``feedforward_lead_s``: the reference's acceleration is taken this far ahead
        (the autopilot's attitude lag, for the outputs it stabilises) [s]."""
        self.mission = mission
        self.controller = controller
        self.safety = safety
        self.hover = hover
        self.stream = stream
        self.reactions = reactions
        self.view = view
        self.echo = echo
        self.hover_correction = hover_correction
        self.feedforward_lead_s = feedforward_lead_s
        self._last_thrust_n = 0.0
        self._touchdown_since: float | None = None
        self._lifted_off = False
        self._high_since: float | None = None

    def run(self, sample: StateSample, plan: Plan, events: Events) -> StepResult:
        """One step on ``sample``: what was sent, and whether the vehicle touched down; what
        happened on the way (the plan's phase, faults, a hand-over) goes into ``events``."""
        st = sample.state
        if st.t_s < plan.start_s:  # the motors are not producing thrust yet (arming delay)
            self.stream.idle()
            return NOTHING_SENT
        ref = self._reference(st, plan, events)
        if events.phase in LANDING:
            ended = self._landing_end(st, plan, events)
            if ended is not None:
                return ended
        fault = self.safety.check_state(st)
        if fault is None:
            self.reactions.within_limits()
        elif self.reactions.react(fault, st, plan, events):
            ref = self._reference(st, plan, events)
        if events.phase not in AIRBORNE:
            return NOTHING_SENT
        if not self._lifted_off:
            self._lifted_off = self._lift_off(st, plan)
        monitor = self._monitor(sample, ref, plan, events.phase)
        if monitor is not None and self.reactions.monitor_fired(monitor, st, plan, events):
            ref = self._reference(st, plan, events)
        used = self._run_controller(st, ref, plan, events)
        if used is None:
            return NOTHING_SENT
        sp, ref = used
        demand = sp.demanded_thrust_n if self.stream.stabilised else sp.thrust_n
        thrust, thrust_fault = self.safety.limit_thrust(demand, st.t_s)
        if thrust_fault is not None:
            self.reactions.react(thrust_fault, st, plan, events)
        self._hover_update(st, plan)
        cmd = self.hover.corrected_thrust_n(thrust) if self.hover_correction else thrust
        self._last_thrust_n = thrust
        self.stream.setpoint(sp, cmd, st.q_enu_flu)
        return StepResult(Commanded(ref, sp, cmd))

    def _reference(self, st: VehicleState, plan: Plan, events: Events) -> Reference:
        """The plan's reference at the state's vehicle time; its phase reported (``PLAN``)."""
        phase, ref = plan.reference(st.t_s, self.feedforward_lead_s)
        events.add(Event(Kind.PLAN, to=phase))
        return ref

    def _monitor(
        self, sample: StateSample, ref: Reference, plan: Plan, phase: Phase
    ) -> Fault | None:
        """The flight-quality monitors (:mod:`.safety`): an implausible state accepted as the
        new reference, tracking error, ground proximity, link latency."""
        st = sample.state
        if sample.reanchored:
            return Fault("implausible", sample.reanchored)
        fault = None
        if phase in NOMINAL and self._lifted_off:
            fault = self.safety.check_tracking(st, ref.p_enu)
        else:
            self.safety.tracking_off()
        if fault is None and phase in (Phase.SETTLE, Phase.TRAJECTORY):
            ground_z = plan.ground_enu[2]
            fault = self.safety.check_ground(st.p_enu[2] - ground_z, ref.p_enu[2] - ground_z)
        if fault is None:
            fault = self.safety.check_latency(self.reactions.exchange.link_latency_s())
        return fault

    def _run_controller(
        self, st: VehicleState, ref: Reference, plan: Plan, events: Events
    ) -> tuple[Setpoint, Reference] | None:
        """The law's setpoint and the reference it tracked; on an exception or NaN: reset,
        hold/land (a new reference), and try once more."""
        for attempt in range(2):
            try:
                sp = self.controller.update(st, ref)
                if setpoint_is_finite(sp):
                    return sp, ref
                problem = "non-finite setpoint"
            except Exception as exc:  # a controller fault is a safety event, not a crash
                problem = f"{type(exc).__name__}: {exc}"
            fault = Fault("controller", problem)
            if attempt == 1 or not self.reactions.react(fault, st, plan, events):
                self.reactions.autopilot_land(f"controller fault after reset: {problem}", events)
                return None
            self.controller.reset()
            ref = self._reference(st, plan, events)
        return None

    def _lift_off(self, st: VehicleState, plan: Plan) -> bool:
        """Whether the vehicle has left the ground; until it has, the law restarts from its
        initial state every step, so that no integral winds up against the ground."""
        height = st.p_enu[2] - plan.ground_enu[2]
        if height > LIFTOFF_HEIGHT_M or self.view.in_air:
            self.echo(f"lift-off at {st.t_s - plan.start_s:.2f} s after the take-off start")
            return True
        self.controller.reset()
        return False

    def _hover_update(self, st: VehicleState, plan: Plan) -> None:
        airborne = st.p_enu[2] - plan.ground_enu[2] > HOVER_LEARN_HEIGHT_M
        self.hover.update(
            st.t_s, float(st.v_enu[2]), self._last_thrust_n, tilt_cos(st.q_enu_flu), airborne
        )

    def _landing_end(self, st: VehicleState, plan: Plan, events: Events) -> StepResult | None:
        """TOUCHDOWN for long enough, NOTHING_SENT if never detected in time (the autopilot
        lands), else None (the landing goes on)."""
        land = self.mission.land
        height = st.p_enu[2] - plan.ground_enu[2]
        above = st.p_enu[2] - plan.reference(st.t_s)[1].p_enu[2]
        if above <= land.max_height_error_m or st.v_enu[2] < 0.0:
            self._high_since = None
        elif self._high_since is None:
            self._high_since = st.t_s
        elif st.t_s - self._high_since > NOT_DESCENDING_GRACE_S:
            self.reactions.autopilot_land(
                f"not descending: {above:.2f} m above the descent reference (limit "
                f"{land.max_height_error_m:g} m) for {st.t_s - self._high_since:.1f} s",
                events,
            )
            return NOTHING_SENT
        down = height < land.touchdown_height_m and abs(st.v_enu[2]) < land.touchdown_speed_m_s
        if down or self.view.on_ground:
            if self._touchdown_since is None:
                self._touchdown_since = st.t_s
        else:
            self._touchdown_since = None
        if self._touchdown_since is None or st.t_s - self._touchdown_since < land.touchdown_s:
            if plan.segment_at(st.t_s).t0_s + land.timeout_s < st.t_s:
                self.reactions.autopilot_land("touchdown not detected in time", events)
                return NOTHING_SENT
            return None
        self.echo(f"touchdown at height {height:.3f} m: disarming")
        return TOUCHDOWN
