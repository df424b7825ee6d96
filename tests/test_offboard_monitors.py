"""Flight-quality monitors and authenticity against the scripted vehicle (issue 10, items 2-4).

Monitors (limits in the mission YAML's ``safety``): tracking error, ground proximity,
link latency, each hold -> land with its own exit code. Authenticity: only the adopted
autopilot's (system, component) and UDP address is heard and answered; implausible state
samples (time backwards or jumping, position or attitude jumps) are rejected and counted,
``max_rejected`` in a row is a fault; the "no HEARTBEAT" error names rejected signatures.
"""

from __future__ import annotations

import math
import re
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from test_offboard_flight import INSTANT_ATTITUDE, VEHICLE, Rig, traj_time
from test_offboard_flight import mission as flight_mission
from test_offboard_support import PX4_POSCTL_MODE, FakeVehicle, PDController

from mcopter_offboard.config.mission import MissionConfig, PlausibilityConfig
from mcopter_offboard.control.interface import Reference, Setpoint, VehicleState
from mcopter_offboard.offboard import errors
from mcopter_offboard.offboard.errors import LinkError
from mcopter_offboard.offboard.link.mav import mavlink, mavutil
from mcopter_offboard.offboard.log.flightlog import load_log
from mcopter_offboard.offboard.mission.flight import FlyOptions
from mcopter_offboard.offboard.mission.safety import SafetyMonitor
from mcopter_offboard.offboard.mission.session import fly_on_link, open_link
from mcopter_offboard.offboard.output.setpoints import SetpointStream
from mcopter_offboard.offboard.phase import Phase
from mcopter_offboard.offboard.vehicle.state import StateAssembler

KEY = bytes(range(32))


class OffsetController(PDController):
    """The PD law tracking ``offset_m`` beside the reference in ``window`` (vehicle time), or
    with its thrust scaled by ``thrust_scale`` there: a law that does not track."""

    def __init__(self) -> None:
        super().__init__()
        self.window: tuple[float, float] | None = None
        self.offset_m = np.zeros(3)
        self.thrust_scale = 1.0

    def update(self, state: VehicleState, ref: Reference) -> Setpoint:
        active = self.window is not None and self.window[0] <= state.t_s < self.window[1]
        if active and np.any(self.offset_m):
            ref = Reference(
                p_enu=ref.p_enu + self.offset_m,
                v_enu=ref.v_enu,
                a_enu=ref.a_enu,
                j_enu=ref.j_enu,
                yaw_rad=ref.yaw_rad,
            )
        sp = super().update(state, ref)
        if active and self.thrust_scale != 1.0:
            thrust = sp.thrust_n * self.thrust_scale
            omega = math.sqrt(max(thrust, 0.0) / (4 * 2.98e-5))
            sp = Setpoint(
                rotor_speeds_rad_s=np.full(4, omega),
                thrust_n=thrust,
                torque_flu_nm=sp.torque_flu_nm,
                q_enu_flu_d=sp.q_enu_flu_d,
                w_flu_d=sp.w_flu_d,
            )
        return sp


def mission(**over: object) -> MissionConfig:
    """The hover mission of test_offboard_flight with the default plausibility limits."""
    m = flight_mission(**over)
    safety = m.safety.model_dump() | {"plausibility": PlausibilityConfig().model_dump()}
    return MissionConfig.model_validate(m.model_dump() | {"safety": safety})


def latency_mission(**over: object) -> MissionConfig:
    """:func:`mission` with the default 30 ms latency limit (the others fly 0.25 s)."""
    safety = mission().safety.model_dump() | {"max_link_latency_s": 0.03}
    return mission(safety=safety, **over)


def offset_rig(tmp_path: Path) -> Rig:
    rig = Rig(tmp_path)
    rig.controller = OffsetController()
    return rig


def assert_fault_landed(rig: Rig, code: int, kind: str) -> tuple[dict, dict]:
    r = rig.result
    assert (r.exit_code, r.outcome) == (code, f"fault_{kind}"), r.message
    assert not rig.fake.armed and rig.fake.p[2] == 0.0
    c, meta = load_log(rig.log_dir)
    assert (meta["exit_code"], meta["outcome"]) == (code, f"fault_{kind}")
    assert meta["faults"] and f": {kind}: " in meta["faults"][0], meta["faults"]
    assert (c["phase"] == Phase.HOLD).any() and (c["phase"] == Phase.FAULT_LAND).any()
    return c, meta


