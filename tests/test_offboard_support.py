"""A scripted MAVLink vehicle (pymavlink, 127.0.0.1) and a small controller for the offboard
tests, plus the tests of the fake itself.

:class:`FakeVehicle` is a thread that behaves like the parts of PX4 / ArduPilot the offboard
process relies on: HEARTBEAT (autopilot 12 or 3, custom modes), COMMAND_ACK for every
COMMAND_LONG (SET_MESSAGE_INTERVAL, DO_SET_MODE with PX4's "setpoints must stream first"
rule, arm / disarm, NAV_LAND), PARAM_VALUE, TIMESYNC answers, and ODOMETRY. Its physics is
a point mass whose attitude follows the SET_ATTITUDE_TARGET attitude at once (or integrates
the commanded rates), with thrust ``T_max (f u^2 + (1 - f) u)`` and a ground at z = 0. It
runs in lockstep: one 4 ms step per setpoint, or the wall time elapsed when none comes for
20 ms. Knobs let a test drop state, go silent or corrupt values, send HIGHRES_IMU (the true
specific force), play a land detector that never agrees (EXTENDED_SYS_STATE IN_AIR, only a
forced disarm accepted), and let the height estimate drift after touchdown or stick while
the vehicle hovers. The real simulator is
``mcopter-sim``; this fake only exists so that link-layer tests need nothing else.
"""

from __future__ import annotations

import math
import os
import socket
import threading
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

os.environ["MAVLINK20"] = "1"
from mcopter_offboard import frames
from mcopter_offboard.control.interface import Reference, Setpoint, VehicleState
from mcopter_offboard.offboard.link.mav import mavlink, mavutil

PX4_OFFBOARD_MODE = 6 << 16
PX4_POSCTL_MODE = 3 << 16
PX4_LAND_MODE = (4 << 16) | (6 << 24)
AP_GUIDED_NOGPS, AP_LAND, AP_STABILIZE = 20, 9, 0
MAX_THRUST_N = 2.98e-5 * 900.0**2 * 4  # paper_quad: b w_max^2 n
MASS_KG = 4.9
G = 9.81


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass
class Knobs:
    """What a test can change while the fake runs."""

    drop_state: bool = False  # stop ODOMETRY, keep HEARTBEAT
    silent: bool = False  # send nothing at all
    nan_state: bool = False  # ODOMETRY with NaN position
    refuse_mode: bool = False
    refuse_arm: bool = False
    ignore_commands: bool = False
    ignore_disarm: bool = False  # no answer to a disarm command, stay armed
    spike_kind: str = ""  # "rate" or "tilt": report a wrong value ...
    spike_until_t: float = -math.inf  # ... until this simulated time
    #: everything the fake sends leaves this long late (a one-way link latency) [s]
    delay_s: float = 0.0
    #: the next ODOMETRY only is forged: "time" (time_usec 1e15), "tilt" (60 deg roll) or
    #: "position" (+100 m east); "position_offset": every later one is 100 m east
    forge: str = ""
    #: the attitude turns towards the SET_ATTITUDE_TARGET attitude at this rate at most:
    #: 0.2 rad a 4 ms step, nearly at once but within what the plausibility check allows
    max_rotation_rate_rad_s: float = 50.0
    forge_offset_m: float = 100.0  # the east offset of "position" / "position_offset" [m]
    #: each ODOMETRY is followed by a HEARTBEAT (POSCTL, disarmed) and an ODOMETRY 100 m east
    #: from this component of the vehicle's system (0: none)
    foreign_component: int = 0
    #: HIGHRES_IMU at 50 Hz: the true specific force, body FRD [m/s^2]
    imu: bool = False
    #: a land detector that never agrees: EXTENDED_SYS_STATE IN_AIR at 10 Hz and a disarm
    #: refused (TEMPORARILY_REJECTED) unless forced (param2 21196), as PX4's Commander does
    land_detector_in_air: bool = False
    #: after touching down from a flight, the reported height climbs at this rate [m/s]
    #: (and so does the reported vertical speed): PX4 SIH's EKF2 after an impact
    drift_up_m_s: float = 0.0
    #: coming down below this true height after 0.3 m above it [m], the vehicle hovers there
    #: on its rotors and the reported position stays what it was, the velocity 0 (stuck)
    stuck_hover_m: float | None = None


