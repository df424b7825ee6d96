"""Anchor flight: the autopilot's OWN position controller flies our mission (reference run).

    .venv/bin/python bench/anchor.py --connect CONN --mission configs/missions/paper_square.yaml
                                     --out out/anchor.json [--duration-limit S]

A plain pymavlink client, no control law of ours: it builds the flight's reference with
:class:`mcopter_offboard.offboard.mission.plan.Plan` exactly as ``fly`` does (take-off from the
local position at the arming ACK, on the vehicle clock; mission positions are in the
vehicle's local frame, ENU z up) and streams it as SET_POSITION_TARGET_LOCAL_NED (frame
LOCAL_NED, position + velocity + acceleration + yaw, 50 Hz), converted with
:mod:`mcopter_offboard.frames` only.

- PX4: pre-stream 1 s (holding the ground point), DO_SET_MODE OFFBOARD (main mode 6), arm;
  after the trajectory the plan's descent is streamed, then MAV_CMD_NAV_LAND.
- ArduPilot: GUIDED (custom mode 4), arm, MAV_CMD_NAV_TAKEOFF to the start height (GUIDED
  ignores position targets while landed), stream the plan once airborne; after the
  trajectory LAND (mode 9).

Either way it waits (bounded) for the disarm. Metrics over the window of ``fly``'s metrics
(``mcopter-offboard plot``: trajectory time 0 .. trajectory_duration_s, RMSE over t >=
:data:`mcopter_offboard.metrics.SETTLE_S` = 2 s): the position error against the reference
at each LOCAL_POSITION_NED sample (the autopilot's estimate) and, after the disarm, at each
ground-truth sample of the autopilot's log (PX4 ULog ``vehicle_global_position_groundtruth``
in ``$PX4_SIH_WORKDIR``; ArduPilot BIN ``SIM``/``SIM2`` in ``$ARDUCOPTER_SITL_WORKDIR``),
mapped into the estimator's local frame through its origin. Exit 0 on a landed, disarmed
flight.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mcopter_offboard.config.mission import load_mission
from mcopter_offboard.control.interface import Reference
from mcopter_offboard.frames import enu_to_ned, ned_to_enu, yaw_ned_from_enu
from mcopter_offboard.metrics import SETTLE_S

# MAVLink 2: mav sets MAVLINK20=1 before it imports pymavlink (and re-selects the dialect)
from mcopter_offboard.offboard.link.mav import mavlink, mavutil
from mcopter_offboard.offboard.mission.plan import Plan

RATE_HZ = 50.0
PRESTREAM_S = 1.0
HEARTBEAT_TIMEOUT_S = 15.0
LINK_TIMEOUT_S = 1.5
AIRBORNE_TIMEOUT_S = 15.0
DISARM_TIMEOUT_S = 45.0
#: above the ground point by this much: airborne [m]
AIRBORNE_HEIGHT_M = 0.1
#: PX4 custom_mode main mode OFFBOARD (bits 16-23)
PX4_OFFBOARD = 6
ARDU_GUIDED = 4
ARDU_LAND = 9
#: SET_POSITION_TARGET_LOCAL_NED: position, velocity, acceleration and yaw (yaw rate ignored)
TYPE_MASK_PVA_YAW = mavlink.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
#: PX4 map projection / ArduPilot Location: metres per radian of latitude [m]
PX4_EARTH_RADIUS_M = 6371000.0
#: ArduPilot LATLON_TO_M: metres per 1e-7 degree of latitude [m]
ARDU_LATLON_TO_M = 0.011131884502145034


class FlightError(RuntimeError):
    """The flight could not go on; ``outcome`` names why (JSON ``outcome``)."""

    def __init__(self, outcome: str, text: str) -> None:
        super().__init__(text)
        self.outcome = outcome


@dataclass
class Samples:
    """LOCAL_POSITION_NED samples: vehicle time [s], position NED [m] in the local frame."""

    t_s: list[float] = field(default_factory=list)
    p_ned: list[tuple[float, float, float]] = field(default_factory=list)

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(t_s (N,), p_enu (N, 3)) of all samples."""
        p = np.asarray(self.p_ned, dtype=float).reshape(-1, 3)
        return np.asarray(self.t_s, dtype=float), ned_to_enu(p)