# -- defaults ----------------------------------------------------------------------------------
def test_defaults_of_the_new_limits() -> None:
    s = mission().safety
    assert (s.max_tracking_error_m, s.tracking_error_s, s.min_height_m) == (1.0, 0.5, 0.2)
    assert type(s).model_fields["max_link_latency_s"].default == 0.03  # these tests: 0.25
    p = s.plausibility
    assert (p.max_time_jump_s, p.max_speed_m_s, p.position_margin_m) == (1.0, 20.0, 0.5)
    assert (p.max_rotation_rate_rad_s, p.attitude_margin_deg, p.max_rejected) == (10.0, 15.0, 5)
    assert errors.fault_exit_code("tracking") == errors.EXIT_TRACKING == 8
    assert errors.fault_exit_code("ground") == errors.EXIT_GROUND == 9
    assert errors.fault_exit_code("latency") == errors.EXIT_LATENCY == 10
    assert errors.fault_exit_code("implausible") == errors.EXIT_IMPLAUSIBLE == 11
    assert errors.fault_exit_code("tilt") == errors.EXIT_FAULT_LANDED


def test_nominal_flight_stays_inside_every_monitor(tmp_path: Path) -> None:
    """The nominal hover flight: exit 0, nothing rejected, a latency estimate made (its size
    depends on the machine's load: two threads of one process; the latency tests below)."""
    rig = Rig(tmp_path)
    r = rig.fly(mission(trajectory_duration_s=6.0))  # long enough for 3 TIMESYNC round trips
    assert (r.exit_code, r.outcome) == (errors.EXIT_OK, "landed"), r.message
    _, meta = load_log(rig.log_dir)
    assert meta["faults"] == [] and meta["states_rejected"] == 0
    assert meta["states_implausible"] == 0
    assert 0.0 < meta["link_latency_max_s"] < mission().safety.max_link_latency_s
    assert meta["link"]["foreign_frames"] == 0


# -- monitors ----------------------------------------------------------------------------------
def test_tracking_error_beyond_the_limit_holds_and_lands_exit_8(tmp_path: Path) -> None:
    """The law flies 1.5 m beside the reference for 1.5 s: beyond 1.0 m for 0.5 s fires."""
    rig = offset_rig(tmp_path)

    def start() -> None:
        rig.controller.offset_m = np.array([1.5, 0.0, 0.0])
        rig.controller.window = (rig.fake.t, rig.fake.t + 1.5)

    rig.when("offset", traj_time(rig, 0.2), start)
    # the law tilts 45 deg at once for the step of 1.5 m: too fast for the plausibility check
    safety = mission().safety.model_dump() | INSTANT_ATTITUDE
    rig.fly(mission(trajectory_duration_s=4.0, safety=safety))
    c, meta = assert_fault_landed(rig, errors.EXIT_TRACKING, "tracking")
    assert "position error" in meta["faults"][0] and "> 1 m for 0.5" in meta["faults"][0]
    traj = (c["phase"] == Phase.TRAJECTORY) & (c["trigger"] == 0)
    err = np.linalg.norm(c["p_enu"][traj] - c["ref_p_enu"][traj], axis=1)
    assert 1.0 < err.max() < 1.6
    hold = np.flatnonzero(c["phase"] == Phase.HOLD)[0]
    # the fault came 0.5 s (vehicle time) after the error first exceeded 1 m
    over = c["t_vehicle_s"][traj][np.flatnonzero(err > 1.0)[0]]
    assert c["t_vehicle_s"][hold] - over == pytest.approx(0.5, abs=0.05)


def test_ground_proximity_on_the_trajectory_holds_and_lands_exit_9(tmp_path: Path) -> None:
    """The law loses 60 % of its thrust for 0.8 s at 1 m: below 0.2 m with the reference at
    1 m fires before the tracking error reaches 1 m."""
    rig = offset_rig(tmp_path)

    def sink() -> None:
        rig.controller.thrust_scale = 0.4
        rig.controller.window = (rig.fake.t, rig.fake.t + 0.8)

    rig.when("sink", traj_time(rig, 0.2), sink)
    rig.fly(mission(trajectory_duration_s=4.0))
    c, meta = assert_fault_landed(rig, errors.EXIT_GROUND, "ground")
    assert (
        "above the take-off point (limit 0.2 m) with the reference at 1.00 m" in (meta["faults"][0])
    )
    hold = np.flatnonzero(c["phase"] == Phase.HOLD)[0]
    assert 0.1 < c["p_enu"][hold, 2] < 0.2
    traj = (c["phase"] == Phase.TRAJECTORY) & (c["trigger"] == 0)
    assert c["p_enu"][traj, 2].min() > 0.15  # it fired on the first sample below 0.2 m


