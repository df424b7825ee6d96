"""The control step of an airborne cycle on a fresh state sample (world ENU, body FLU, SI).

One sample goes down once, each room entered once on the nominal path:

1. the :class:`~.plan.Plan` at the state's vehicle time (:meth:`~.plan.Plan.at`: phase,
   reference, segment start); before the plan starts (the autopilot's arming delay and
   spool-up): idle setpoints;
2. in a landing phase, touchdown detection (below ``land.touchdown_height_m`` above the
   take-off point and slower than ``land.touchdown_speed_m_s`` vertically, or the
   autopilot's landed state, for ``land.touchdown_s``: reported, the loop disarms; none
   ``land.timeout_s`` into the current landing segment, or the vehicle
   ``land.max_height_error_m`` above the descent reference and not descending for
   ``NOT_DESCENDING_GRACE_S``: the autopilot lands); until lift-off (``LIFTOFF_HEIGHT_M``
   above the take-off point, or the autopilot's landed state IN_AIR) the law is reset every
   step: nothing winds up on the ground;
3. the checks (:meth:`~.safety.SafetyMonitor.check_sample`: tilt / rate / geofence, then
   the flight-quality monitors, judged in the phase the sample started in);
4. the reactions (:meth:`~.reactions.Reactions.respond`: on the mission as planned, hold
   then land; the re-planned reference comes back from them);
5. the control law (on an exception or a non-finite setpoint: reset, hold-then-land and
   one retry, then the autopilot lands);
6. the output: thrust [N] (the law's collective thrust for an output the autopilot
   stabilises, what the rotor allocation leaves for the actuator outputs) clipped by
   :class:`~..output.limits.OutputLimits` (a persistent clip re-plans from the next sample)
   and corrected by the hover-thrust estimate -> the setpoint sent.

What happens on the way (the plan's phase, faults, hand-overs) is reported as events
(:class:`~..phase.Events`); the flight's phase machine applies them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ...config.mission import MissionConfig
from ...control.interface import Controller, Reference, Setpoint, VehicleState
from ...frames import yaw_enu
from ..errors import Fault
from ..output.limits import OutputLimits
from ..output.setpoints import SetpointStream
from ..output.thrust import HoverThrustEstimator
from ..phase import AIRBORNE, LANDING, Event, Events, Kind
from ..vehicle.state import StateSample, level_attitude, tilt_cos
from ..vehicle.view import VehicleView
from .plan import Plan, PlanPoint
from .reactions import Reactions
from .safety import SafetyMonitor
from .support import LOW_THRUST_WEIGHT_FRACTION, SUPPORTED_S, SupportEvidence

#: height above the take-off point from which the hover-thrust estimator learns [m]
HOVER_LEARN_HEIGHT_M = 0.15
#: above the descent reference by ``land.max_height_error_m`` and not descending this
#: long: the autopilot lands [s]
NOT_DESCENDING_GRACE_S = 2.0
#: height above the take-off point that counts as lift-off [m]
LIFTOFF_HEIGHT_M = 0.05
#: a support run (:mod:`.support`) defers the not-descending hand-over while it is shorter
#: than this [s]: long enough to complete (``SUPPORTED_S``), not for ever
SUPPORT_DEFER_S = SUPPORTED_S + 1.0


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
        limits: OutputLimits,
        hover: HoverThrustEstimator,
        stream: SetpointStream,
        reactions: Reactions,
        view: VehicleView,
        echo: Callable[[str], None],
        hover_correction: bool,
        feedforward_lead_s: float = 0.0,
        support: SupportEvidence | None = None,
    ) -> None:
        """``feedforward_lead_s``: the reference's acceleration is taken this far ahead
        (the autopilot's attitude lag, for the outputs it stabilises) [s]; ``support``: the
        accelerometer's touchdown evidence (shared with the disarm, :mod:`.ground`)."""
        self.mission = mission
        self.controller = controller
        self.safety = safety
        self.limits = limits
        self.hover = hover
        self.stream = stream
        self.reactions = reactions
        self.view = view
        self.echo = echo
        self.hover_correction = hover_correction
        self.feedforward_lead_s = feedforward_lead_s
        self._last_thrust_n = 0.0  # the law's [N]
        self._last_sent_n = 0.0  # after the hover-thrust correction [N]
        self._touchdown_since: float | None = None
        self._lifted_off = False
        self._high_since: float | None = None
        self.support = support if support is not None else SupportEvidence()
        #: how touchdown was detected (meta.json ``touchdown``), "" before
        self.touchdown_by = ""

    def run(self, sample: StateSample, plan: Plan, events: Events) -> StepResult:
        """One step on ``sample``: what was sent, and whether the vehicle touched down; what
        happened on the way (the plan's phase, faults, a hand-over) goes into ``events``.

        The sample goes down once: the plan, the landing's end, the checks, the reactions
        (which re-plan if they must), the law, the thrust, the stream."""
        st = sample.state
        point = plan.at(st.t_s, self.feedforward_lead_s)
        if st.t_s < point.takeoff_s:  # the motors are not producing thrust yet (arming delay)
            self.stream.idle()
            return NOTHING_SENT
        events.add(Event(Kind.PLAN, to=point.phase))
        if point.phase in LANDING:
            ended = self._landing_end(st, plan.ground_enu[2], point, events)
            if ended is not None:
                return ended
        if not self._lifted_off:
            self._lifted_off = self._lift_off(st, plan.ground_enu[2], point.takeoff_s)
        checks = self.safety.check_sample(
            st,
            reanchored=sample.reanchored,
            phase=point.phase,
            ref_p_enu=point.ref.p_enu,
            ground_z_m=float(plan.ground_enu[2]),
            lifted_off=self._lifted_off,
            latency_s=self.reactions.exchange.link_latency_s(),
        )
        point = self.reactions.respond(checks, st, plan, point, events)
        if events.phase not in AIRBORNE:
            return NOTHING_SENT
        used = self._run_controller(st, point.ref, plan, events)
        if used is None:
            return NOTHING_SENT
        sp, ref, thrust, thrust_fault = used
        if thrust_fault is not None:  # the re-plan flies from the next sample
            self.reactions.react(thrust_fault, st, plan, events)
        self._hover_update(st, plan)
        cmd = self.hover.corrected_thrust_n(thrust) if self.hover_correction else thrust
        self._last_thrust_n, self._last_sent_n = thrust, cmd
        if not self._lifted_off and self.stream.mode == "rates":
            sp = on_the_ground(sp, st.q_enu_flu)
        self.stream.setpoint(sp, cmd, st.q_enu_flu)
        return StepResult(Commanded(ref, sp, cmd))

    def _run_controller(
        self, st: VehicleState, ref: Reference, plan: Plan, events: Events
    ) -> tuple[Setpoint, Reference, float, Fault | None] | None:
        """The law's setpoint, the reference it tracked, the thrust [N] to send and a thrust
        fault (:class:`~..output.limits.OutputLimits`); on an exception or NaN: reset,
        hold/land (a new reference), and try once more."""
        for attempt in range(2):
            try:
                sp = self.controller.update(st, ref)
                demand = sp.demanded_thrust_n if self.stream.stabilised else sp.thrust_n
                thrust, fault = self.limits.check(sp, demand, st.t_s)
                if fault is None or fault.kind != "controller":
                    return sp, ref, thrust, fault
                problem = fault.detail
            except Exception as exc:  # a controller fault is a safety event, not a crash
                problem = f"{type(exc).__name__}: {exc}"
            fault = Fault("controller", problem)
            if attempt == 1 or not self.reactions.react(fault, st, plan, events):
                self.reactions.autopilot_land(f"controller fault after reset: {problem}", events)
                return None
            self.controller.reset()
            ref = self.reactions.replanned(st, plan, self.feedforward_lead_s, events).ref
        return None

    def _lift_off(self, st: VehicleState, ground_z_m: float, takeoff_s: float) -> bool:
        """Whether the vehicle has left the ground (``ground_z_m``: the take-off point's height,
        ``takeoff_s``: when the climb started); until it has, the law restarts from its
        initial state every step, so that no integral winds up against the ground."""
        height = st.p_enu[2] - ground_z_m
        if height > LIFTOFF_HEIGHT_M or self.view.in_air:
            self.echo(f"lift-off at {st.t_s - takeoff_s:.2f} s after the take-off start")
            return True
        self.controller.reset()
        return False

    def _hover_update(self, st: VehicleState, plan: Plan) -> None:
        airborne = st.p_enu[2] - plan.ground_enu[2] > HOVER_LEARN_HEIGHT_M
        self.hover.update(
            st.t_s, float(st.v_enu[2]), self._last_sent_n, tilt_cos(st.q_enu_flu), airborne
        )

    def _landing_end(
        self, st: VehicleState, ground_z_m: float, point: PlanPoint, events: Events
    ) -> StepResult | None:
        """TOUCHDOWN for long enough, NOTHING_SENT if never detected in time (the autopilot
        lands), else None (the landing goes on); heights above ``ground_z_m``, the take-off
        point's."""
        land = self.mission.land
        height = st.p_enu[2] - ground_z_m
        above = st.p_enu[2] - point.ref.p_enu[2]
        weight_n = self.hover.mass_kg * self.hover.g
        # the law's thrust and the one sent differ by the hover-thrust scale, which a hard
        # touchdown can upset (2.27 seen on SIH): the larger of the two must be low
        thrust_n = max(self._last_thrust_n, self._last_sent_n)
        low = thrust_n <= LOW_THRUST_WEIGHT_FRACTION * weight_n
        on_bottom = point.ref.p_enu[2] <= ground_z_m  # the descent reference is down
        self.support.observe(self.view, low_thrust=low and on_bottom, v_up_m_s=float(st.v_enu[2]))
        gathering = 0.0 < self.support.run_s < SUPPORT_DEFER_S
        if above <= land.max_height_error_m or st.v_enu[2] < 0.0:
            self._high_since = None
        elif self._high_since is None:
            self._high_since = st.t_s
        elif st.t_s - self._high_since > NOT_DESCENDING_GRACE_S and not gathering:
            self.reactions.autopilot_land(
                f"not descending: {above:.2f} m above the descent reference (limit "
                f"{land.max_height_error_m:g} m) for {st.t_s - self._high_since:.1f} s",
                events,
            )
            return NOTHING_SENT
        if self.support.held_s() >= SUPPORTED_S:
            return self._touchdown(
                "support", f"{self.support.describe()}; height estimate {height:.2f} m"
            )
        down = height < land.touchdown_height_m and abs(st.v_enu[2]) < land.touchdown_speed_m_s
        if down or self.view.on_ground:
            if self._touchdown_since is None:
                self._touchdown_since = st.t_s
        else:
            self._touchdown_since = None
        if self._touchdown_since is None or st.t_s - self._touchdown_since < land.touchdown_s:
            if point.segment_t0_s + land.timeout_s < st.t_s:
                self.reactions.autopilot_land("touchdown not detected in time", events)
                return NOTHING_SENT
            return None
        by = "height" if down else "land detector"
        return self._touchdown(by, f"height {height:.3f} m")

    def _touchdown(self, by: str, detail: str) -> StepResult:
        self.touchdown_by = by
        self.echo(f"touchdown ({by}: {detail}): disarming")
        return TOUCHDOWN


def on_the_ground(sp: Setpoint, q_enu_flu: np.ndarray) -> Setpoint:
    """``sp`` with its attitude level at the measured heading and no body-rate feedforward:
    what the rates form asks before lift-off (the law's thrust is kept). Rates asked of a
    vehicle the ground holds wind PX4's rate loop into the allocator, which lowers the
    collective: 2 of 6 simulated PX4 rates take-offs never left the ground with 1-4.4 rad/s
    asked (docs/firmware.md)."""
    return replace(sp, q_enu_flu_d=level_attitude(float(yaw_enu(q_enu_flu))), w_flu_d=np.zeros(3))