@dataclass
class Tilts:
    """ATTITUDE samples: vehicle time [s] and tilt acos(cos roll cos pitch) [deg]."""

    t_s: list[float] = field(default_factory=list)
    tilt_deg: list[float] = field(default_factory=list)

    def max_between(self, t0_s: float, t1_s: float) -> float:
        """Largest tilt over [t0_s, t1_s] (vehicle time) [deg]; NaN if no sample."""
        t = np.asarray(self.t_s)
        d = np.asarray(self.tilt_deg)
        ok = (t >= t0_s) & (t <= t1_s)
        return float(d[ok].max()) if ok.any() else math.nan


class Vehicle:
    """One pymavlink connection: received state plus a 50 Hz setpoint stream.

    ``target`` maps vehicle time [s] to the ENU reference to send (None: send nothing).
    Every wait pumps the link (receive, stream, 1 Hz heartbeat) and is bounded in time.
    """

    def __init__(self, connect: str) -> None:
        self.mav = mavutil.mavlink_connection(
            connect, source_system=255, source_component=mavlink.MAV_COMP_ID_ONBOARD_COMPUTER
        )
        self.autopilot: int | None = None
        self.armed = False
        self.custom_mode = 0
        self.landed_state = mavlink.MAV_LANDED_STATE_UNDEFINED
        self.lpos_t_s: float | None = None
        self.lpos_rx_mono_s = 0.0
        self.p_ned = np.zeros(3)
        self.samples = Samples()
        self.tilts = Tilts()
        self.acks: dict[int, int] = {}
        self.target: Callable[[float], Reference] | None = None
        self.sent = 0
        self._next_send = 0.0
        self._next_heartbeat = 0.0

    # -- clocks ---------------------------------------------------------------------------------
    def vehicle_time_s(self) -> float:
        """Vehicle time now [s]: the last LOCAL_POSITION_NED stamp plus the time since."""
        if self.lpos_t_s is None:
            raise FlightError("no_state", "no LOCAL_POSITION_NED yet")
        return self.lpos_t_s + (time.monotonic() - self.lpos_rx_mono_s)

    @property
    def p_enu(self) -> np.ndarray:
        """Latest local position, ENU [m]."""
        return ned_to_enu(self.p_ned)

    # -- the link -------------------------------------------------------------------------------
    def pump(self, seconds: float) -> None:
        """Receive and stream for ``seconds`` of monotonic time."""
        self.wait_until(lambda: False, seconds)

    def wait_until(self, done: Callable[[], bool], timeout_s: float) -> bool:
        """Pump until ``done()`` (True) or ``timeout_s`` of monotonic time passed (False)."""
        end = time.monotonic() + timeout_s
        while True:
            if done():
                return True
            now = time.monotonic()
            if now >= end:
                return False
            self._service(now)
            wait = max(0.0, min(end, self._next_send, self._next_heartbeat) - time.monotonic())
            msg = self.mav.recv_match(blocking=True, timeout=wait)
            while msg is not None:
                self._handle(msg)
                msg = self.mav.recv_match(blocking=False)

    def _service(self, now: float) -> None:
        """Due sends at monotonic time ``now`` [s]: 1 Hz HEARTBEAT, 50 Hz setpoint."""
        if now >= self._next_heartbeat:
            self._next_heartbeat = now + 1.0
            self.mav.mav.heartbeat_send(
                mavlink.MAV_TYPE_ONBOARD_CONTROLLER, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0
            )
        if now >= self._next_send:
            self._next_send = max(self._next_send + 1.0 / RATE_HZ, now)
            if self.target is not None and self.lpos_t_s is not None:
                if now - self.lpos_rx_mono_s > LINK_TIMEOUT_S:
                    raise FlightError("link_lost", "no LOCAL_POSITION_NED for 1.5 s")
                t = self.vehicle_time_s()
                self.send_setpoint(t, self.target(t))

    def send_setpoint(self, t_s: float, ref: Reference) -> None:
        """SET_POSITION_TARGET_LOCAL_NED (LOCAL_NED) of an ENU reference at vehicle time t_s."""
        p = enu_to_ned(ref.p_enu)
        v = enu_to_ned(ref.v_enu)
        a = enu_to_ned(ref.a_enu)
        self.mav.mav.set_position_target_local_ned_send(
            int(t_s * 1000.0) & 0xFFFFFFFF,
            1,
            1,
            mavlink.MAV_FRAME_LOCAL_NED,
            TYPE_MASK_PVA_YAW,
            *map(float, p),
            *map(float, v),
            *map(float, a),
            float(yaw_ned_from_enu(ref.yaw_rad)),
            0.0,
        )
        self.sent += 1

    def _handle(self, msg: object) -> None:
        """Take in one message of the autopilot (sysid 1, compid 1); others are ignored."""
        kind = msg.get_type()
        if msg.get_srcSystem() != 1 or msg.get_srcComponent() != 1:
            return
        if kind == "HEARTBEAT":
            if msg.autopilot == mavlink.MAV_AUTOPILOT_INVALID:
                return
            self.autopilot = msg.autopilot
            self.armed = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
            self.custom_mode = msg.custom_mode
        elif kind == "LOCAL_POSITION_NED":
            self.lpos_t_s = msg.time_boot_ms / 1000.0
            self.lpos_rx_mono_s = time.monotonic()
            self.p_ned = np.array([msg.x, msg.y, msg.z])
            self.samples.t_s.append(self.lpos_t_s)
            self.samples.p_ned.append((msg.x, msg.y, msg.z))
        elif kind == "ATTITUDE":
            tilt = math.degrees(
                math.acos(max(-1.0, min(1.0, math.cos(msg.roll) * math.cos(msg.pitch))))
            )
            self.tilts.t_s.append(msg.time_boot_ms / 1000.0)
            self.tilts.tilt_deg.append(tilt)
        elif kind == "EXTENDED_SYS_STATE":
            self.landed_state = msg.landed_state
        elif kind == "COMMAND_ACK":
            self.acks[msg.command] = msg.result
        elif kind == "STATUSTEXT":
            print(f"anchor: vehicle: {msg.text}", file=sys.stderr)

    # -- commands -------------------------------------------------------------------------------
    def command(self, cmd: int, *params: float, timeout_s: float = 1.0, tries: int = 3) -> int:
        """COMMAND_LONG to (1, 1) until its COMMAND_ACK; the MAV_RESULT, -1 if none came."""
        p = [*params, *([0.0] * (7 - len(params)))]
        for attempt in range(tries):
            self.acks.pop(cmd, None)
            self.mav.mav.command_long_send(1, 1, cmd, attempt, *p)
            if self.wait_until(lambda: cmd in self.acks, timeout_s):
                return self.acks[cmd]
        return -1

    def request_interval(self, msg_id: int, rate_hz: float) -> None:
        """MAV_CMD_SET_MESSAGE_INTERVAL for one message [Hz]; a refusal is only reported."""
        res = self.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / rate_hz)
        if res != mavlink.MAV_RESULT_ACCEPTED:
            print(f"anchor: message {msg_id} at {rate_hz} Hz: result {res}", file=sys.stderr)


