"""The flight loop against the scripted vehicle: PX4 and ArduPilot sequences, and every
safety reaction (link loss, stale state, limits, controller fault, interrupts, consent)."""

from __future__ import annotations

import math
import re
import signal
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from test_offboard_support import (
    MASS_KG,
    MAX_THRUST_N,
    FakeVehicle,
    PDController,
    free_udp_port,
)

from mcopter_offboard.config import load_vehicle_file
from mcopter_offboard.config.mission import MissionConfig
from mcopter_offboard.offboard import errors
from mcopter_offboard.offboard.errors import (
    ArmingNotConfirmedError,
    LinkError,
    VehicleRefusedError,
)
from mcopter_offboard.offboard.link.mav import mavlink
from mcopter_offboard.offboard.log.flightlog import load_log
from mcopter_offboard.offboard.mission import ground
from mcopter_offboard.offboard.mission.flight import FlightResult, FlyOptions
from mcopter_offboard.offboard.mission.session import fly_on_link, open_link
from mcopter_offboard.offboard.phase import Phase

ROOT = Path(__file__).resolve().parents[1]
VEHICLE = load_vehicle_file(ROOT / "configs/paper_quad.yaml")
CMD = mavlink


#: the fake's tilt and rate spikes (a wrong value reported for 30 ms) and, with its attitude
#: following the setpoint at once, a flip the law asks for, are 4 ms apart from the samples
#: before: no vehicle turns that fast, and the plausibility check would reject them. The
#: missions here allow any attitude change; test_offboard_monitors.py tests that check.
INSTANT_ATTITUDE = {"plausibility": {"attitude_margin_deg": 180.0}}


def mission(**over: object) -> MissionConfig:
    data: dict = {
        "name": "short_hover",
        "takeoff": {"climb_speed_m_s": 1.0, "settle_s": 0.3},
        "trajectory": {"kind": "hover", "position_m": [0.0, 0.0, 1.0]},
        "trajectory_duration_s": 1.5,
        "land": {"descent_speed_m_s": 1.0},
        "safety": {
            "geofence": {"min_m": [-2, -2, -1], "max_m": [2, 2, 3]},
            "link_timeout_s": 0.6,
            "hold_s": 0.5,
            "max_state_age_s": 0.3,  # the fake shares our process (GIL): no false stale
            # nor a false latency fault when the machine is loaded (round trips between two
            # threads of one process); the latency tests set the 30 ms default themselves
            "max_link_latency_s": 0.25,
            **INSTANT_ATTITUDE,
        },
        "offboard": {"heartbeat_timeout_s": 3.0},
    }
    data.update(over)
    return MissionConfig.model_validate(data)


class Rig:
    """A link, a fake vehicle on it, and watchers that act when a condition holds."""

    def __init__(self, tmp_path: Path, **fake_kwargs: object) -> None:
        self.log_dir = tmp_path / "log"
        self.link = open_link("udpin:127.0.0.1:0", signing_key=None, log_dir=self.log_dir)
        self.fake = FakeVehicle(self.link.local_address[1], **fake_kwargs)
        self.controller = PDController()
        self._watchers: list[threading.Thread] = []
        self._done = threading.Event()
        self.fired: dict[str, float] = {}

    def when(self, name: str, predicate: Callable[[], bool], action: Callable[[], None]) -> None:
        def watch() -> None:
            while not self._done.is_set():
                if predicate():
                    self.fired[name] = time.monotonic()
                    action()
                    return
                time.sleep(0.002)

        self._watchers.append(threading.Thread(target=watch, daemon=True))

    def fly(self, m: MissionConfig | None = None, **options: object) -> FlightResult:
        opts = {"arm": True, "log_dir": self.log_dir, "install_signal_handlers": False}
        opts.update(options)
        self.fake.start()
        for w in self._watchers:
            w.start()
        try:
            self.result = fly_on_link(
                self.link, VEHICLE, m or mission(), self.controller, FlyOptions(**opts)
            )
            self.returned = time.monotonic()
            return self.result
        finally:
            self._done.set()
            time.sleep(0.05)
            self.fake.stop()

    def commands(self, command: int) -> list[tuple]:
        return [p for c, p in self.fake.rec.commands if c == command]


