"""The phases of a flight and the one object that owns them: :class:`PhaseMachine`.

The rooms of a flight (mission/ground.py, mission/control_step.py, mission/reactions.py,
mission/flight.py) never write the phase or the result: they report what happened as
:class:`Event` s, and the machine moves by :data:`TABLE`, one row (from phases, event kind,
next phase, action on the result) per transition. An event without a row for the current
phase is ignored (:meth:`PhaseMachine.handle` returns False). The value of a :class:`Phase`
is what the flight log's ``phase`` column holds; times are ``time.monotonic()`` [s].
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from enum import Enum, IntEnum, auto

from . import errors


class Phase(IntEnum):
    """Flight phases; the value is what the log's ``phase`` column holds."""

    PRESTREAM = 0
    MODE = 1
    ARM = 2
    TAKEOFF = 3
    SETTLE = 4
    TRAJECTORY = 5
    LAND = 6
    DISARM = 7
    DONE = 8
    HOLD = 10
    FAULT_LAND = 11
    BLIND_HOLD = 12
    AUTOPILOT_LAND = 13
    STOPPED = 14


#: on the ground before take-off
GROUND = frozenset({Phase.PRESTREAM, Phase.MODE, Phase.ARM})
#: the mission as planned (a fault here: hold, then land)
NOMINAL = frozenset({Phase.TAKEOFF, Phase.SETTLE, Phase.TRAJECTORY})
#: airborne under our control law, not yet landing (an interrupt: hold, then land)
AIRBORNE_NOT_LANDING = NOMINAL | {Phase.HOLD}
#: our control law lands
LANDING = frozenset({Phase.LAND, Phase.FAULT_LAND})
#: our control law flies the vehicle
AIRBORNE = AIRBORNE_NOT_LANDING | LANDING
#: in flight with setpoints of ours (closed loop, or open loop without state)
IN_FLIGHT = AIRBORNE | {Phase.BLIND_HOLD}
#: setpoints are streamed every cycle
STREAMING = GROUND | IN_FLIGHT | {Phase.DISARM}
#: the loop ends
TERMINAL = frozenset({Phase.DONE, Phase.STOPPED})


class Kind(Enum):
    """What happened, as the rooms of the flight report it (:class:`Event`)."""

    MODE_REQUESTED = auto()  #: pre-stream over: DO_SET_MODE (OFFBOARD / GUIDED_NOGPS) sent
    ARM_REQUESTED = auto()  #: the mode is on: the arming command sent
    ARMED = auto()  #: the arming COMMAND_ACK accepted: take off
    ABORTED = auto()  #: the flight is called off on the ground, disarmed: stop
    ABORTED_ARMED = auto()  #: the flight is called off on the ground, armed: disarm first
    PLAN = auto()  #: the plan's segment at the state's vehicle time (``Event.to``)
    FAULT = auto()  #: a fault on the mission as planned: held, then landed (re-planned)
    NOTED = auto()  #: a fault noted, the flight goes on (its reaction is another event)
    MONITOR = auto()  #: a flight-quality monitor fired while holding or landing
    STALE = auto()  #: the state went stale in flight: open-loop level hold
    FRESH = auto()  #: the state is fresh again: hold, then land
    AUTOPILOT_LANDS = auto()  #: the landing is handed to the autopilot
    AUTOPILOT_DONE = auto()  #: the autopilot landed and disarmed
    AUTOPILOT_WAIT_OVER = auto()  #: the autopilot had not disarmed when we stopped waiting
    TOUCHDOWN = auto()  #: our landing touched down: disarm
    DISARMED = auto()  #: the disarm is confirmed
    DISARM_UNCONFIRMED = auto()  #: no confirmation of the disarm in time
    LANDING_DISARMED = auto()  #: the autopilot's land detector disarmed during our landing
    LINK_LOST = auto()  #: the link went silent or was closed
    OFFBOARD_LOST = auto()  #: in flight: the mode left, a disarm not ours, no HEARTBEAT
    INTERRUPTED = auto()  #: SIGINT / SIGTERM in the air or after (the landing goes on)
    STOP = auto()  #: a second signal: streaming stops at once