def _require(result: int, what: str) -> None:
    """Raise FlightError("refused") unless ``result`` is MAV_RESULT_ACCEPTED."""
    if result != mavlink.MAV_RESULT_ACCEPTED:
        raise FlightError("refused", f"{what}: MAV_RESULT {result}")


def _hover_target(p_enu: np.ndarray, yaw_rad: float) -> Callable[[float], Reference]:
    """A constant reference: hover at ``p_enu`` (ENU [m]) with ENU heading ``yaw_rad``."""
    z = np.zeros(3)
    ref = Reference(
        p_enu=np.asarray(p_enu, dtype=float).copy(), v_enu=z, a_enu=z, j_enu=z, yaw_rad=yaw_rad
    )
    return lambda _t: ref


def _plan_target(plan: Plan) -> Callable[[float], Reference]:
    """The plan's ENU reference at vehicle time t [s] (the last segment holds forever)."""
    return lambda t: plan.reference(t)[1]


# -- the flight ---------------------------------------------------------------------------------
@dataclass
class Flight:
    """What a flight leaves for the metrics: the plan, times on the vehicle clock [s]."""

    autopilot: str = "?"
    plan: Plan | None = None
    armed_at_s: float = math.nan
    airborne_at_s: float = math.nan
    outcome: str = "?"
    text: str = ""