def traj_time(rig: Rig, t_s: float) -> Callable[[], bool]:
    """True about ``t_s`` into the trajectory: the first setpoint + 1.2 s pre-stream + 1 s
    climb + 0.3 s settle (mode switch and arming take a few cycles)."""
    return lambda: (
        rig.fake.armed
        and rig.fake.first_setpoint_t is not None
        and (rig.fake.t > rig.fake.first_setpoint_t + 2.5 + t_s)
    )


# -- nominal flights -------------------------------------------------------------------------------
def test_px4_flight_sequence_and_tracking(tmp_path: Path) -> None:
    rig = Rig(tmp_path)
    t0 = time.monotonic()
    r = rig.fly()
    wall = time.monotonic() - t0
    assert (r.exit_code, r.outcome) == (errors.EXIT_OK, "landed"), r.message
    assert rig.fake.rec.intervals[CMD.MAVLINK_MSG_ID_ODOMETRY] == pytest.approx(4000.0)
    modes = rig.commands(CMD.MAV_CMD_DO_SET_MODE)
    assert len(modes) == 1 and modes[0][:2] == (1.0, 6.0)  # the fake's 1 s stream rule held
    arms = rig.commands(CMD.MAV_CMD_COMPONENT_ARM_DISARM)
    assert [a[0] for a in arms] == [1.0, 0.0] and not rig.fake.armed
    setpoints = [m for _, _, m in rig.fake.rec.setpoints]
    assert {m.type_mask for m in setpoints} == {7}
    assert all(abs(math.fsum(c * c for c in m.q) - 1.0) < 1e-5 for m in setpoints)
    c, meta = load_log(rig.log_dir)
    traj = (c["phase"] == Phase.TRAJECTORY) & (c["trigger"] == 0)  # watchdog rows: no ref
    err = np.linalg.norm(c["p_enu"][traj] - c["ref_p_enu"][traj], axis=1)
    assert err.max() < 0.02  # the PD law holds the hover point within 2 cm
    assert c["p_enu"][:, 2].max() == pytest.approx(1.0, abs=0.05)
    hover = MASS_KG * 9.81 / MAX_THRUST_N
    assert np.median(c["out_thrust_norm"][traj]) == pytest.approx(hover, abs=0.01)  # linear
    assert meta["exit_code"] == 0 and meta["state_source"] == "ODOMETRY"
    assert "diag_e_p" in c and c["diag_e_p"].shape[1] == 3
    # lockstep: the vehicle clock runs faster than the wall, without any flag (how much
    # faster depends on the machine's load: printed, not asserted)
    print(f"vehicle clock {rig.fake.t / wall:.2f} x the wall")
    timing = meta["timing"]
    assert timing["state_cycles"] > 0.95 * timing["cycles"]


def test_ardupilot_without_guid_options_bit_3_is_refused(tmp_path: Path) -> None:
    rig = Rig(tmp_path, autopilot="ardupilot", params={"GUID_OPTIONS": 0})
    with pytest.raises(
        VehicleRefusedError, match=r"GUID_OPTIONS = 0 lacks bit 3.*GUID_OPTIONS = 8"
    ):
        rig.fly()
    assert rig.fake.rec.setpoints == [] and not rig.commands(CMD.MAV_CMD_COMPONENT_ARM_DISARM)
    _, meta = load_log(rig.log_dir)  # a set-up failure is logged under its own code
    assert (meta["exit_code"], meta["outcome"]) == (errors.EXIT_SETUP, "setup_failed")
    assert meta["message"].startswith("ArduPilot GUID_OPTIONS = 0 lacks bit 3")
    assert meta["autopilot"] == "ArduPilot"


def test_ardupilot_cannot_take_thrust_torque(tmp_path: Path) -> None:
    rig = Rig(tmp_path, autopilot="ardupilot", params={"GUID_OPTIONS": 8})
    with pytest.raises(VehicleRefusedError, match="'thrust_torque' is not possible with ArduPilot"):
        rig.fly(output="thrust_torque")