def test_link_latency_beyond_the_limit_holds_and_lands_exit_10(tmp_path: Path) -> None:
    """From 0.2 s into the trajectory everything the vehicle sends is 60 ms late: the
    TIMESYNC round trips (lockstep: ages are receipt ages) show it, hold, land."""
    rig = Rig(tmp_path)
    rig.when("delay", traj_time(rig, 0.2), lambda: setattr(rig.fake.knobs, "delay_s", 0.06))
    rig.fly(latency_mission(trajectory_duration_s=6.0))
    _, meta = assert_fault_landed(rig, errors.EXIT_LATENCY, "latency")
    assert "link latency" in meta["faults"][0] and "> 30 ms" in meta["faults"][0]
    assert 0.05 < meta["link_latency_max_s"] < 0.2
    assert meta["faults"][0].startswith("TRAJECTORY: ")


def test_a_monitor_firing_while_landing_keeps_its_code(tmp_path: Path) -> None:
    """Latency during the nominal landing: the landing goes on, but the flight is not
    "landed, exit 0"."""
    rig = Rig(tmp_path)
    landing = lambda: rig.fake.armed and rig.fake.t > 0.1 and rig.fake.v[2] < -0.3  # noqa: E731
    rig.when("delay", landing, lambda: setattr(rig.fake.knobs, "delay_s", 0.06))
    m = latency_mission(land={"descent_speed_m_s": 0.25})
    r = rig.fly(m)
    assert (r.exit_code, r.outcome) == (errors.EXIT_LATENCY, "fault_latency"), r.message
    assert r.message.endswith("while LAND")
    assert not rig.fake.armed


