"""SIGINT in every phase of a flight: the vehicle ends on the ground, disarmed, exit 130.

Flown against the scripted vehicle of tests/test_offboard_support.py (lockstep on its own
clock); the interrupt is requested the first time the flight is in the phase.
"""

from __future__ import annotations

import signal
from pathlib import Path

import pytest
from test_offboard_flight import Rig, _capture_flight, mission, traj_time

from mcopter_offboard.offboard import errors
from mcopter_offboard.offboard.mission.handshake import SetupInterrupted
from mcopter_offboard.offboard.phase import Phase


def _in_phase(rig: Rig, phase: Phase) -> object:
    """The flight is in ``phase`` with setpoints streaming (set-up also reads PRESTREAM)."""
    return lambda: (
        bool(rig.flights)
        and rig.flights[0].machine.phase == phase
        and rig.fake.first_setpoint_t is not None
    )


def test_sigint_during_set_up_streams_nothing(tmp_path: Path) -> None:
    rig = Rig(tmp_path)
    _capture_flight(rig)
    rig.when("int", lambda: bool(rig.flights), lambda: rig.flight_interrupt(signal.SIGINT))
    with pytest.raises(SetupInterrupted) as info:
        rig.fly()
    assert info.value.exit_code == errors.EXIT_SIGINT
    assert rig.fake.rec.setpoints == [] and not rig.fake.armed


@pytest.mark.parametrize(
    "phase", [Phase.PRESTREAM, Phase.TAKEOFF, Phase.TRAJECTORY, Phase.LAND, Phase.FAULT_LAND]
)
def test_sigint_in_every_phase_ends_landed_disarmed_130(tmp_path: Path, phase: Phase) -> None:
    rig = Rig(tmp_path)
    _capture_flight(rig)
    if phase == Phase.FAULT_LAND:  # a tilt spike first: hold, then the fault landing

        def spike() -> None:
            rig.fake.knobs.spike_kind = "tilt"
            rig.fake.knobs.spike_until_t = rig.fake.t + 0.03

        rig.when("spike", traj_time(rig, 0.3), spike)
    rig.when("int", _in_phase(rig, phase), lambda: rig.flight_interrupt(signal.SIGINT))
    r = rig.fly(mission(trajectory_duration_s=3.0))
    assert "int" in rig.fired, f"the flight never reached {phase.name}"
    assert r.exit_code == errors.EXIT_SIGINT, r.message
    assert not rig.fake.armed and rig.fake.p[2] == 0.0
    if phase == Phase.PRESTREAM:
        assert r.outcome == "interrupted" and "before take-off" in r.message
    else:
        assert "SIGINT" in r.message