def fly(vehicle: Vehicle, mission_path: Path, deadline_mono_s: float, flight: Flight) -> None:
    """Take-off, trajectory, landing and disarm; fills ``flight``; raises FlightError."""
    mission = load_mission(mission_path)
    if not vehicle.wait_until(lambda: vehicle.autopilot is not None, HEARTBEAT_TIMEOUT_S):
        raise FlightError("no_heartbeat", f"no autopilot HEARTBEAT in {HEARTBEAT_TIMEOUT_S} s")
    px4 = vehicle.autopilot == mavlink.MAV_AUTOPILOT_PX4
    ardu = vehicle.autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
    if not (px4 or ardu):
        raise FlightError(
            "unsupported", f"autopilot {vehicle.autopilot} is neither PX4 nor ArduPilot"
        )
    flight.autopilot = "px4" if px4 else "ardupilot"
    vehicle.request_interval(mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED, RATE_HZ)
    vehicle.request_interval(mavlink.MAVLINK_MSG_ID_ATTITUDE, RATE_HZ)
    vehicle.request_interval(mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, 5.0)
    if not vehicle.wait_until(lambda: vehicle.lpos_t_s is not None, 5.0):
        raise FlightError("no_state", "no LOCAL_POSITION_NED in 5 s")
    yaw = float(Plan(mission, vehicle.p_enu, 0.0).yaw_rad)  # the plan's heading, ENU [rad]

    if px4:
        vehicle.target = _hover_target(vehicle.p_enu, yaw)
        vehicle.pump(PRESTREAM_S)
        _require(vehicle.command(mavlink.MAV_CMD_DO_SET_MODE, 1, PX4_OFFBOARD, 0), "OFFBOARD")
        if not vehicle.wait_until(lambda: (vehicle.custom_mode >> 16) & 0xFF == PX4_OFFBOARD, 3.0):
            raise FlightError("refused", "HEARTBEAT does not confirm OFFBOARD")
    else:
        _require(vehicle.command(mavlink.MAV_CMD_DO_SET_MODE, 1, ARDU_GUIDED), "GUIDED")
        if not vehicle.wait_until(lambda: vehicle.custom_mode == ARDU_GUIDED, 3.0):
            raise FlightError("refused", "HEARTBEAT does not confirm GUIDED")
    _require(vehicle.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1), "arm")
    # as fly does: take-off from the latest local position at the arming ACK, vehicle clock
    plan = Plan(mission, vehicle.p_enu, vehicle.lpos_t_s)
    flight.plan, flight.armed_at_s = plan, vehicle.lpos_t_s
    ground = plan.ground_enu
    print(f"anchor: {flight.autopilot} armed, taking off from {np.round(ground, 3).tolist()} m")

    def airborne() -> bool:  # estimated height above the ground point
        return vehicle.p_enu[2] > ground[2] + AIRBORNE_HEIGHT_M

    if px4:
        vehicle.target = _plan_target(plan)
    else:
        height = float(plan.trajectory.reference(0.0).p_enu[2] - ground[2])
        _require(vehicle.command(mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, height), "take-off")
        lifted = vehicle.wait_until(
            lambda: (
                vehicle.landed_state
                not in (mavlink.MAV_LANDED_STATE_ON_GROUND, mavlink.MAV_LANDED_STATE_UNDEFINED)
                or airborne()
            ),
            AIRBORNE_TIMEOUT_S,
        )
        if not lifted:
            raise FlightError("no_takeoff", f"not airborne {AIRBORNE_TIMEOUT_S} s after take-off")
        vehicle.target = _plan_target(plan)
    if not vehicle.wait_until(airborne, AIRBORNE_TIMEOUT_S):
        raise FlightError("no_takeoff", f"not {AIRBORNE_HEIGHT_M} m up in {AIRBORNE_TIMEOUT_S} s")
    flight.airborne_at_s = vehicle.lpos_t_s
    trajectory_end = plan.trajectory_t0_s + plan.trajectory_duration_s

    def flying(t_end_s: float) -> None:  # stream until vehicle time t_end_s [s]
        def done() -> bool:
            if not vehicle.armed:
                raise FlightError("disarmed_in_flight", "the vehicle disarmed in flight")
            return vehicle.vehicle_time_s() >= t_end_s

        if not vehicle.wait_until(done, max(0.0, deadline_mono_s - time.monotonic())):
            raise FlightError("duration_limit", "--duration-limit reached")

    flying(trajectory_end)
    print(f"anchor: trajectory done at vehicle time {trajectory_end:.2f} s, landing")
    if px4:
        flying(plan.nominal_end_s)  # the plan's descent to below the ground
        vehicle.target = None
        _require(
            vehicle.command(
                mavlink.MAV_CMD_NAV_LAND, 0, 0, 0, math.nan, math.nan, math.nan, math.nan
            ),
            "land",
        )
    else:
        vehicle.target = None
        _require(vehicle.command(mavlink.MAV_CMD_DO_SET_MODE, 1, ARDU_LAND), "LAND")
    wait_disarm(vehicle, DISARM_TIMEOUT_S)
    flight.outcome = "landed"


