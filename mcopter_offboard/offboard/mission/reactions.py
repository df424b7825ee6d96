"""What the flight does about a fault, a stale state, a lost link or a mode change.

The checks are :mod:`~mcopter_offboard.offboard.mission.safety`'s; the reactions (docs/offboard.md,
"Safety"):

- a fault during take-off, settle or trajectory: hold ``safety.hold_s`` where the vehicle
  is (inside the geofence by ``FENCE_MARGIN_M``), then land -> exit 4; tilt or rate beyond
  the limits for ``LIMIT_GRACE_S`` while already holding or landing, or the vehicle outside
  the geofence for ``GEOFENCE_GRACE_S`` while holding or landing: the autopilot lands;
- state stale in flight: BLIND_HOLD, open loop level at the last heading with the hover
  thrust estimate for ``BLIND_HOLD_S``; fresh again: hold, then land (exit 4); still
  stale, or an output the autopilot does not stabilise: the autopilot lands (exit 5);
- the autopilot lands: MAV_CMD_NAV_LAND (PX4) / LAND mode (ArduPilot), streaming stops,
  the command is repeated every ``LAND_RETRY_S`` until acknowledged and a HEARTBEAT shows
  the landing mode, the disarm is awaited up to ``land.timeout_s``;
- link silent for ``safety.link_timeout_s`` or closed: stop streaming (exit 3); in
  flight, the vehicle out of the offboard mode or disarmed: stop streaming (exit 6);
  no HEARTBEAT within ``NO_HEARTBEAT_AFTER_ARMING_S`` (5 s, of the wall and of the
  vehicle's clock) after arming: stop streaming
  (exit 6).

Positions are world ENU [m]; times are ``time.monotonic()`` [s] unless named vehicle time.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

from ...config.mission import MissionConfig
from ...control.interface import Controller, VehicleState
from .. import errors
from ..errors import Fault
from ..link.mav import mavlink
from ..output.setpoints import SetpointStream
from ..phase import AIRBORNE, IN_FLIGHT, LANDING, NOMINAL, TERMINAL, Event, Events, Kind, Phase
from ..vehicle.autopilot import ARDUPILOT_LAND, PX4
from ..vehicle.exchange import Exchange
from ..vehicle.state import StateSample
from ..vehicle.view import PendingCommand
from .plan import Plan, PlanPoint
from .safety import Checks, clamp_into_fence

FENCE_MARGIN_M = 0.2
LIMIT_GRACE_S = 0.5
BLIND_HOLD_S = 0.5
#: the first HEARTBEAT after the arming ACK must come within this long [s]: ArduPilot's
#: FS_GCS_TIMEOUT default, the silence after which a link counts as lost (a 1 Hz HEARTBEAT
#: on a link losing half its frames misses 3 in a row one time in 8)
NO_HEARTBEAT_AFTER_ARMING_S = 5.0
LAND_RETRY_S = 1.0
#: outside the geofence this long while holding or landing: the autopilot lands [s]
GEOFENCE_GRACE_S = 2.0


class Reactions:
    """The safety reactions of one flight: they change its plan, and report what happened
    as events (:class:`~..phase.Events`) for the flight's phase machine."""

    def __init__(
        self,
        exchange: Exchange,
        stream: SetpointStream,
        mission: MissionConfig,
        controller: Controller,
        echo: Callable[[str], None],
    ) -> None:
        self.exchange = exchange
        self.view = exchange.view
        self.stream = stream
        self.mission = mission
        self.controller = controller
        self.echo = echo
        self._heartbeats_at_arming = 0
        self._armed_vehicle_s = math.inf
        self._limit_since: float | None = None
        self._fence_since: float | None = None
        self._blind_since_mono: float | None = None
        self._land_deadline_mono = math.inf
        self._land_command: PendingCommand | None = None
        self._land_confirmed = False
        self._monitors_fired: set[str] = set()

    def armed_at(self, heartbeats: int, vehicle_s: float) -> None:
        """Arming was accepted with ``heartbeats`` HEARTBEATs counted: the next must confirm it."""
        self._heartbeats_at_arming = heartbeats
        self._armed_vehicle_s = vehicle_s

    # -- faults in flight -------------------------------------------------------------------
    def within_limits(self) -> None:
        """The state check found nothing: a tilt / rate / geofence grace period ends."""
        self._limit_since = None
        self._fence_since = None

    def respond(
        self, checks: Checks, st: VehicleState, plan: Plan, point: PlanPoint, events: Events
    ) -> PlanPoint:
        """What a sample's checks call for: the state's fault first (:meth:`react`), then, still
        airborne under our law, the monitor's (:meth:`monitor_fired`); the plan point to fly
        (re-planned if they re-planned)."""
        if checks.state is None:
            self.within_limits()
        elif self.react(checks.state, st, plan, events):
            point = self.replanned(st, plan, point.ref_lead_s, events)
        if events.phase not in AIRBORNE or checks.monitor is None:
            return point
        if self.monitor_fired(checks.monitor, st, plan, events):
            point = self.replanned(st, plan, point.ref_lead_s, events)
        return point

    def replanned(self, st: VehicleState, plan: Plan, lead_s: float, events: Events) -> PlanPoint:
        """The re-planned plan at the sample's vehicle time; its phase reported (``PLAN``)."""
        point = plan.at(st.t_s, lead_s)
        events.add(Event(Kind.PLAN, to=point.phase))
        return point

    def react(self, fault: Fault, st: VehicleState, plan: Plan, events: Events) -> bool:
        """Turn a fault into a hold-then-land; True if the plan changed (re-evaluate)."""
        phase = events.phase
        if phase in NOMINAL:
            self.hold_then_land(plan, st, self.mission.safety.hold_s, Phase.FAULT_LAND)
            events.add(self._fault_event(Kind.FAULT, fault, phase, f"{fault}: held, then landed"))
            self._limit_since = None
            return True
        if fault.kind == "controller":
            events.add(Event(Kind.NOTED, fault=self._noted(fault, phase)))
            return True  # caller resets and retries once, then hands over
        if fault.kind == "geofence":
            if self._fence_since is None:
                self._fence_since = st.t_s
            if st.t_s - self._fence_since > GEOFENCE_GRACE_S:
                events.add(Event(Kind.NOTED, fault=self._noted(fault, phase)))
                self.autopilot_land(
                    f"{fault} for {st.t_s - self._fence_since:.1f} s while {phase.name}", events
                )
            return False
        if fault.kind in ("tilt", "rate"):
            if self._limit_since is None:
                self._limit_since = st.t_s
            if st.t_s - self._limit_since > LIMIT_GRACE_S:
                self.autopilot_land(f"{fault} persists while holding/landing", events)
        return False

    def monitor_fired(self, fault: Fault, st: VehicleState, plan: Plan, events: Events) -> bool:
        """A flight-quality monitor (tracking, ground, latency, implausible) fired: on the
        mission as planned, hold then land (:meth:`react`); already holding or landing, the
        landing goes on, the fault is noted and its code kept (unless the result is already
        not 0). Each kind counts once. True if the plan changed."""
        if fault.kind in self._monitors_fired:
            return False
        self._monitors_fired.add(fault.kind)
        phase = events.phase
        if phase in NOMINAL:
            return self.react(fault, st, plan, events)
        events.add(self._fault_event(Kind.MONITOR, fault, phase, f"{fault} while {phase.name}"))
        return False

    def hold_then_land(self, plan: Plan, st: VehicleState, hold_s: float, landing: Phase) -> None:
        """Re-plan: hold where the vehicle is (kept inside the geofence), then land."""
        point = clamp_into_fence(st.p_enu, self.mission.safety.geofence, FENCE_MARGIN_M)
        plan.hold_then_land(st.t_s, point, hold_s, landing)

    def _fault_event(self, kind: Kind, fault: Fault, phase: Phase, text: str) -> Event:
        """A fault's own result (its exit code, ``fault_<kind>``, ``text``), noted."""
        return Event(
            kind,
            code=errors.fault_exit_code(fault.kind),
            outcome=f"fault_{fault.kind}",
            text=text,
            fault=self._noted(fault, phase),
        )

    def _noted(self, fault: Fault, phase: Phase) -> str:
        """The fault as the flight's list of faults holds it (echoed)."""
        text = f"{phase.name}: {fault}"
        self.echo(f"safety: {text}")
        return text

    # -- stale state ------------------------------------------------------------------------
    def enter_blind_hold(self, now: float, stale: Fault, events: Events) -> None:
        """State went stale in flight: level hold open loop (or the autopilot lands)."""
        events.add(Event(Kind.NOTED, fault=self._noted(stale, events.phase)))
        if not self.stream.stabilised:
            self.autopilot_land(
                f"{stale} (no open-loop hold with {self.stream.mode} output)", events
            )
            return
        self._blind_since_mono = now
        events.add(Event(Kind.STALE))
        self.stream.level_hold()

    def blind_cycle(
        self,
        now: float,
        stale: Fault | None,
        sample: StateSample | None,
        plan: Plan,
        events: Events,
    ) -> bool:
        """One BLIND_HOLD cycle; True if the state is fresh again and a hold-then-land is
        planned (the caller then runs the control step on ``sample``)."""
        if stale is None and sample is not None:
            st = sample.state
            self.echo("state is fresh again: holding, then landing")
            self.controller.reset()
            self.hold_then_land(plan, st, self.mission.safety.hold_s, Phase.FAULT_LAND)
            events.add(
                Event(
                    Kind.FRESH,
                    code=errors.EXIT_FAULT_LANDED,
                    outcome="fault_stale",
                    text="state went stale: held, then landed",
                )
            )
            return True
        if now - self._blind_since_mono > BLIND_HOLD_S:
            self.autopilot_land("state stayed stale", events)
            return False
        self.stream.level_hold()
        return False

    # -- the autopilot lands ----------------------------------------------------------------
    def autopilot_land(self, reason: str, events: Events) -> None:
        """Stop streaming and ask the autopilot to land with its own estimator."""
        self.echo(f"safety: {reason}: handing the landing to the autopilot")
        now = time.monotonic()
        self._send_land(now)
        self._land_deadline_mono = now + self.mission.land.timeout_s
        events.add(Event(Kind.AUTOPILOT_LANDS, text=reason))

    def _send_land(self, now: float) -> None:
        commander = self.exchange.commander
        if self.view.personality is PX4:
            nan = float("nan")
            self._land_command = commander.send(
                mavlink.MAV_CMD_NAV_LAND, 0.0, 0.0, 0.0, nan, nan, nan, nan, now_mono_s=now
            )
        else:
            self._land_command = commander.send(
                mavlink.MAV_CMD_DO_SET_MODE,
                float(mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED),
                float(ARDUPILOT_LAND),
                now_mono_s=now,
            )

    def autopilot_land_cycle(self, now: float) -> Event | None:
        """Confirm the autopilot's landing (ACK and a HEARTBEAT in its landing mode; else
        ask again every ``LAND_RETRY_S``), then wait for its disarm up to ``land.timeout_s``."""
        view = self.view
        if not view.armed:
            return Event(Kind.AUTOPILOT_DONE)
        if now > self._land_deadline_mono:
            return Event(
                Kind.AUTOPILOT_WAIT_OVER,
                text="the vehicle had not disarmed when we stopped waiting",
            )
        landing = view.personality.is_landing(view.custom_mode)
        if landing and not self._land_confirmed:
            self._land_confirmed = True
            self.echo(f"the autopilot confirms {view.mode_name}")
        pc = self._land_command
        if not landing and pc is not None and pc.done and now - pc.sent_mono_s >= LAND_RETRY_S:
            self._send_land(now)
        return None

    # -- link and vehicle -------------------------------------------------------------------
    def watch_link(self, now: float, phase: Phase) -> Event | None:
        """Stop streaming on a silent or closed link; in flight, watch mode and arming."""
        if phase in TERMINAL:
            return None
        link = self.exchange.link
        silent = now - self.view.last_message_mono_s
        if link.closed_by_peer or silent > self.mission.safety.link_timeout_s:
            why = "connection closed" if link.closed_by_peer else f"nothing for {silent:.1f} s"
            return Event(
                Kind.LINK_LOST,
                code=errors.EXIT_LINK_LOST,
                outcome="link_lost",
                text=f"link lost ({why}) in phase {phase.name}: setpoint streaming stopped, "
                "the autopilot's own failsafe is in charge",
            )
        return self._watch_vehicle_mode(phase)

    def _watch_vehicle_mode(self, phase: Phase) -> Event | None:
        """In flight, a mode change or a disarm not made by us ends offboard control.

        Mode switch and arming proceed on their COMMAND_ACK; the first HEARTBEAT after the
        arming ACK must then show the offboard mode and armed, as every later one."""
        view = self.view
        if phase not in IN_FLIGHT:
            return None
        if view.heartbeats <= self._heartbeats_at_arming:
            # on both clocks: a lockstep vehicle's 1 Hz HEARTBEAT follows its own clock,
            # which a lossy link slows down against the wall
            latest = self.exchange.states.latest
            vehicle_wait = latest.stamp_s - self._armed_vehicle_s if latest else math.inf
            wall_wait = time.monotonic() - view.last_heartbeat_mono_s
            if min(wall_wait, vehicle_wait) > NO_HEARTBEAT_AFTER_ARMING_S:
                return _offboard_lost("no_heartbeat", "no HEARTBEAT since arming")
            return None
        if not view.armed:
            if phase in LANDING:
                return Event(Kind.LANDING_DISARMED)  # the autopilot's landing detector
            return _offboard_lost("disarmed", "vehicle disarmed in flight: streaming stopped")
        if not view.in_offboard:
            return _offboard_lost(
                "mode_changed",
                f"vehicle left {view.personality.offboard_mode_name} for "
                f"{view.mode_name} (pilot or autopilot): streaming stopped",
            )
        return None


def _offboard_lost(outcome: str, text: str) -> Event:
    return Event(Kind.OFFBOARD_LOST, code=errors.EXIT_MODE_CHANGED, outcome=outcome, text=text)