class Action(Enum):
    """What a transition does to the flight's result (exit code, outcome, message)."""

    NONE = auto()
    #: this result, whatever it was
    STOP = auto()
    #: this result if it is still 0 (the first fault's result is kept)
    FIRST_FAULT = auto()
    #: this result unless an earlier one is worse than a fault landing (exit 0 or 4)
    UNLESS_WORSE = auto()
    #: exit 5 (the autopilot lands), the message ``<text>: landing handed to the autopilot``
    HANDED = auto()
    #: the text appended to the message ("; " between notes)
    NOTE = auto()
    #: the disarm was never confirmed: noted; exit 7 if the result is still 0
    NOT_DISARMED = auto()


@dataclass(frozen=True, slots=True)
class Event:
    """One thing that happened: its kind, the plan's phase (``PLAN``), the result it asks for
    (exit ``code``, ``outcome`` word, ``text``) and a fault to note (``fault``, as
    ``"<PHASE>: <kind>: <detail>"``)."""

    kind: Kind
    to: Phase | None = None
    code: int = errors.EXIT_OK
    outcome: str = ""
    text: str = ""
    fault: str = ""


_ANY = frozenset(Phase) - TERMINAL
_LANDING_OR_HOLD = AIRBORNE - NOMINAL

#: (from phases, kind, next phase (None: stays), action): every transition of a flight.
#: ``PLAN`` rows name the plan phase they accept; any other (phase, kind) is ignored.
TABLE: tuple[tuple[frozenset[Phase], Kind, Phase | None, Action], ...] = (
    # on the ground (mission/ground.py)
    (frozenset({Phase.PRESTREAM}), Kind.MODE_REQUESTED, Phase.MODE, Action.NONE),
    (frozenset({Phase.PRESTREAM, Phase.MODE}), Kind.ARM_REQUESTED, Phase.ARM, Action.NONE),
    (frozenset({Phase.ARM}), Kind.ARMED, Phase.TAKEOFF, Action.NONE),
    (GROUND, Kind.ABORTED, Phase.STOPPED, Action.STOP),
    (GROUND, Kind.ABORTED_ARMED, Phase.DISARM, Action.UNLESS_WORSE),
    # the plan's segments, forward only (mission/control_step.py)
    (frozenset({Phase.TAKEOFF}), Kind.PLAN, Phase.TAKEOFF, Action.NONE),
    (frozenset({Phase.TAKEOFF, Phase.SETTLE}), Kind.PLAN, Phase.SETTLE, Action.NONE),
    (NOMINAL, Kind.PLAN, Phase.TRAJECTORY, Action.NONE),
    (NOMINAL | {Phase.HOLD}, Kind.PLAN, Phase.HOLD, Action.NONE),
    (AIRBORNE - {Phase.FAULT_LAND}, Kind.PLAN, Phase.LAND, Action.NONE),
    (AIRBORNE - {Phase.LAND}, Kind.PLAN, Phase.FAULT_LAND, Action.NONE),
    # faults and monitors (mission/reactions.py)
    (NOMINAL, Kind.FAULT, None, Action.FIRST_FAULT),
    (IN_FLIGHT, Kind.NOTED, None, Action.NONE),
    (_LANDING_OR_HOLD, Kind.MONITOR, None, Action.FIRST_FAULT),
    (AIRBORNE, Kind.STALE, Phase.BLIND_HOLD, Action.NONE),
    (frozenset({Phase.BLIND_HOLD}), Kind.FRESH, Phase.HOLD, Action.UNLESS_WORSE),
    (IN_FLIGHT, Kind.AUTOPILOT_LANDS, Phase.AUTOPILOT_LAND, Action.HANDED),
    (frozenset({Phase.AUTOPILOT_LAND}), Kind.AUTOPILOT_DONE, Phase.DONE, Action.NONE),
    (frozenset({Phase.AUTOPILOT_LAND}), Kind.AUTOPILOT_WAIT_OVER, Phase.DONE, Action.NOTE),
    # touchdown and the disarm (mission/ground.py)
    (LANDING, Kind.TOUCHDOWN, Phase.DISARM, Action.NONE),
    (frozenset({Phase.DISARM}), Kind.DISARMED, Phase.DONE, Action.NONE),
    (frozenset({Phase.DISARM}), Kind.DISARM_UNCONFIRMED, Phase.DONE, Action.NOT_DISARMED),
    # the link, the vehicle, the operator (mission/reactions.py, mission/flight.py)
    (LANDING, Kind.LANDING_DISARMED, Phase.DONE, Action.NONE),
    (_ANY, Kind.LINK_LOST, Phase.STOPPED, Action.STOP),
    (IN_FLIGHT, Kind.OFFBOARD_LOST, Phase.STOPPED, Action.STOP),
    (_ANY - GROUND, Kind.INTERRUPTED, None, Action.UNLESS_WORSE),
    (_ANY, Kind.STOP, Phase.STOPPED, Action.STOP),
)