def wait_disarm(vehicle: Vehicle, timeout_s: float) -> None:
    """Wait for the disarm; once the vehicle says it is on the ground, ask for it (0.5 s)."""
    end = time.monotonic() + timeout_s
    while vehicle.armed:
        if time.monotonic() >= end:
            raise FlightError("not_disarmed", f"still armed {timeout_s} s after the landing began")
        if vehicle.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND:
            vehicle.mav.mav.command_long_send(
                1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, 0, 0, 0, 0, 0, 0
            )
        vehicle.wait_until(lambda: not vehicle.armed, 0.5)


def land_now(vehicle: Vehicle, flight: Flight) -> None:
    """After a FlightError while armed: the autopilot's landing mode, then wait for disarm."""
    vehicle.target = None
    try:
        if vehicle.autopilot == mavlink.MAV_AUTOPILOT_PX4:
            vehicle.command(
                mavlink.MAV_CMD_NAV_LAND, 0, 0, 0, math.nan, math.nan, math.nan, math.nan
            )
        else:
            vehicle.command(mavlink.MAV_CMD_DO_SET_MODE, 1, ARDU_LAND)
        wait_disarm(vehicle, DISARM_TIMEOUT_S)
    except FlightError as exc:
        flight.text += f"; {exc}"


# -- metrics ------------------------------------------------------------------------------------
def window_errors(plan: Plan, t_s: np.ndarray, p_enu: np.ndarray) -> np.ndarray:
    """|p - p_ref| [m] at the samples in fly's metrics window: trajectory time in
    [SETTLE_S, trajectory_duration_s]; ``t_s`` vehicle time [s], ``p_enu`` local ENU [m]."""
    tt = t_s - plan.trajectory_t0_s
    ok = (tt >= SETTLE_S) & (tt <= plan.trajectory_duration_s + 1e-9)
    if not ok.any():
        return np.zeros(0)
    ref = np.array([plan.reference(float(t))[1].p_enu for t in t_s[ok]])
    return np.linalg.norm(p_enu[ok] - ref, axis=1)


def error_stats(err: np.ndarray) -> dict[str, float | int | None]:
    """rmse_m, max_err_m, samples of position errors [m] (None when empty)."""
    if err.size == 0:
        return {"rmse_m": None, "max_err_m": None, "samples": 0}
    return {
        "rmse_m": float(np.sqrt(np.mean(err**2))),
        "max_err_m": float(err.max()),
        "samples": int(err.size),
    }


def _wait_readable(
    paths: Callable[[], list[Path]], read: Callable[[Path], object], timeout_s: float
) -> object:
    """The newest of ``paths()`` read with ``read``, retried until ``timeout_s`` [s] (the
    autopilot may still be closing its log)."""
    end = time.monotonic() + timeout_s
    while True:
        found = sorted(paths(), key=lambda p: p.stat().st_mtime)
        try:
            if not found:
                raise FileNotFoundError("no log file yet")
            return read(found[-1])
        except Exception:
            if time.monotonic() >= end:
                raise
            time.sleep(1.0)