@dataclass
class Record:
    """What the fake received, for assertions."""

    setpoints: list = field(default_factory=list)  # (wall mono, sim t, msg)
    commands: list = field(default_factory=list)  # (command, params)
    intervals: dict = field(default_factory=dict)  # msg id -> interval us
    signed_frames: int = 0
    unsigned_frames: int = 0
    heartbeats_from_client: int = 0


class FakeVehicle(threading.Thread):
    """Scripted vehicle sending to ``udpout:127.0.0.1:port`` (the client listens)."""

    def __init__(
        self,
        port: int,
        *,
        autopilot: str = "px4",
        params: dict[str, float] | None = None,
        dt_s: float = 0.004,
        signing_key: bytes | None = None,
        clock_offset_s: float = 0.0,
        version: tuple[int, int] | None = (1, 14),
        custom_version: bytes = b"",
    ) -> None:
        super().__init__(daemon=True)
        self.conn = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{port}", source_system=1, source_component=1, dialect="ardupilotmega"
        )
        if signing_key is not None:
            self.conn.setup_signing(signing_key, sign_outgoing=True)
        self.px4 = autopilot == "px4"
        hover = MASS_KG * G / MAX_THRUST_N  # the thrust input is linear in force
        self.params = {"MPC_THR_HOVER": hover, "MOT_THST_HOVER": hover, "ATC_ANGLE_BOOST": 0.0}
        self.params.update(MC_ROLL_P=6.5, MC_PITCH_P=6.5, MC_YAW_P=2.8)
        self.params.update(ATC_ANG_RLL_P=4.5, ATC_ANG_PIT_P=4.5, ATC_ANG_YAW_P=4.5)
        self.params.update(params or {})
        self.dt = dt_s
        self.clock_offset_s = clock_offset_s
        self.version = version
        self.custom_version = custom_version
        self.knobs = Knobs()
        self.rec = Record()
        self.custom_mode = PX4_POSCTL_MODE if self.px4 else AP_STABILIZE
        self.armed = False
        self.t = 0.0
        self.p = np.zeros(3)
        self.v = np.zeros(3)
        self.q = np.array([1.0, 0.0, 0.0, 0.0])  # q_enu_flu
        self.w = np.zeros(3)
        self.u = 0.0
        self.first_setpoint_t: float | None = None
        self.last_setpoint_t = -math.inf
        self.odo_interval = 1.0 / 30.0
        self.next_odo = 0.0
        self.landing = False
        self.flown = False  # has been 0.3 m up
        self.peak_m = 0.0  # the highest true height so far
        self.touchdown_t: float | None = None  # first ground contact after flying
        self.stuck: tuple[np.ndarray, np.ndarray] | None = None  # reported p, v (ENU)
        self.disarmed_at_height_m: float | None = None  # true height at our disarm
        self.f_enu = np.array([0.0, 0.0, G])  # true specific force [m/s^2]
        self.next_imu = 0.0
        self.next_sys_state = 0.0
        self.forged: list[str] = []  # what was forged, in order
        self._delayed: list[tuple[float, object]] = []  # (due wall time, message)
        self._halt = threading.Event()
        self._last_hb = -math.inf
        self._last_step_wall = time.monotonic()

    # -- control ------------------------------------------------------------------------------
    def stop(self) -> None:
        self._halt.set()
        self.join(timeout=2.0)
        self.conn.close()

    def run(self) -> None:
        while not self._halt.is_set():
            now = time.monotonic()
            if now - self._last_hb >= 0.2:
                self._last_hb = now
                self._heartbeat()
            stepped = False
            if self.conn.select(0.005):
                while True:
                    m = self.conn.recv_msg()
                    if m is None:
                        break
                    stepped |= self._handle(m)
            now = time.monotonic()
            if not stepped and now - self._last_step_wall > 0.02:
                self._step(min(now - self._last_step_wall, 0.05))
            while self._delayed and self._delayed[0][0] <= time.monotonic():
                self.conn.mav.send(self._delayed.pop(0)[1])

    # -- messages -----------------------------------------------------------------------------
    def _send(self, msg: object) -> None:
        if self.knobs.silent:
            return
        if self.knobs.delay_s > 0.0:
            self._delayed.append((time.monotonic() + self.knobs.delay_s, msg))
        else:
            self.conn.mav.send(msg)

    def _heartbeat(self) -> None:
        base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if self.armed:
            base |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        ap = mavlink.MAV_AUTOPILOT_PX4 if self.px4 else mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
        self._send(
            self.conn.mav.heartbeat_encode(
                mavlink.MAV_TYPE_QUADROTOR, ap, base, self.custom_mode, mavlink.MAV_STATE_STANDBY
            )
        )

    def _handle(self, m: object) -> bool:
        kind = m.get_type()
        if kind == "BAD_DATA":
            return False
        if m.get_signed():
            self.rec.signed_frames += 1
        else:
            self.rec.unsigned_frames += 1
        if kind == "HEARTBEAT":
            self.rec.heartbeats_from_client += 1
        elif kind == "COMMAND_LONG":
            self._command(m)
        elif kind == "PARAM_REQUEST_READ":
            name = m.param_id if isinstance(m.param_id, str) else m.param_id.decode()
            if name in self.params:
                self._send(
                    self.conn.mav.param_value_encode(
                        name.encode(), self.params[name], mavlink.MAV_PARAM_TYPE_REAL32, 1, 0
                    )
                )
        elif kind == "TIMESYNC" and m.tc1 == 0:
            self._send(
                self.conn.mav.timesync_encode(int((self.t + self.clock_offset_s) * 1e9), m.ts1)
            )
        elif kind == "SET_ATTITUDE_TARGET":
            self._setpoint(m)
            return True
        elif kind == "SET_ACTUATOR_CONTROL_TARGET":
            self._actuators(m)
            return True
        return False

    def _ack(self, command: int, result: int) -> None:
        self._send(self.conn.mav.command_ack_encode(command, result, 0, 0, 255, 191))

    def _command(self, m: object) -> None:
        params = (m.param1, m.param2, m.param3, m.param4, m.param5, m.param6, m.param7)
        self.rec.commands.append((m.command, params))
        if self.knobs.ignore_commands:
            return
        ok, rej = mavlink.MAV_RESULT_ACCEPTED, mavlink.MAV_RESULT_TEMPORARILY_REJECTED
        if m.command == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
            self.rec.intervals[int(m.param1)] = m.param2
            if int(m.param1) == mavlink.MAVLINK_MSG_ID_ODOMETRY and m.param2 > 0:
                self.odo_interval = m.param2 * 1e-6
            self._ack(m.command, ok)
        elif m.command == mavlink.MAV_CMD_DO_SET_MODE:
            self._ack(m.command, self._set_mode(int(m.param2), int(m.param3)))
        elif m.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            if m.param1 == 0.0 and self.knobs.ignore_disarm:
                return
            if m.param1 == 1.0 and self.knobs.refuse_arm:
                self._ack(m.command, mavlink.MAV_RESULT_DENIED)
                return
            forced = round(m.param2) == 21196
            if m.param1 == 0.0 and self.knobs.land_detector_in_air and not forced:
                self._ack(m.command, mavlink.MAV_RESULT_TEMPORARILY_REJECTED)
                return
            if m.param1 == 0.0 and self.armed:
                self.disarmed_at_height_m = float(self.p[2])
            self.armed = m.param1 == 1.0
            self._ack(m.command, ok)
            self._heartbeat()
        elif m.command == mavlink.MAV_CMD_REQUEST_MESSAGE and self.version is not None:
            self._ack(m.command, ok)
            major, minor = self.version
            custom = list(self.custom_version.ljust(8, b"\x00"))
            self._send(
                self.conn.mav.autopilot_version_encode(
                    0, (major << 24) | (minor << 16), 0, 0, 0, custom, [0] * 8, [0] * 8, 0, 0, 0
                )
            )
        elif m.command == mavlink.MAV_CMD_NAV_LAND:
            self.custom_mode, self.landing = PX4_LAND_MODE, True
            self.knobs.stuck_hover_m, self.stuck = None, None  # it lands on its own estimate
            self._ack(m.command, ok)
        else:
            self._ack(m.command, rej)

    def _set_mode(self, main: int, sub: int) -> int:
        if self.knobs.refuse_mode:
            return mavlink.MAV_RESULT_TEMPORARILY_REJECTED
        if self.px4:
            streamed = self.first_setpoint_t is not None and self.t - self.first_setpoint_t >= 1.0
            if main == 6 and not (streamed and self.t - self.last_setpoint_t < 0.5):
                return mavlink.MAV_RESULT_TEMPORARILY_REJECTED
            self.custom_mode = (main << 16) | (sub << 24)
        else:
            self.custom_mode = main
            self.landing = main == AP_LAND
        self._heartbeat()
        return mavlink.MAV_RESULT_ACCEPTED

    def in_offboard(self) -> bool:
        return self.custom_mode == (PX4_OFFBOARD_MODE if self.px4 else AP_GUIDED_NOGPS)

    def _setpoint(self, m: object) -> None:
        self.rec.setpoints.append((time.monotonic(), self.t, m))
        if self.first_setpoint_t is None:
            self.first_setpoint_t = self.t
        self.last_setpoint_t = self.t
        if self.in_offboard():
            self.u = float(m.thrust)
            if m.type_mask & 128:  # rates
                self.w = frames.frd_to_flu([m.body_roll_rate, m.body_pitch_rate, m.body_yaw_rate])
            else:
                self._slew(frames.q_enu_flu_from_ned_frd(np.array(m.q)))
                self.w = np.zeros(3)
        self._step(self.dt)

    def _slew(self, q_cmd: np.ndarray) -> None:
        """Turn towards ``q_cmd`` by at most ``max_rotation_rate_rad_s`` x one step."""
        q_cmd = q_cmd if float(np.dot(q_cmd, self.q)) >= 0.0 else -q_cmd
        dq = frames.quat_multiply(self.q * np.array([1.0, -1.0, -1.0, -1.0]), q_cmd)
        angle = 2.0 * math.acos(min(1.0, abs(float(dq[0]))))
        limit = self.knobs.max_rotation_rate_rad_s * self.dt
        if angle <= limit:
            self.q = q_cmd
            return
        axis = dq[1:] / np.linalg.norm(dq[1:])
        step = np.concatenate([[math.cos(0.5 * limit)], math.sin(0.5 * limit) * axis])
        q = frames.quat_multiply(self.q, step)
        self.q = q / np.linalg.norm(q)

    def _actuators(self, m: object) -> None:
        """Group 0: thrust only (level flight); group 1: collective from the rotor speeds."""
        self.rec.setpoints.append((time.monotonic(), self.t, m))
        if self.first_setpoint_t is None:
            self.first_setpoint_t = self.t
        self.last_setpoint_t = self.t
        if self.in_offboard():
            if m.group_mlx == 0:
                self.u = float(m.controls[3])
            else:  # rotor speeds: relative thrust = mean (w / w_max)^2
                self.u = float(np.mean(np.square(m.controls[:4])))
        self._step(self.dt)

    # -- physics --------------------------------------------------------------------------------
    def _step(self, dt: float) -> None:
        self._last_step_wall = time.monotonic()
        if np.any(self.w):
            half = 0.5 * dt * self.w
            dq = np.concatenate([[1.0], half])
            self.q = frames.quat_multiply(self.q, dq / np.linalg.norm(dq))
        knobs = self.knobs
        stuck_at = knobs.stuck_hover_m
        if stuck_at is not None and self.peak_m > stuck_at + 0.3 and self.p[2] < stuck_at:
            self.stuck = self.stuck or (self.p.copy(), np.zeros(3))
        if self.stuck is not None:  # hovering on its rotors, whatever it is told
            self.v = np.zeros(3)
            self.f_enu = np.array([0.0, 0.0, G])
        elif self.landing:
            self.v = np.array([0.0, 0.0, -0.5])
            self.f_enu = np.array([0.0, 0.0, G])
        else:
            rel = self.u if self.armed else 0.0
            zb = frames.quat_rotate(self.q, [0.0, 0.0, 1.0])
            self.f_enu = MAX_THRUST_N * rel / MASS_KG * zb
            self.v = self.v + (self.f_enu - np.array([0.0, 0.0, G])) * dt
        self.p = self.p + self.v * dt
        self.flown |= bool(self.p[2] > 0.3)
        self.peak_m = max(self.peak_m, float(self.p[2]))
        if self.p[2] <= 0.0:
            self.p[2] = 0.0
            if self.f_enu[2] < G:  # the ground bears the rest of the weight
                self.f_enu = np.array([0.0, 0.0, G])
            self.v = np.zeros(3)
            if self.flown and self.touchdown_t is None:
                self.touchdown_t = self.t
            if self.landing:
                self.armed, self.landing = False, False
        self.t += dt
        if self.t + 1e-9 >= self.next_odo:
            self.next_odo = self.t + self.odo_interval - 1e-9
            self._odometry()
        if knobs.imu and self.t + 1e-9 >= self.next_imu:
            self.next_imu = self.t + 0.02 - 1e-9
            self._imu()
        if knobs.land_detector_in_air and self.t + 1e-9 >= self.next_sys_state:
            self.next_sys_state = self.t + 0.1 - 1e-9
            landed = (
                mavlink.MAV_LANDED_STATE_IN_AIR
                if self.armed
                else mavlink.MAV_LANDED_STATE_ON_GROUND
            )
            self._send(self.conn.mav.extended_sys_state_encode(0, landed))

    def _imu(self) -> None:
        """HIGHRES_IMU: the specific force in body FRD (gyro, the body rates)."""
        f_flu = Rotation.from_quat(self.q[[1, 2, 3, 0]]).inv().apply(self.f_enu)
        f = frames.flu_to_frd(f_flu)
        w = frames.flu_to_frd(self.w)
        t_usec = int((self.t + self.clock_offset_s) * 1e6)
        self._send(
            self.conn.mav.highres_imu_encode(
                t_usec, *map(float, f), *map(float, w), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 20.0, 63
            )
        )

    def _reported(self) -> tuple[np.ndarray, np.ndarray]:
        """The position and velocity the estimate reports (ENU): the truth, drifting up after
        touchdown (``drift_up_m_s``), or stuck (``stuck_hover_m``)."""
        if self.stuck is not None:
            return self.stuck
        drift = self.knobs.drift_up_m_s
        if drift and self.touchdown_t is not None:
            up = np.array([0.0, 0.0, drift])
            return self.p + up * (self.t - self.touchdown_t), self.v + up
        return self.p, self.v

    def _odometry(self) -> None:
        if self.knobs.drop_state:
            return
        p_enu, v_enu = self._reported()
        p = frames.enu_to_ned(p_enu)
        if self.knobs.nan_state:
            p = np.full(3, np.nan)
        v = frames.enu_to_ned(v_enu)
        q_report, w_report = self.q, self.w
        if self.t < self.knobs.spike_until_t and self.knobs.spike_kind == "rate":
            w_report = np.array([0.0, 6.0, 0.0])  # 6 rad/s pitch rate (limit 5)
        if self.t < self.knobs.spike_until_t and self.knobs.spike_kind == "tilt":
            q_report = np.array([math.cos(0.45), math.sin(0.45), 0.0, 0.0])  # 51.6 deg roll
        t_usec = int((self.t + self.clock_offset_s) * 1e6)
        forge, self.knobs.forge = self.knobs.forge, ""
        if forge == "position_offset":
            self.knobs.forge = forge
        if forge:
            self.forged.append(forge)
        if forge == "time":
            t_usec = 10**15
        elif forge == "tilt":  # 60 deg roll
            q_report = np.array([math.cos(math.radians(30)), math.sin(math.radians(30)), 0, 0])
        elif forge in ("position", "position_offset"):
            p = p + frames.enu_to_ned([self.knobs.forge_offset_m, 0.0, 0.0])
        q = frames.q_ned_frd_from_enu_flu(q_report)
        w = frames.flu_to_frd(w_report)
        nan21 = [float("nan")] * 21
        self._send(
            self.conn.mav.odometry_encode(
                t_usec,
                mavlink.MAV_FRAME_LOCAL_NED,
                mavlink.MAV_FRAME_LOCAL_NED,
                *map(float, p),
                [float(c) for c in q],
                *map(float, v),
                *map(float, w),
                nan21,
                nan21,
            )
        )
        if self.knobs.foreign_component:
            self._foreign(t_usec, p + frames.enu_to_ned([100.0, 0.0, 0.0]), [float(c) for c in q])

    def _foreign(self, t_usec: int, p_ned: np.ndarray, q: list[float]) -> None:
        """A HEARTBEAT (POSCTL, disarmed) and an ODOMETRY from another component."""
        mav = self.conn.mav
        own, mav.srcComponent = mav.srcComponent, self.knobs.foreign_component
        try:
            ap = mavlink.MAV_AUTOPILOT_PX4 if self.px4 else mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
            custom = PX4_POSCTL_MODE if self.px4 else AP_STABILIZE
            self._send(
                mav.heartbeat_encode(
                    mavlink.MAV_TYPE_QUADROTOR,
                    ap,
                    mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                    custom,
                    mavlink.MAV_STATE_STANDBY,
                )
            )
            nan21 = [float("nan")] * 21
            frame = mavlink.MAV_FRAME_LOCAL_NED
            zero = (0.0, 0.0, 0.0)
            self._send(
                mav.odometry_encode(
                    t_usec, frame, frame, *map(float, p_ned), q, *zero, *zero, nan21, nan21
                )
            )
        finally:
            mav.srcComponent = own


