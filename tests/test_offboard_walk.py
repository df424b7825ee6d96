"""One state sample walks the control step downward (mcopter_offboard/offboard/mission/
control_step.py): on a nominal sample each room (plan, safety checks, reactions, the phase
table, the output limits) is entered once; a fault re-plans from inside the reactions."""

from __future__ import annotations

import math
import sys
from collections import Counter
from pathlib import Path
from types import FrameType

import numpy as np
import pytest
from test_offboard_units import _decode, _encoder, _mission

from mcopter_offboard.config import load_vehicle_file
from mcopter_offboard.control.interface import VehicleState
from mcopter_offboard.control.registry import make_controller
from mcopter_offboard.offboard.mission.control_step import ControlStep
from mcopter_offboard.offboard.mission.plan import Plan
from mcopter_offboard.offboard.mission.reactions import Reactions
from mcopter_offboard.offboard.mission.safety import SafetyMonitor
from mcopter_offboard.offboard.output.limits import OutputLimits
from mcopter_offboard.offboard.output.setpoints import SetpointStream
from mcopter_offboard.offboard.output.thrust import HoverThrustEstimator, ThrustModel
from mcopter_offboard.offboard.phase import Events, Kind, Phase
from mcopter_offboard.offboard.vehicle.state import StateSample
from mcopter_offboard.offboard.vehicle.view import VehicleView

ROOT = Path(__file__).resolve().parents[1]
ROOMS = ("mission/plan.py", "mission/safety.py", "mission/reactions.py", "phase.py",
         "output/limits.py")  # fmt: skip
STEP = "mission/control_step.py"


class _Link:
    last_write_mono_s = 0.0

    def __init__(self) -> None:
        self.sent: list[object] = []

    def send(self, msg: object) -> None:
        self.sent.append(msg)


class _Exchange:
    def __init__(self) -> None:
        self.view = VehicleView()

    def link_latency_s(self) -> float | None:
        return None


def _step(output: str = "attitude", **mission: object) -> tuple[ControlStep, Plan, _Link]:
    vf = load_vehicle_file(ROOT / "configs/paper_quad.yaml")
    mission, controller = _mission(**mission), make_controller("se3", vf)
    hover = HoverThrustEstimator(ThrustModel(96.552), vf.vehicle.mass_kg, 9.81)
    link = _Link()
    stream = SetpointStream(link, _encoder(output), hover, 0.0)
    exchange = _Exchange()
    reactions = Reactions(exchange, stream, mission, controller, echo=lambda _: None)
    step = ControlStep(
        mission=mission, controller=controller, safety=SafetyMonitor(mission.safety),
        limits=OutputLimits(mission.safety, 96.552), hover=hover, stream=stream,
        reactions=reactions, view=exchange.view, echo=lambda _: None, hover_correction=True,
    )  # fmt: skip
    plan = Plan(mission, np.zeros(3), 0.0)
    return step, plan, link


def test_the_hover_estimate_learns_from_the_thrust_sent() -> None:
    """A vehicle whose motors make 10 % more than the thrust model, flown 20 s in hover at
    50 Hz (vertical point mass, the sent thrust times 1.1): the hover-thrust scale reaches
    1.1 within 1 %. Learning from the law's thrust instead of the corrected one sent (the
    bug until 2026-12-18) settles at sqrt(1.1) = 1.049, and the law's integral makes up
    the rest (ArduCopter SITL: scale 1.028 with the law's vertical STA term -0.27 m/s^2)."""
    step, plan, _ = _step(trajectory_duration_s=60.0)
    k_true, mass, g, dt = 1.1, 4.9, 9.81, 0.02
    t = plan.trajectory_t0_s
    p = np.array(plan.reference(t)[1].p_enu, dtype=float)
    v = np.zeros(3)
    for _ in range(1000):
        st = VehicleState(t, p.copy(), v.copy(), np.array([1.0, 0.0, 0.0, 0.0]), np.zeros(3))
        sample = StateSample(st, t, 0.0, 0.0, "ODOMETRY", 1)
        result = step.run(sample, plan, Events(Phase.TRAJECTORY))
        assert result.sent is not None
        v[2] += (k_true * result.sent.thrust_n / mass - g) * dt
        p[2] += v[2] * dt
        t += dt
    assert step.hover.scale == pytest.approx(k_true, rel=0.01)
    assert abs(p[2] - plan.reference(t)[1].p_enu[2]) < 0.02


