"""The flight's phase machine (mcopter_offboard/offboard/phase.py), row by row of its table."""

from __future__ import annotations

import pytest

from mcopter_offboard.offboard import errors
from mcopter_offboard.offboard.phase import (
    TABLE,
    TERMINAL,
    Action,
    Event,
    Events,
    Kind,
    Phase,
    PhaseMachine,
    transition,
)

ROWS = [(phase, kind, to, action) for phases, kind, to, action in TABLE for phase in phases]


def _event(kind: Kind, to: Phase | None) -> Event:
    return Event(kind, to=to if kind is Kind.PLAN else None, code=9, outcome="why", text="text")


@pytest.mark.parametrize(("phase", "kind", "to", "action"), ROWS)
def test_every_row_moves_to_its_phase_with_its_action(
    phase: Phase, kind: Kind, to: Phase | None, action: Action
) -> None:
    machine = PhaseMachine(phase=phase, phase_since_mono_s=-1.0)
    assert machine.handle(_event(kind, to))
    assert machine.phase == (phase if to is None else to)
    assert (machine.phase_since_mono_s == -1.0) == (machine.phase == phase)
    result = {
        Action.NONE: (0, "landed", ""),
        Action.STOP: (9, "why", "text"),
        Action.FIRST_FAULT: (9, "why", "text"),
        Action.UNLESS_WORSE: (9, "why", "text"),
        Action.HANDED: (5, "autopilot_land", "text: landing handed to the autopilot"),
        Action.NOTE: (0, "landed", "text"),
        Action.NOT_DISARMED: (7, "not_disarmed", "the vehicle did not confirm the disarm"),
    }[action]
    assert (machine.exit_code, machine.outcome, machine.message) == result


@pytest.mark.parametrize(("phase", "kind", "to", "action"), ROWS)
def test_a_result_already_set_is_kept_or_replaced_as_the_action_says(
    phase: Phase, kind: Kind, to: Phase | None, action: Action
) -> None:
    """An earlier result (exit 3, link lost): STOP and HANDED replace it, the others keep it."""
    machine = PhaseMachine(phase=phase, exit_code=3, outcome="link_lost", message="before")
    machine.handle(_event(kind, to))
    replaced = {Action.STOP: 9, Action.HANDED: 5}.get(action, 3)
    assert machine.exit_code == replaced
    if action is Action.NOTE:
        assert machine.message == "before; text"


def test_unless_worse_replaces_a_fault_landing_but_not_a_link_loss() -> None:
    landed = PhaseMachine(phase=Phase.BLIND_HOLD, exit_code=errors.EXIT_FAULT_LANDED)
    landed.handle(Event(Kind.FRESH, code=2, outcome="o", text="t"))
    assert (landed.phase, landed.exit_code) == (Phase.HOLD, 2)


def test_an_event_without_a_row_is_ignored() -> None:
    """Every (phase, kind) not in the table leaves phase, clock and result as they were."""
    covered = {(phase, kind) for phase, kind, _, _ in ROWS}
    ignored = 0
    for phase in Phase:
        for kind in Kind:
            if (phase, kind) in covered:
                continue
            machine = PhaseMachine(phase=phase, phase_since_mono_s=-1.0)
            assert not machine.handle(_event(kind, Phase.TRAJECTORY))
            assert (machine.phase, machine.phase_since_mono_s, machine.exit_code) == (
                phase,
                -1.0,
                errors.EXIT_OK,
            )
            assert machine.message == "" and machine.faults == []
            ignored += 1
    assert ignored > 200  # of 14 x 22; terminal phases take nothing
    for phase in TERMINAL:
        assert not any(transition(phase, _event(kind, None)) for kind in Kind if kind != Kind.PLAN)


def test_the_plan_moves_forward_only() -> None:
    """A plan phase backwards (TRAJECTORY -> TAKEOFF, LAND -> HOLD) is not in the table."""
    for now, back in ((Phase.TRAJECTORY, Phase.TAKEOFF), (Phase.LAND, Phase.HOLD)):
        assert transition(now, Event(Kind.PLAN, to=back)) is None
    assert transition(Phase.SETTLE, Event(Kind.PLAN, to=Phase.TRAJECTORY)) == (
        Phase.TRAJECTORY,
        Action.NONE,
    )


def test_a_nominal_flight_walks_the_table_and_events_agree_with_the_machine() -> None:
    """PRESTREAM -> ... -> DONE as ground, control step and disarm report it; a fault is
    noted in the faults list; the events' own phase is the machine's after each."""
    script = [
        Event(Kind.MODE_REQUESTED),
        Event(Kind.ARM_REQUESTED),
        Event(Kind.ARMED),
        Event(Kind.PLAN, to=Phase.SETTLE),
        Event(Kind.PLAN, to=Phase.TRAJECTORY),
        Event(Kind.FAULT, code=8, outcome="fault_tracking", text="t", fault="TRAJECTORY: x"),
        Event(Kind.PLAN, to=Phase.HOLD),
        Event(Kind.PLAN, to=Phase.FAULT_LAND),
        Event(Kind.TOUCHDOWN),
        Event(Kind.DISARMED),
    ]
    machine = PhaseMachine()
    events = Events(machine.phase)
    phases = []
    for event in script:
        events.add(event)
        machine.handle(event)
        assert events.phase == machine.phase
        phases.append(machine.phase)
    assert phases == [
        Phase.MODE, Phase.ARM, Phase.TAKEOFF, Phase.SETTLE, Phase.TRAJECTORY, Phase.TRAJECTORY,
        Phase.HOLD, Phase.FAULT_LAND, Phase.DISARM, Phase.DONE,
    ]  # fmt: skip
    assert (machine.exit_code, machine.outcome, machine.faults) == (
        8,
        "fault_tracking",
        ["TRAJECTORY: x"],
    )
    replay = PhaseMachine()
    replay.apply(events)
    assert (replay.phase, replay.exit_code) == (Phase.DONE, 8)