def test_no_vehicle_is_a_clear_error() -> None:
    link = open_link(f"udpin:127.0.0.1:{free_udp_port()}", signing_key=None, log_dir=None)
    m = mission(offboard={"heartbeat_timeout_s": 0.5})
    t0 = time.monotonic()
    with pytest.raises(
        LinkError, match=r"no HEARTBEAT from a vehicle on udpin:127\.0\.0\.1:\d+ within 0\.5 s"
    ):
        fly_on_link(link, VEHICLE, m, PDController(), FlyOptions(arm=True))
    assert 0.45 < time.monotonic() - t0 < 2.0


def test_no_consent_no_arming(tmp_path: Path) -> None:
    rig = Rig(tmp_path)
    asked: list[str] = []

    def refuse(question: str) -> bool:
        asked.append(question)
        return False

    with pytest.raises(ArmingNotConfirmedError, match="pass --arm"):
        rig.fly(arm=False, confirm=refuse)
    assert asked and "Arm PX4 vehicle 1" in asked[0]
    assert rig.fake.rec.setpoints == [] and not rig.commands(CMD.MAV_CMD_COMPONENT_ARM_DISARM)


def test_refused_offboard_aborts_on_the_ground(tmp_path: Path) -> None:
    rig = Rig(tmp_path)
    rig.fake.knobs.refuse_mode = True
    r = rig.fly()
    assert (r.exit_code, r.outcome) == (errors.EXIT_SETUP, "refused"), r.message
    assert r.message.startswith(
        "vehicle refused OFFBOARD: MAV_CMD_DO_SET_MODE rejected (TEMPORARILY_REJECTED)"
    ), r.message
    assert not rig.commands(CMD.MAV_CMD_COMPONENT_ARM_DISARM) and not rig.fake.armed