def px4_truth(workdir: Path, timeout_s: float = 15.0) -> tuple[np.ndarray, np.ndarray, str]:
    """PX4 SIH ground truth in EKF2's local frame from ``workdir/log/*/*.ulg``.

    ``vehicle_global_position_groundtruth`` (lat, lon [deg], alt [m AMSL]) projected about
    EKF2's origin (``vehicle_local_position`` ref_lat, ref_lon, ref_alt), as PX4's map
    projection does for metres-scale offsets. Returns (t_s vehicle time (N,), p_enu (N, 3)
    [m], log path); the ULog timestamps [us] are on the LOCAL_POSITION_NED clock.
    """
    from pyulog import ULog

    def read(path: Path) -> tuple[ULog, Path]:
        topics = ["vehicle_global_position_groundtruth", "vehicle_local_position"]
        ulog = ULog(str(path), topics)
        gt = ulog.get_dataset("vehicle_global_position_groundtruth").data
        if gt["timestamp"].size == 0:
            raise ValueError("no ground truth samples")
        return ulog, path

    ulog, path = _wait_readable(lambda: list(workdir.glob("log/*/*.ulg")), read, timeout_s)
    gt = ulog.get_dataset("vehicle_global_position_groundtruth").data
    lp = ulog.get_dataset("vehicle_local_position").data
    valid = np.flatnonzero(lp["xy_global"].astype(bool) & lp["z_global"].astype(bool))
    if valid.size == 0:
        raise ValueError(f"{path}: EKF2 has no global origin")
    k = valid[-1]
    lat0, lon0, alt0 = (
        math.radians(lp["ref_lat"][k]),
        math.radians(lp["ref_lon"][k]),
        float(lp["ref_alt"][k]),
    )
    lat = np.radians(gt["lat"].astype(float))
    lon = np.radians(gt["lon"].astype(float))
    north = PX4_EARTH_RADIUS_M * (lat - lat0)
    east = PX4_EARTH_RADIUS_M * math.cos(lat0) * (lon - lon0)
    down = -(gt["alt"].astype(float) - alt0)
    p_ned = np.stack([north, east, down], axis=1)
    return gt["timestamp"] / 1e6, ned_to_enu(p_ned), str(path)


def ardupilot_truth(workdir: Path, timeout_s: float = 15.0) -> tuple[np.ndarray, np.ndarray, str]:
    """ArduPilot SITL ground truth in the EKF's local frame from ``workdir/logs/*.BIN``.

    SIM2 (PN, PE, PD [m] from the simulator's home, doubles) shifted by the home -> EKF
    origin offset, the mean over the flight of SIM's geodetic position (Lat, Lng [deg],
    Alt [m AMSL]) about ORGN type 0 (the EKF origin, as ArduPilot's Location does) minus
    SIM2 interpolated to SIM's time. Returns (t_s vehicle time (N,), p_enu (N, 3) [m], log
    path); TimeUS is on the LOCAL_POSITION_NED clock.
    """
    from pymavlink import DFReader

    def read(path: Path) -> tuple[dict[str, list], Path]:
        log = DFReader.DFReader_binary(str(path), zero_time_base=True)
        out: dict[str, list] = {"SIM": [], "SIM2": [], "ORGN": []}
        while (m := log.recv_match(type=["SIM", "SIM2", "ORGN"])) is not None:
            kind = m.get_type()
            if kind == "SIM":
                out[kind].append((m.TimeUS, m.Lat, m.Lng, m.Alt))
            elif kind == "SIM2":
                out[kind].append((m.TimeUS, m.PN, m.PE, m.PD))
            elif m.Type == 0:
                out[kind].append((m.Lat, m.Lng, m.Alt))
        if not (out["SIM"] and out["SIM2"] and out["ORGN"]):
            raise ValueError(f"{path}: no SIM, SIM2 or ORGN")
        return out, path

    data, path = _wait_readable(lambda: list(workdir.glob("logs/*.BIN")), read, timeout_s)
    lat0, lon0, alt0 = data["ORGN"][-1]
    sim = np.asarray(data["SIM"], dtype=float)
    sim2 = np.asarray(data["SIM2"], dtype=float)
    geo_ned = np.stack(
        [
            (sim[:, 1] - lat0) * 1e7 * ARDU_LATLON_TO_M,
            (sim[:, 2] - lon0) * 1e7 * ARDU_LATLON_TO_M * math.cos(math.radians(lat0)),
            -(sim[:, 3] - alt0),
        ],
        axis=1,
    )
    rel = np.stack([np.interp(sim[:, 0], sim2[:, 0], sim2[:, i]) for i in (1, 2, 3)], axis=1)
    offset = np.mean(geo_ned - rel, axis=0)
    return sim2[:, 0] / 1e6, ned_to_enu(sim2[:, 1:4] + offset), str(path)