def _entries(run: object) -> tuple[object, Counter]:
    """What ``run()`` returns, and how often it entered each offboard module from another,
    counted by (module, the module it was entered from)."""
    seen: Counter = Counter()

    def room(path: str) -> str:
        path = path.replace("\\", "/")
        return path.split("offboard/offboard/")[1] if "offboard/offboard/" in path else ""

    def profile(frame: FrameType, event: str, _arg: object) -> None:
        if event != "call" or frame.f_back is None:
            return
        here, caller = room(frame.f_code.co_filename), room(frame.f_back.f_code.co_filename)
        if here and here != caller:
            seen[here, caller] += 1

    sys.setprofile(profile)
    try:
        result = run()
    finally:
        sys.setprofile(None)
    return result, seen


def _sample(plan: Plan, t_s: float, q: tuple[float, ...] = (1.0, 0.0, 0.0, 0.0)) -> StateSample:
    p = plan.reference(t_s)[1].p_enu
    st = VehicleState(t_s, np.array(p), np.zeros(3), np.array(q), np.zeros(3))
    return StateSample(st, t_s, 0.0, 0.0, "ODOMETRY", 1)


def test_a_nominal_sample_enters_each_room_once() -> None:
    step, plan, link = _step()
    t = plan.trajectory_t0_s + 1.0
    events, sample = Events(Phase.TRAJECTORY), _sample(plan, t)
    result, seen = _entries(lambda: step.run(sample, plan, events))
    assert result.sent is not None and len(link.sent) == 1
    assert {room: seen[room, STEP] for room in ROOMS} == dict.fromkeys(ROOMS, 1)
    assert sum(n for (room, _), n in seen.items() if room in ROOMS) == len(ROOMS)
    assert [e.kind for e in events.items] == [Kind.PLAN] and events.phase == Phase.TRAJECTORY


def test_a_fault_replans_from_inside_the_reactions() -> None:
    """A 50 deg tilt on the trajectory: held, then landed (FAULT, exit 4); the plan is
    entered again only from inside the reactions (the re-plan, then the hold's reference)."""
    step, plan, _ = _step()
    t = plan.trajectory_t0_s + 1.0
    tilt = math.radians(50.0)
    events = Events(Phase.TRAJECTORY)
    sample = _sample(plan, t, (math.cos(tilt / 2), math.sin(tilt / 2), 0.0, 0.0))
    result, seen = _entries(lambda: step.run(sample, plan, events))
    assert [e.kind for e in events.items] == [Kind.PLAN, Kind.FAULT, Kind.PLAN]
    assert events.items[1].code == 4 and events.items[1].outcome == "fault_tilt"
    assert events.phase == Phase.HOLD and result.sent is not None
    assert np.allclose(result.sent.ref.p_enu, sample.state.p_enu)  # holds where it is
    assert {room: seen[room, STEP] for room in ROOMS} == dict.fromkeys(ROOMS, 1)
    replan = {room: n for (room, caller), n in seen.items() if caller == "mission/reactions.py"}
    assert replan["mission/plan.py"] == 2  # hold_then_land, then the hold's reference
    assert replan["mission/safety.py"] == 1  # the hold point kept inside the geofence


def test_the_rates_form_asks_no_body_rates_before_lift_off() -> None:
    """Rates form, on the ground at the take-off point facing 1 rad from the mission's yaw
    0, 0.3 m/s of velocity error: the law wants a tilt and a turn, but before lift-off the
    body rates sent are those towards level at the measured heading (0 here), with the
    law's thrust; 0.1 m up (lifted off) the law's own rates go out (> 0.5 rad/s)."""
    step, plan, link = _step("rates")
    q = (math.cos(0.5), 0.0, 0.0, math.sin(0.5))
    t = plan.trajectory_t0_s - 5.0  # climbing
    sent = []
    for height in (0.0, 0.1):
        st = VehicleState(
            t, np.array([0.0, 0.0, height]), np.array([0.3, 0.0, 0.0]), np.array(q), np.zeros(3)
        )
        result = step.run(StateSample(st, t, 0.0, 0.0, "ODOMETRY", 1), plan, Events(Phase.TAKEOFF))
        assert result.sent is not None
        sent.append((_decode(link.sent[-1]), result.sent))
    (ground, on_ground), (air, _) = sent
    rates = lambda m: np.array([m.body_roll_rate, m.body_pitch_rate, m.body_yaw_rate])  # noqa: E731
    np.testing.assert_allclose(rates(ground), 0.0, atol=1e-6)
    assert ground.thrust > 0.3  # the law's climb thrust, not idle
    assert on_ground.thrust_n == pytest.approx(ground.thrust * 96.552, rel=1e-3)
    assert np.abs(rates(air)).max() > 0.5