def test_a_disarm_the_vehicle_never_confirms_is_exit_7(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Landed, but the vehicle stays armed past the disarm time-out: not exit 0."""
    monkeypatch.setattr(ground, "DISARM_TIMEOUT_S", 1.0)
    rig = Rig(tmp_path)
    rig.fake.knobs.ignore_disarm = True
    r = rig.fly()
    assert (r.exit_code, r.outcome) == (errors.EXIT_NOT_DISARMED, "not_disarmed"), r.message
    assert r.message == "the vehicle did not confirm the disarm"
    arms = [a[0] for a in rig.commands(CMD.MAV_CMD_COMPONENT_ARM_DISARM)]
    assert rig.fake.armed and arms[0] == 1.0 and arms[1:] and set(arms[1:]) == {0.0}
    _, meta = load_log(rig.log_dir)
    assert (meta["exit_code"], meta["outcome"]) == (errors.EXIT_NOT_DISARMED, "not_disarmed")


# -- failsafes -----------------------------------------------------------------------------------
def test_controller_fault_resets_holds_and_lands(tmp_path: Path) -> None:
    rig = Rig(tmp_path)
    fault = {"armed": False}

    def arm_fault() -> None:
        rig.controller.fault_at_s = rig.fake.t
        fault["armed"] = True

    def clear_fault() -> None:
        rig.controller.fault_at_s = None

    rig.when("fault", traj_time(rig, 0.5), arm_fault)
    rig.controller_reset_hook = None
    original_reset = rig.controller.reset

    def reset() -> None:
        original_reset()
        if fault["armed"]:
            clear_fault()

    rig.controller.reset = reset
    r = rig.fly()
    assert (r.exit_code, r.outcome) == (errors.EXIT_FAULT_LANDED, "fault_controller"), r.message
    assert rig.controller.resets >= 2 and not rig.fake.armed
    c, _ = load_log(rig.log_dir)
    assert (c["phase"] == Phase.HOLD).any() and (c["phase"] == Phase.FAULT_LAND).any()
    # the retried cycle logs the re-planned reference (hold where the vehicle was), not the
    # trajectory's it faulted on
    retried = np.flatnonzero((c["phase"] == Phase.HOLD) & (c["trigger"] == 0))[0]
    before = np.flatnonzero((c["phase"] == Phase.TRAJECTORY) & (c["trigger"] == 0))[-1]
    np.testing.assert_array_equal(c["ref_p_enu"][retried], c["p_enu"][retried])
    assert not np.array_equal(c["ref_p_enu"][retried], c["ref_p_enu"][before])
    np.testing.assert_array_equal(c["ref_v_enu"][retried], np.zeros(3))


def test_persistent_nan_hands_over_to_the_autopilot(tmp_path: Path) -> None:
    rig = Rig(tmp_path)
    rig.when("nan", traj_time(rig, 0.5), lambda: setattr(rig.controller, "nan_at_s", 0.0))
    r = rig.fly()
    assert (r.exit_code, r.outcome) == (errors.EXIT_AUTOPILOT_LAND, "autopilot_land"), r.message
    assert r.message == (
        "controller fault after reset: non-finite setpoint: landing handed to the autopilot"
    )
    assert len(rig.commands(CMD.MAV_CMD_NAV_LAND)) >= 1
    assert all(math.isfinite(m.thrust) for _, _, m in rig.fake.rec.setpoints)


def test_geofence_breach_holds_inside_and_lands(tmp_path: Path) -> None:
    m = mission(
        safety={
            "geofence": {"min_m": [-1, -1, -1], "max_m": [1, 1, 1.5]},
            "link_timeout_s": 0.6,
            "hold_s": 0.5,
            "max_state_age_s": 0.3,
            **INSTANT_ATTITUDE,
        },
        trajectory={
            "kind": "waypoints",
            "points_m": [[0, 0, 1], [0.9, 0, 1]],
            "segment_time_s": 1.0,
        },
    )
    rig = Rig(tmp_path)
    push = lambda: setattr(rig.fake, "v", rig.fake.v + np.array([6.0, 0, 0]))  # noqa: E731
    rig.when("push", traj_time(rig, 1.2), push)
    r = rig.fly(m)
    assert (r.exit_code, r.outcome) == (errors.EXIT_FAULT_LANDED, "fault_geofence"), r.message
    c, _ = load_log(rig.log_dir)
    hold = (c["phase"] == Phase.HOLD) & (c["trigger"] == 0)
    assert hold.any() and np.all(c["ref_p_enu"][hold][:, 0] <= 0.8 + 1e-9)
    assert not rig.fake.armed


def test_second_interrupt_stops_streaming_at_once(tmp_path: Path) -> None:
    rig = Rig(tmp_path)
    rig.when("int", traj_time(rig, 0.3), lambda: rig.flight_interrupt(signal.SIGTERM, times=2))
    _capture_flight(rig)
    r = rig.fly()
    assert (r.exit_code, r.outcome) == (errors.EXIT_SIGTERM, "stopped")
    assert rig.returned - rig.fired["int"] < 0.5
    assert rig.fake.armed  # we stopped streaming; the autopilot's failsafe takes over


def _capture_flight(rig: Rig) -> None:
    """Give the rig a way to interrupt the Flight object fly_on_link creates."""
    import mcopter_offboard.offboard.mission.session as session

    flights: list = []
    original = session.Flight

    class Recording(original):  # type: ignore[misc, valid-type]
        def __init__(self, *a: object, **k: object) -> None:
            super().__init__(*a, **k)
            flights.append(self)

    def interrupt(signum: int = signal.SIGINT, times: int = 1) -> None:
        for _ in range(times):
            flights[0].request_interrupt(signum)

    session.Flight = Recording
    rig.flights = flights
    rig.flight_interrupt = interrupt
    rig._restore = lambda: setattr(session, "Flight", original)
    rig_fly = rig.fly

    def fly(*a: object, **k: object) -> FlightResult:
        try:
            return rig_fly(*a, **k)
        finally:
            rig._restore()

    rig.fly = fly


@pytest.mark.parametrize(
    ("version", "custom", "mode", "refusal"),
    [
        ((1, 14), b"", "thrust_torque", "output 'thrust_torque': PX4 1.14 no longer takes"),
        ((1, 13), b"", "thrust_torque", None),
        ((0, 0), b"", "thrust_torque", "the vehicle reports version 0.0.0"),
        ((1, 13), b"", "rotors", "output 'rotors' exists only on mcopter-sim"),
        ((1, 14), b"mcopter", "rotors", None),
        (None, b"", "thrust_torque", "output 'thrust_torque': the vehicle did not send AUTOPILOT"),
    ],
)
def test_actuator_outputs_need_a_vehicle_that_takes_them(
    tmp_path: Path, version: tuple | None, custom: bytes, mode: str, refusal: str | None
) -> None:
    rig = Rig(tmp_path, version=version, custom_version=custom)
    if refusal is not None:
        with pytest.raises(VehicleRefusedError, match=re.escape(refusal)):
            rig.fly(output=mode)
        assert rig.fake.rec.setpoints == []
        return
    r = rig.fly(output=mode)
    assert r.exit_code == 0, r.message
    groups = {m.group_mlx for _, _, m in rig.fake.rec.setpoints}
    assert groups == {0 if mode == "thrust_torque" else 1}


@pytest.mark.parametrize("kind", ["tilt", "rate", "thrust"])
def test_limit_violation_holds_then_lands(tmp_path: Path, kind: str) -> None:
    """A measured tilt > 45 deg, a body rate > 5 rad/s, or a thrust demand (+100 N) clipped at 95 %
    of the maximum for > 0.25 s: hold, land, disarm, exit 4 naming the limit."""
    rig = Rig(tmp_path)

    def inject() -> None:
        if kind == "thrust":
            rig.controller.thrust_boost = (rig.fake.t, rig.fake.t + 0.4)
        else:
            rig.fake.knobs.spike_kind = kind
            rig.fake.knobs.spike_until_t = rig.fake.t + 0.03

    rig.when("inject", traj_time(rig, 0.3), inject)
    m = mission(trajectory_duration_s=3.0)
    if kind == "thrust":  # the law asks for a flip to brake the climb: at once, as before
        rig.fake.knobs.max_rotation_rate_rad_s = math.inf
    r = rig.fly(m)
    assert (r.exit_code, r.outcome) == (errors.EXIT_FAULT_LANDED, f"fault_{kind}"), r.message
    assert not rig.fake.armed and rig.fake.p[2] == 0.0
    c, meta = load_log(rig.log_dir)
    assert meta["faults"] and kind in meta["faults"][0]
    assert (c["phase"] == Phase.HOLD).any() and (c["phase"] == Phase.FAULT_LAND).any()
    if kind == "thrust":  # clipped at the cap while it lasted
        assert np.nanmax(c["out_thrust_n"]) == pytest.approx(0.95 * MAX_THRUST_N, rel=1e-9)


def test_pilot_mode_change_ends_offboard_control(tmp_path: Path) -> None:
    """The pilot (RC switch) puts the vehicle in POSCTL mid-flight: stop streaming, exit 6."""
    from test_offboard_support import PX4_POSCTL_MODE

    rig = Rig(tmp_path)
    rig.when(
        "switch", traj_time(rig, 0.3), lambda: setattr(rig.fake, "custom_mode", PX4_POSCTL_MODE)
    )
    r = rig.fly()
    assert (r.exit_code, r.outcome) == (errors.EXIT_MODE_CHANGED, "mode_changed"), r.message
    assert "left OFFBOARD for POSCTL" in r.message
    assert rig.returned - rig.fired["switch"] < 1.0  # the next 5 Hz fake HEARTBEAT told us
    assert rig.fake.armed  # we did not disarm a flying vehicle the pilot took over


def test_stale_state_on_the_ground_waits_then_calls_the_flight_off(tmp_path: Path) -> None:
    """State stops during the pre-stream: no mode switch, no arming; after 3 s, exit 2."""
    rig = Rig(tmp_path)
    started = lambda: rig.fake.first_setpoint_t is not None  # noqa: E731
    rig.when("drop", started, lambda: setattr(rig.fake.knobs, "drop_state", True))
    r = rig.fly()
    assert (r.exit_code, r.outcome) == (errors.EXIT_SETUP, "stale"), r.message
    assert "before take-off" in r.message
    assert 3.0 < rig.returned - rig.fired["drop"] < 5.0
    assert not rig.commands(CMD.MAV_CMD_DO_SET_MODE) and not rig.fake.armed