def truth_metrics(flight: Flight) -> dict[str, object]:
    """Errors of the true position against the reference over the metrics window."""
    plan = flight.plan
    try:
        if flight.autopilot == "px4":
            workdir = os.environ.get("PX4_SIH_WORKDIR")
            reader = px4_truth
        else:
            workdir = os.environ.get("ARDUCOPTER_SITL_WORKDIR")
            reader = ardupilot_truth
        if not workdir:
            return {"error": "no PX4_SIH_WORKDIR / ARDUCOPTER_SITL_WORKDIR (not run by a launcher)"}
        t, p, path = reader(Path(workdir))
    except Exception as exc:  # a missing or unreadable log is a result, not a crash
        return {"error": f"{type(exc).__name__}: {exc}"}
    return {**error_stats(window_errors(plan, t, p)), "log": path}


# -- command line -------------------------------------------------------------------------------
def _interrupt(signum: int, _frame: object) -> None:
    """SIGTERM (the launchers forward theirs) lands like Ctrl-C does."""
    raise KeyboardInterrupt(signal.Signals(signum).name)


def main(argv: list[str] | None = None) -> int:
    """Fly, print and write the JSON; 0 on a landed, disarmed flight."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--connect", required=True, help="pymavlink connection string")
    ap.add_argument("--mission", required=True, type=Path, help="mission YAML")
    ap.add_argument("--out", type=Path, help="JSON result file")
    ap.add_argument(
        "--duration-limit", type=float, default=180.0, help="wall-clock limit of the run [s]"
    )
    args = ap.parse_args(argv)
    signal.signal(signal.SIGTERM, _interrupt)
    start = time.monotonic()
    deadline = start + args.duration_limit
    vehicle = Vehicle(args.connect)
    flight = Flight()
    try:
        fly(vehicle, args.mission, deadline, flight)
    except FlightError as exc:
        flight.outcome, flight.text = exc.outcome, str(exc)
        print(f"anchor: {exc.outcome}: {exc}", file=sys.stderr)
        if vehicle.armed:
            land_now(vehicle, flight)
    except KeyboardInterrupt:
        flight.outcome, flight.text = "interrupted", "interrupted"
        if vehicle.armed:
            land_now(vehicle, flight)
    result: dict[str, object] = {
        "autopilot": flight.autopilot,
        "mission": str(args.mission),
        "connect": args.connect,
        "outcome": flight.outcome,
        "text": flight.text,
        "setpoints_sent": vehicle.sent,
    }
    plan = flight.plan
    if plan is not None:
        t, p = vehicle.samples.arrays()
        trajectory_end = plan.trajectory_t0_s + plan.trajectory_duration_s
        result.update(error_stats(window_errors(plan, t, p)))
        result.update(
            {
                "window": f"trajectory time [{SETTLE_S}, {plan.trajectory_duration_s}] s",
                "max_tilt_deg": vehicle.tilts.max_between(plan.trajectory_t0_s, trajectory_end),
                "max_tilt_flight_deg": vehicle.tilts.max_between(flight.armed_at_s, math.inf),
                "time_to_airborne_s": flight.airborne_at_s - flight.armed_at_s,
                "armed_at_vehicle_s": flight.armed_at_s,
                "trajectory_t0_vehicle_s": plan.trajectory_t0_s,
                "ground_enu_m": plan.ground_enu.tolist(),
                "truth": truth_metrics(flight) if not vehicle.armed else {"error": "still armed"},
            }
        )
    result = {
        k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in result.items()
    }
    text = json.dumps(result, indent=2)
    print(text)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text + "\n")
    return 0 if flight.outcome == "landed" and not vehicle.armed else 1


if __name__ == "__main__":
    sys.exit(main())