def _index() -> dict[tuple[Phase, Kind, Phase | None], tuple[Phase, Action]]:
    index: dict[tuple[Phase, Kind, Phase | None], tuple[Phase, Action]] = {}
    for phases, kind, to, action in TABLE:
        for phase in phases:
            key = (phase, kind, to if kind is Kind.PLAN else None)
            if key in index:
                raise ValueError(f"two rows for {phase.name}, {kind.name}")
            index[key] = (phase if to is None else to, action)
    return index


_TRANSITIONS = _index()


def transition(phase: Phase, event: Event) -> tuple[Phase, Action] | None:
    """The next phase and the action of ``event`` in ``phase``; None: not in the table
    (the event is ignored)."""
    return _TRANSITIONS.get((phase, event.kind, event.to if event.kind is Kind.PLAN else None))


class Events:
    """What the rooms of the flight report during one call: they add :class:`Event` s here
    (and read :attr:`phase`, the phase the events lead to by :data:`TABLE`); the flight
    hands them to its :class:`PhaseMachine`."""

    def __init__(self, phase: Phase) -> None:
        self.phase = phase
        self.items: list[Event] = []

    def add(self, event: Event) -> None:
        self.items.append(event)
        step = transition(self.phase, event)
        if step is not None:
            self.phase = step[0]


@dataclass
class PhaseMachine:
    """The one owner of a flight's phase (and since when, ``time.monotonic()`` [s]), its
    result so far and the faults noted; changed only by :meth:`apply` through :data:`TABLE`.
    An event the table has no row for in the current phase is ignored (False)."""

    phase: Phase = Phase.PRESTREAM
    phase_since_mono_s: float = 0.0
    exit_code: int = errors.EXIT_OK
    outcome: str = "landed"
    message: str = ""
    faults: list[str] = field(default_factory=list)

    def start_streaming(self, now_mono_s: float) -> None:
        """Setpoint streaming starts in PRESTREAM: its clock starts now."""
        self.phase, self.phase_since_mono_s = Phase.PRESTREAM, now_mono_s

    def apply(self, events: Events) -> Phase:
        """Every event of ``events`` in order; the phase they lead to."""
        for event in events.items:
            self.handle(event)
        return self.phase

    def handle(self, event: Event) -> bool:
        """One event: its row's action on the result, then its next phase (the clock restarts
        only on a new phase). False if the table has no row for it here (nothing changes)."""
        step = transition(self.phase, event)
        if step is None:
            return False
        nxt, action = step
        if event.fault:
            self.faults.append(event.fault)
        self._act(action, event)
        if nxt != self.phase:
            self.phase, self.phase_since_mono_s = nxt, time.monotonic()
        return True

    def _act(self, action: Action, event: Event) -> None:
        ok = self.exit_code == errors.EXIT_OK
        if (
            action is Action.STOP
            or (action is Action.FIRST_FAULT and ok)
            or (
                action is Action.UNLESS_WORSE and (ok or self.exit_code == errors.EXIT_FAULT_LANDED)
            )
        ):
            self.exit_code, self.outcome, self.message = event.code, event.outcome, event.text
        elif action is Action.HANDED:
            self.exit_code, self.outcome = errors.EXIT_AUTOPILOT_LAND, "autopilot_land"
            self.message = f"{event.text}: landing handed to the autopilot"
        elif action is Action.NOTE:
            self._note(event.text)
        elif action is Action.NOT_DISARMED:
            self._note("the vehicle did not confirm the disarm")
            if ok:
                self.exit_code, self.outcome = errors.EXIT_NOT_DISARMED, "not_disarmed"

    def _note(self, text: str) -> None:
        self.message = f"{self.message}; {text}" if self.message else text