#: the PD law's least vertical demand, a fraction of g (a law's rotor-speed minimum)
IDLE_FRACTION = 0.05


class PDController:
    """Position PD with gravity feed-forward -> attitude + thrust (test controller); the
    vertical demand is at least ``IDLE_FRACTION`` g (the rotors cannot pull down)."""

    name = "pd_test"

    def __init__(self, mass_kg: float = MASS_KG, kp: float = 6.0, kd: float = 4.0) -> None:
        self.m, self.kp, self.kd = mass_kg, kp, kd
        self.fault_at_s: float | None = None  # raise from this vehicle time on
        self.nan_at_s: float | None = None
        self.thrust_boost: tuple[float, float] | None = None  # (from, until): +100 N
        self.resets = 0
        self._last = None

    def reset(self) -> None:
        self.resets += 1

    def diagnostics(self) -> PDDiagnostics | None:
        return self._last

    def update(self, state: VehicleState, ref: Reference) -> Setpoint:
        if self.fault_at_s is not None and state.t_s >= self.fault_at_s:
            raise RuntimeError("injected controller fault")
        e_p = ref.p_enu - state.p_enu
        a = ref.a_enu + self.kp * e_p + self.kd * (ref.v_enu - state.v_enu) + [0.0, 0.0, G]
        a[2] = max(a[2], IDLE_FRACTION * G)  # rotors only push up
        thrust = self.m * float(np.linalg.norm(a))
        zb = a / np.linalg.norm(a)
        xc = np.array([math.cos(ref.yaw_rad), math.sin(ref.yaw_rad), 0.0])
        yb = np.cross(zb, xc)
        yb /= np.linalg.norm(yb)
        rot = np.column_stack([np.cross(yb, zb), yb, zb])
        x, y, z, w = Rotation.from_matrix(rot).as_quat()
        self._last = PDDiagnostics(e_p=e_p, thrust_n=thrust)
        if (
            self.thrust_boost is not None
            and self.thrust_boost[0] <= state.t_s < self.thrust_boost[1]
        ):
            thrust += 100.0
        if self.nan_at_s is not None and state.t_s >= self.nan_at_s:
            thrust = float("nan")
        omega = math.sqrt(max(thrust, 0.0) / (4 * 2.98e-5)) if math.isfinite(thrust) else thrust
        return Setpoint(
            rotor_speeds_rad_s=np.full(4, omega),
            thrust_n=thrust,
            torque_flu_nm=np.zeros(3),
            q_enu_flu_d=np.array([w, x, y, z]),
            w_flu_d=np.zeros(3),
        )


@dataclass(frozen=True)
class PDDiagnostics:
    e_p: np.ndarray
    thrust_n: float


# -- tests of the fake itself ---------------------------------------------------------------------
def test_fake_hovers_at_its_hover_thrust_parameter() -> None:
    """The fake's thrust input is linear in force, its MPC_THR_HOVER the hover point."""
    fake = FakeVehicle(free_udp_port())
    fake.armed, fake.custom_mode = True, PX4_OFFBOARD_MODE
    fake.u = fake.params["MPC_THR_HOVER"]
    fake.p = np.array([0.0, 0.0, 1.0])
    for _ in range(250):
        fake._step(0.004)
    assert abs(fake.p[2] - 1.0) < 1e-9
    fake.conn.close()


def test_fake_refuses_offboard_without_a_stream() -> None:
    fake = FakeVehicle(free_udp_port())
    assert fake._set_mode(6, 0) == mavlink.MAV_RESULT_TEMPORARILY_REJECTED
    fake.first_setpoint_t, fake.t, fake.last_setpoint_t = 0.0, 1.2, 1.19
    assert fake._set_mode(6, 0) == mavlink.MAV_RESULT_ACCEPTED
    assert fake.in_offboard()
    fake.conn.close()