# -- authenticity --------------------------------------------------------------------------------
def test_hostile_sender_on_another_address_is_neither_heard_nor_answered(tmp_path: Path) -> None:
    """A third process (sysid 1 compid 1, another UDP port) sends HEARTBEAT in POSCTL,
    ODOMETRY 100 m east and a disarm: fly flies on, and sends it nothing."""
    rig = Rig(tmp_path)
    port = rig.link.local_address[1]
    hostile = mavutil.mavlink_connection(
        f"udpout:127.0.0.1:{port}", source_system=1, source_component=1, dialect="ardupilotmega"
    )
    stop = threading.Event()
    heard: list[str] = []

    def attack() -> None:
        nan21 = [float("nan")] * 21
        frame = mavlink.MAV_FRAME_LOCAL_NED
        while not stop.is_set():
            hostile.mav.send(hostile.mav.heartbeat_encode(2, 12, 1, PX4_POSCTL_MODE, 3))
            hostile.mav.send(
                hostile.mav.odometry_encode(
                    int(rig.fake.t * 1e6), frame, frame, 0.0, 100.0, -1.0,
                    [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, nan21, nan21,
                )
            )  # fmt: skip
            while (m := hostile.recv_msg()) is not None:
                if m.get_type() != "BAD_DATA":
                    heard.append(m.get_type())
            time.sleep(0.01)

    attacker = threading.Thread(target=attack, daemon=True)
    rig.when("attack", traj_time(rig, -1.5), attacker.start)
    try:
        r = rig.fly(mission(trajectory_duration_s=2.0))
    finally:
        stop.set()
        attacker.join(timeout=1.0)
        hostile.close()
    assert (r.exit_code, r.outcome) == (errors.EXIT_OK, "landed"), r.message
    _, meta = load_log(rig.log_dir)
    assert meta["link"]["foreign_frames"] > 100 and meta["states_rejected"] == 0
    assert heard == []  # not one frame of fly's went to the hostile address


def test_other_component_of_the_vehicle_is_ignored(tmp_path: Path) -> None:
    """From the vehicle's own address, component 42 sends a POSCTL HEARTBEAT and an ODOMETRY
    100 m east after every ODOMETRY of the autopilot: neither stops nor drags the flight."""
    rig = Rig(tmp_path)
    rig.when(
        "foreign", traj_time(rig, -1.5), lambda: setattr(rig.fake.knobs, "foreign_component", 42)
    )
    r = rig.fly(mission(trajectory_duration_s=2.0))
    assert (r.exit_code, r.outcome) == (errors.EXIT_OK, "landed"), r.message
    c, meta = load_log(rig.log_dir)
    assert meta["states_rejected"] == 0 and meta["faults"] == []
    assert np.abs(c["p_enu"][:, 0]).max() < 0.05  # never dragged east


@pytest.mark.parametrize("forge", ["time", "tilt", "position"])
def test_one_forged_state_is_rejected_and_counted(tmp_path: Path, forge: str) -> None:
    """One ODOMETRY with time_usec = 1e15, a 60 deg roll or +100 m east, from the autopilot
    itself: rejected, counted, the plan does not move, the mission is flown, exit 0."""
    rig = Rig(tmp_path)
    rig.when("forge", traj_time(rig, 0.3), lambda: setattr(rig.fake.knobs, "forge", forge))
    r = rig.fly(mission(trajectory_duration_s=2.0))
    assert rig.fake.forged == [forge]
    assert (r.exit_code, r.outcome) == (errors.EXIT_OK, "landed"), r.message
    c, meta = load_log(rig.log_dir)
    assert (meta["states_rejected"], meta["states_implausible"]) == (1, 1)
    assert meta["faults"] == []
    assert c["t_vehicle_s"].max() < 60.0 and np.abs(c["p_enu"][:, 0]).max() < 0.05
    traj = (c["phase"] == Phase.TRAJECTORY) & (c["trigger"] == 0)
    assert traj.sum() > 100  # the trajectory was flown to its end


def test_implausible_states_in_a_row_are_a_fault_exit_11(tmp_path: Path) -> None:
    """Every ODOMETRY from 0.3 s into the trajectory is 1.5 m east (an estimator reset):
    5 rejected in a row, then the newest is the reference: hold there, land, exit 11."""
    rig = Rig(tmp_path)
    rig.fake.knobs.forge_offset_m = 1.5

    def offset() -> None:
        rig.fake.knobs.forge = "position_offset"

    rig.when("offset", traj_time(rig, 0.3), offset)
    rig.fly(mission(trajectory_duration_s=3.0))
    c, meta = assert_fault_landed(rig, errors.EXIT_IMPLAUSIBLE, "implausible")
    assert "5 state samples in a row implausible (position jumped 1.50 m" in meta["faults"][0]
    # 4 rejected, the 5th accepted as the new reference (and the later ones follow it)
    assert (meta["states_rejected"], meta["states_implausible"]) == (4, 4)
    hold = np.flatnonzero((c["phase"] == Phase.HOLD) & (c["trigger"] == 0))
    np.testing.assert_allclose(c["ref_p_enu"][hold[0]], [1.5, 0.0, 1.0], atol=0.05)


# -- the plausibility gate and the monitors, unit by unit ----------------------------------------
def _odometry(t_s: float, p_ned: tuple = (0.0, 0.0, -1.0), q: tuple = (1.0, 0.0, 0.0, 0.0)):
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    nan21 = [float("nan")] * 21
    frame = mavlink.MAV_FRAME_LOCAL_NED
    msg = mav.odometry_encode(
        int(t_s * 1e6), frame, frame, *p_ned, list(q), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, nan21, nan21
    )
    return mavlink.MAVLink(None).decode(bytearray(msg.pack(mav)))


def test_plausibility_gate_numbers() -> None:
    asm = StateAssembler(PlausibilityConfig())
    assert asm.on_message(_odometry(10.0), 0.0) is not None
    assert asm.on_message(_odometry(9.9), 0.004) is None  # backwards
    assert asm.last_implausible == "time went back 0.100 s"
    assert asm.on_message(_odometry(11.5), 0.008) is None  # 1.5 s ahead in 8 ms
    assert asm.last_implausible.startswith("time jumped 1.5 s ahead")
    assert asm.on_message(_odometry(11.5), 0.6) is not None  # 1.5 s in 0.6 s: 0.9 s ahead
    # 20 m/s x 0.1 s + 0.5 m = 2.5 m allowed
    assert asm.on_message(_odometry(11.6, (2.6, 0.0, -1.0)), 0.7) is None
    assert asm.last_implausible == "position jumped 2.60 m in 100 ms"
    assert asm.on_message(_odometry(11.6, (2.4, 0.0, -1.0)), 0.7) is not None
    # 10 rad/s x 10 ms + 15 deg = 20.7 deg allowed
    roll = lambda deg: (math.cos(math.radians(deg / 2)), math.sin(math.radians(deg / 2)), 0, 0)  # noqa: E731
    assert asm.on_message(_odometry(11.61, (2.4, 0.0, -1.0), roll(22.0)), 0.71) is None
    assert asm.last_implausible == "attitude turned 22.0 deg in 10 ms"
    assert asm.on_message(_odometry(11.61, (2.4, 0.0, -1.0), roll(20.0)), 0.71) is not None
    assert (asm.rejected, asm.implausible, asm.consecutive_implausible) == (4, 4, 0)


def test_plausibility_gate_reanchors_after_max_rejected() -> None:
    asm = StateAssembler(PlausibilityConfig(max_rejected=3))
    asm.on_message(_odometry(1.0), 0.0)
    assert asm.on_message(_odometry(1e9), 0.01) is None
    assert asm.on_message(_odometry(1e9 + 0.01), 0.02) is None
    s = asm.on_message(_odometry(1e9 + 0.02), 0.03)
    assert s is not None and s.stamp_s == pytest.approx(1e9 + 0.02)
    assert s.reanchored.startswith("3 state samples in a row implausible (time jumped")
    s = asm.on_message(_odometry(1e9 + 0.03), 0.04)
    assert s is not None and s.reanchored == ""


def test_monitor_checks_numbers() -> None:
    safety = latency_mission().safety
    mon = SafetyMonitor(safety)
    st = lambda t, x: VehicleState(  # noqa: E731
        t_s=t, p_enu=np.array([x, 0.0, 1.0]), v_enu=np.zeros(3),
        q_enu_flu=np.array([1.0, 0, 0, 0]), w_flu=np.zeros(3),
    )  # fmt: skip
    ref = np.array([0.0, 0.0, 1.0])
    assert mon.check_tracking(st(1.0, 1.01), ref) is None
    assert mon.check_tracking(st(1.49, 1.2), ref) is None
    assert mon.check_tracking(st(1.2, 0.5), ref) is None  # back within: the timer restarts
    assert mon.check_tracking(st(1.3, 1.2), ref) is None
    f = mon.check_tracking(st(1.8, 1.2), ref)
    assert f is not None and str(f) == "tracking: position error 1.20 m > 1 m for 0.50 s"
    assert mon.check_ground(0.19, 0.41) is not None and mon.check_ground(0.19, 0.39) is None
    assert mon.check_ground(0.21, 1.0) is None
    assert mon.check_latency(None) is None and mon.check_latency(0.03) is None
    assert str(mon.check_latency(0.031)) == "latency: link latency 31 ms > 30 ms"


# -- signatures ------------------------------------------------------------------------------------
def test_no_heartbeat_error_names_the_rejected_signatures() -> None:
    """fly with a key against a vehicle that does not sign: the error says why."""
    link = open_link("udpin:127.0.0.1:0", signing_key=KEY, log_dir=None)
    fake = FakeVehicle(link.local_address[1])  # does not sign
    fake.start()
    m = mission(offboard={"heartbeat_timeout_s": 1.0})
    try:
        with pytest.raises(LinkError) as info:
            fly_on_link(link, VEHICLE, m, PDController(), FlyOptions(arm=True))
    finally:
        fake.stop()
    match = re.fullmatch(
        r"no HEARTBEAT from a vehicle on udpin:127\.0\.0\.1:\d+ within 1 s: (\d+) frames with "
        r"a bad or missing signature: is the key the vehicle's\?",
        str(info.value),
    )
    assert match is not None, str(info.value)
    assert int(match[1]) >= 4  # its 5 Hz HEARTBEATs for 1 s, and more
    assert errors.no_heartbeat_message("udpin:h:1", 2.0, 0) == (
        "no HEARTBEAT from a vehicle on udpin:h:1 within 2 s (is it running? udpin listens "
        "for a vehicle that sends, udpout sends first)"
    )


# -- a bug in flight ---------------------------------------------------------------------------
def test_a_bug_in_flight_hands_the_landing_to_the_autopilot_exit_1(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """An unexpected exception outside the law's own guard (a law that raises is a
    controller fault, exit 4): here the setpoint stream raises once the vehicle is 0.5 m
    up. It propagates (fly exits 1 with its traceback), but first the landing goes to the
    autopilot (NAV_LAND) and the log says so: never the default "landed", exit 0, with the
    vehicle left armed (seen in a bench flight)."""
    original = SetpointStream.setpoint

    def planted_bug(self, sp, cmd, q_enu_flu):
        if rig.fake.p[2] > 0.5:
            raise ZeroDivisionError("planted bug")
        return original(self, sp, cmd, q_enu_flu)

    monkeypatch.setattr(SetpointStream, "setpoint", planted_bug)
    rig = Rig(tmp_path)
    with pytest.raises(ZeroDivisionError, match="planted bug"):
        rig.fly(mission())
    assert len(rig.commands(mavlink.MAV_CMD_NAV_LAND)) >= 1
    c, meta = load_log(rig.log_dir)
    assert (meta["exit_code"], meta["outcome"]) == (errors.EXIT_INTERNAL, "internal_error")
    assert meta["message"] == "internal error: ZeroDivisionError: planted bug"
    assert c["p_enu"][-1][2] > 0.4  # in the air when it failed (the last state fly saw)
