"""Telemetry messages of the simulated vehicle, in MAVLink's frames (NED / FRD).

Every ENU/FLU -> NED/FRD conversion goes through :mod:`mcopter_offboard.frames`.
Sources: ATTITUDE*, ODOMETRY's attitude, GLOBAL_POSITION_INT's heading from the
``attitude`` sensor; LOCAL_POSITION_NED, ODOMETRY, GLOBAL_POSITION_INT, GPS_RAW_INT from
``position``; HIGHRES_IMU from ``imu`` (the scenario's sensor model; exact by default), each
stamped with its sample's time of validity (ODOMETRY, the estimator's output: when the estimate
was formed). ATTITUDE_TARGET / POSITION_TARGET_LOCAL_NED /
SERVO_OUTPUT_RAW / ACTUATOR_OUTPUT_STATUS show the autopilot's setpoints and outputs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from mcopter_offboard import frames

from ..autopilot import quat
from .dialect import mavlink

if TYPE_CHECKING:
    from .core import VehicleCore

EARTH_RADIUS_M = 6371000.0
#: Earth magnetic field at PX4 SITL's default home (Zurich), NED [gauss].
MAG_NED_GAUSS = (0.2160, 0.0052, 0.4240)
NAN = float("nan")


@dataclass(frozen=True, slots=True)
class GeoOrigin:
    """Geodetic position of the local ENU origin (PX4 SITL's default home)."""

    lat_deg: float = 47.397742
    lon_deg: float = 8.545594
    alt_m: float = 488.0

    def to_global(self, p_ned: np.ndarray) -> tuple[int, int, int]:
        """(lat degE7, lon degE7, alt mm AMSL) of a local NED point (flat-earth map)."""
        lat = self.lat_deg + math.degrees(float(p_ned[0]) / EARTH_RADIUS_M)
        lon = self.lon_deg + math.degrees(
            float(p_ned[1]) / (EARTH_RADIUS_M * math.cos(math.radians(self.lat_deg)))
        )
        return round(lat * 1e7), round(lon * 1e7), round((self.alt_m - float(p_ned[2])) * 1e3)


def heartbeat_mav_type(n_rotors: int) -> int:
    """MAV_TYPE of a multirotor with ``n_rotors`` (quad 2, hexa 13, octo 14, tri 15)."""
    return {
        3: mavlink.MAV_TYPE_TRICOPTER,
        6: mavlink.MAV_TYPE_HEXAROTOR,
        8: mavlink.MAV_TYPE_OCTOROTOR,
        12: mavlink.MAV_TYPE_DODECAROTOR,
    }.get(n_rotors, mavlink.MAV_TYPE_QUADROTOR)


def euler_ned_frd(q: np.ndarray) -> tuple[float, float, float]:
    """ZYX Euler angles (roll, pitch, yaw) [rad] of a q_ned_frd (as ATTITUDE reports)."""
    w, x, y, z = (float(c) for c in q)
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


SENSOR_BITS = (
    mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO
    | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
    | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG
    | mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    | mavlink.MAV_SYS_STATUS_SENSOR_GPS
    | mavlink.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
    | mavlink.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
    | mavlink.MAV_SYS_STATUS_SENSOR_YAW_POSITION
    | mavlink.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
    | mavlink.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
    | mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    | mavlink.MAV_SYS_STATUS_AHRS
    | mavlink.MAV_SYS_STATUS_SENSOR_BATTERY
    | mavlink.MAV_SYS_STATUS_PREARM_CHECK
)


class Telemetry:
    """Builds the stream messages from a :class:`~mcopter_sim.mavlink.core.VehicleCore`."""

    def __init__(self, core: VehicleCore) -> None:
        self.core = core
        self.mav = core.mav
        self._att_cache: tuple = (None, None)
        self._pos_cache: tuple = (None, None)
        self.builders = {
            "HEARTBEAT": self.heartbeat,
            "ATTITUDE": self.attitude,
            "ATTITUDE_QUATERNION": self.attitude_quaternion,
            "HIGHRES_IMU": self.highres_imu,
            "GLOBAL_POSITION_INT": self.global_position_int,
            "LOCAL_POSITION_NED": self.local_position_ned,
            "ODOMETRY": self.odometry,
            "GPS_RAW_INT": self.gps_raw_int,
            "ATTITUDE_TARGET": self.attitude_target,
            "POSITION_TARGET_LOCAL_NED": self.position_target_local_ned,
            "SERVO_OUTPUT_RAW": self.servo_output_raw,
            "ACTUATOR_OUTPUT_STATUS": self.actuator_output_status,
            "TIMESYNC": self.timesync_request,
            "VFR_HUD": self.vfr_hud,
            "SYS_STATUS": self.sys_status,
            "EXTENDED_SYS_STATE": self.extended_sys_state,
            "SYSTEM_TIME": self.system_time,
            "HOME_POSITION": self.home_position,
            "BATTERY_STATUS": self.battery_status,
        }

    def build(self, name: str) -> mavlink.MAVLink_message | None:
        """The message of stream ``name`` now, or None if there is nothing to report."""
        return self.builders[name]()

    # -- helpers ---------------------------------------------------------------------
    @property
    def _t_ms(self) -> int:
        return round(self.core.t_s * 1e3) & 0xFFFFFFFF

    @staticmethod
    def _ms(t_s: float) -> int:
        return round(t_s * 1e3) & 0xFFFFFFFF

    @staticmethod
    def _us(t_s: float) -> int:
        return round(t_s * 1e6)

    def _att(self) -> tuple[float, np.ndarray, np.ndarray]:
        """(t, q_ned_frd, w_frd) of the newest attitude sample (converted once per sample)."""
        m = self.core.measurement("attitude")
        if self._att_cache[0] is not m:
            q_ned_frd = frames.q_ned_frd_from_enu_flu(m.q_enu_flu)
            self._att_cache = (m, (m.t_s, q_ned_frd, frames.flu_to_frd(m.w_flu)))
        return self._att_cache[1]

    def _pos(self) -> tuple[float, np.ndarray, np.ndarray]:
        """(t, p_ned, v_ned) of the newest position sample."""
        m = self.core.measurement("position")
        if self._pos_cache[0] is not m:
            self._pos_cache = (m, (m.t_s, frames.enu_to_ned(m.p_enu), frames.enu_to_ned(m.v_enu)))
        return self._pos_cache[1]

    # -- messages --------------------------------------------------------------------
    def heartbeat(self) -> mavlink.MAVLink_heartbeat_message:
        ap = self.core.autopilot
        M = mavlink
        base = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if ap.armed:
            base |= M.MAV_MODE_FLAG_SAFETY_ARMED
        name = ap.mode.name
        if ap.is_px4:
            auto = M.MAV_MODE_FLAG_AUTO_ENABLED | M.MAV_MODE_FLAG_STABILIZE_ENABLED
            auto |= M.MAV_MODE_FLAG_GUIDED_ENABLED
            if name == "POSCTL":
                base |= M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED | M.MAV_MODE_FLAG_STABILIZE_ENABLED
                base |= M.MAV_MODE_FLAG_GUIDED_ENABLED
            else:
                base |= auto
            autopilot = M.MAV_AUTOPILOT_PX4
        else:
            base |= M.MAV_MODE_FLAG_STABILIZE_ENABLED | M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
            if name in ("GUIDED", "LOITER", "RTL", "POSHOLD", "BRAKE", "LAND"):
                base |= M.MAV_MODE_FLAG_GUIDED_ENABLED
            autopilot = M.MAV_AUTOPILOT_ARDUPILOTMEGA
        return self.mav.heartbeat_encode(
            heartbeat_mav_type(self.core.vehicle.n_rotors),
            autopilot,
            base,
            ap.mode.custom_mode,
            ap.system_status,
            3,
        )

    def attitude(self) -> mavlink.MAVLink_attitude_message:
        t, q, w = self._att()
        roll, pitch, yaw = euler_ned_frd(q)
        return self.mav.attitude_encode(
            self._ms(t), roll, pitch, yaw, float(w[0]), float(w[1]), float(w[2])
        )

    def attitude_quaternion(self) -> mavlink.MAVLink_attitude_quaternion_message:
        t, q, w = self._att()
        return self.mav.attitude_quaternion_encode(
            self._ms(t),
            float(q[0]),
            float(q[1]),
            float(q[2]),
            float(q[3]),
            float(w[0]),
            float(w[1]),
            float(w[2]),
            [0.0, 0.0, 0.0, 0.0],
        )

    def highres_imu(self) -> mavlink.MAVLink_highres_imu_message:
        m = self.core.measurement("imu")
        acc = frames.flu_to_frd(m.accel_flu)
        gyro = frames.flu_to_frd(m.gyro_flu)
        _, q_ned_frd, _ = self._att()
        mag = quat.rotate(quat.conj(tuple(float(c) for c in q_ned_frd)), MAG_NED_GAUSS)
        alt = self.core.origin.alt_m + float(self.core.plant.state.p_enu[2])
        pressure = 1013.25 * (1.0 - 2.25577e-5 * alt) ** 5.25588
        return self.mav.highres_imu_encode(
            self._us(m.t_s),
            *(float(c) for c in acc),
            *(float(c) for c in gyro),
            *(float(c) for c in mag),
            pressure,
            0.0,
            alt,
            25.0,
            0x1FFF,
            0,
        )

    def local_position_ned(self) -> mavlink.MAVLink_local_position_ned_message:
        t, p, v = self._pos()
        return self.mav.local_position_ned_encode(self._ms(t), *map(float, p), *map(float, v))

    def odometry(self) -> mavlink.MAVLink_odometry_message:
        """The estimator's output: the newest delivered position and attitude samples (their
        latency is in their content), stamped when the estimate was formed, as an autopilot
        stamps it; so each lockstep period ends with a fresh one whatever the sample rates
        (stamped with the position sample, a 50 Hz stream repeated its stamp for four 4 ms
        periods and a lockstep client, which steps on fresh state, stalled)."""
        t = self.core.estimate_time_s
        _, p, v = self._pos()
        _, q, w = self._att()
        sensors = self.core.sensor_sigmas
        pose = [NAN] * 21
        vel = [NAN] * 21
        pose[0] = pose[6] = pose[11] = sensors["position"] ** 2
        pose[15] = pose[18] = pose[20] = sensors["attitude"] ** 2
        vel[0] = vel[6] = vel[11] = sensors["velocity"] ** 2
        return self.mav.odometry_encode(
            self._us(t),
            mavlink.MAV_FRAME_LOCAL_NED,
            mavlink.MAV_FRAME_LOCAL_NED,
            *map(float, p),
            [float(c) for c in q],
            *map(float, v),
            *map(float, w),
            pose,
            vel,
            0,
            mavlink.MAV_ESTIMATOR_TYPE_AUTOPILOT,
            100,
        )

    def global_position_int(self) -> mavlink.MAVLink_global_position_int_message:
        t, p, v = self._pos()
        _, q, _ = self._att()
        lat, lon, alt = self.core.origin.to_global(p)
        home = frames.enu_to_ned(np.array(self.core.autopilot.home))
        rel = round((float(home[2]) - float(p[2])) * 1e3)
        yaw = math.degrees(euler_ned_frd(q)[2]) % 360.0
        return self.mav.global_position_int_encode(
            self._ms(t),
            lat,
            lon,
            alt,
            rel,
            *(round(float(c) * 100.0) for c in v),
            round(yaw * 100.0) % 36000,
        )

    def gps_raw_int(self) -> mavlink.MAVLink_gps_raw_int_message:
        t, p, v = self._pos()
        lat, lon, alt = self.core.origin.to_global(p)
        speed = math.hypot(float(v[0]), float(v[1]))
        cog = math.degrees(math.atan2(float(v[1]), float(v[0]))) % 360.0
        return self.mav.gps_raw_int_encode(
            self._us(t),
            mavlink.GPS_FIX_TYPE_3D_FIX,
            lat,
            lon,
            alt,
            50,
            80,
            round(speed * 100.0),
            round(cog * 100.0) % 36000 if speed > 0.1 else 65535,
            16,
            alt,
            300,
            500,
            100,
            0,
        )

    def attitude_target(self) -> mavlink.MAVLink_attitude_target_message:
        cascade = self.core.autopilot.cascade
        q = frames.q_ned_frd_from_enu_flu(np.array(cascade.q_enu_flu_sp))
        w = frames.flu_to_frd(np.array(cascade.w_flu_sp_rad_s))
        return self.mav.attitude_target_encode(
            self._t_ms, 0, [float(c) for c in q], *map(float, w), float(cascade.thrust_norm_sp)
        )

    def position_target_local_ned(self) -> mavlink.MAVLink_position_target_local_ned_message | None:
        sp = self.core.autopilot.cascade.position_sp
        if sp is None:
            return None
        M = mavlink
        mask = 0
        vecs = []
        bits = (
            (sp.p_enu_m, (M.POSITION_TARGET_TYPEMASK_X_IGNORE,
                          M.POSITION_TARGET_TYPEMASK_Y_IGNORE,
                          M.POSITION_TARGET_TYPEMASK_Z_IGNORE)),
            (sp.v_enu_m_s, (M.POSITION_TARGET_TYPEMASK_VX_IGNORE,
                            M.POSITION_TARGET_TYPEMASK_VY_IGNORE,
                            M.POSITION_TARGET_TYPEMASK_VZ_IGNORE)),
            (sp.a_enu_m_s2, (M.POSITION_TARGET_TYPEMASK_AX_IGNORE,
                             M.POSITION_TARGET_TYPEMASK_AY_IGNORE,
                             M.POSITION_TARGET_TYPEMASK_AZ_IGNORE)),
        )  # fmt: skip
        for vec_enu, flags in bits:
            ned = frames.enu_to_ned(np.array(vec_enu, dtype=float))
            for c, flag in zip(ned, flags, strict=True):
                if not math.isfinite(c):
                    mask |= flag
                vecs.append(float(c) if math.isfinite(c) else 0.0)
        if math.isfinite(sp.yaw_enu_rad):
            yaw = float(frames.yaw_ned_from_enu(sp.yaw_enu_rad))
        else:
            yaw = 0.0
            mask |= M.POSITION_TARGET_TYPEMASK_YAW_IGNORE
        yaw_rate = -sp.yaw_rate_enu_rad_s if math.isfinite(sp.yaw_rate_enu_rad_s) else 0.0
        if not math.isfinite(sp.yaw_rate_enu_rad_s):
            mask |= M.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
        return self.mav.position_target_local_ned_encode(
            self._t_ms, M.MAV_FRAME_LOCAL_NED, mask, *vecs, yaw, yaw_rate
        )

    def servo_output_raw(self) -> mavlink.MAVLink_servo_output_raw_message:
        ap = self.core.autopilot
        omega = self.core.plant.state.omega_rad_s
        wmax = self.core.vehicle.omega_max_rad_s
        if ap.armed:
            pwm = [round(1000.0 + 1000.0 * min(max(w / wmax, 0.0), 1.0)) for w in omega]
        else:
            pwm = [900] * len(omega)
        pwm = (pwm + [0] * 16)[:16]
        return self.mav.servo_output_raw_encode(round(self.core.t_s * 1e6) & 0xFFFFFFFF, 0, *pwm)

    def actuator_output_status(self) -> mavlink.MAVLink_actuator_output_status_message:
        omega = [float(w) for w in self.core.plant.state.omega_rad_s][:32]
        active = len(omega)
        return self.mav.actuator_output_status_encode(
            self._us(self.core.t_s), active, (omega + [0.0] * 32)[:32]
        )

    def timesync_request(self) -> mavlink.MAVLink_timesync_message:
        return self.mav.timesync_encode(0, round(self.core.t_s * 1e9))

    def vfr_hud(self) -> mavlink.MAVLink_vfr_hud_message:
        _, p, v = self._pos()
        _, q, _ = self._att()
        speed = math.hypot(float(v[0]), float(v[1]))
        heading = round(math.degrees(euler_ned_frd(q)[2]) % 360.0) % 360
        return self.mav.vfr_hud_encode(
            speed,
            speed,
            heading,
            round(100.0 * self.core.autopilot.cascade.thrust_norm_sp),
            self.core.origin.alt_m - float(p[2]),
            -float(v[2]),
        )

    def sys_status(self) -> mavlink.MAVLink_sys_status_message:
        c = self.core.counters
        health = SENSOR_BITS
        if not self.core.autopilot.prearm_ok():
            health &= ~mavlink.MAV_SYS_STATUS_PREARM_CHECK
        return self.mav.sys_status_encode(
            SENSOR_BITS,
            SENSOR_BITS,
            health,
            0,
            16800,
            -1,
            100,
            0,
            min(c.bad_frames, 65535),
            min(c.crc, 65535),
            min(c.truncated, 65535),
            min(c.unknown, 65535),
            min(c.rejected, 65535),
        )

    def extended_sys_state(self) -> mavlink.MAVLink_extended_sys_state_message:
        return self.mav.extended_sys_state_encode(
            mavlink.MAV_VTOL_STATE_UNDEFINED, self.core.autopilot.landed_state
        )

    def system_time(self) -> mavlink.MAVLink_system_time_message:
        t = self.core.t_s
        return self.mav.system_time_encode(self.core.boot_unix_us + round(t * 1e6), self._t_ms)

    def home_position(self) -> mavlink.MAVLink_home_position_message:
        home_ned = frames.enu_to_ned(np.array(self.core.autopilot.home, dtype=float))
        lat, lon, alt = self.core.origin.to_global(home_ned)
        return self.mav.home_position_encode(
            lat,
            lon,
            alt,
            *map(float, home_ned),
            [1.0, 0.0, 0.0, 0.0],
            0.0,
            0.0,
            0.0,
            self._us(self.core.t_s),
        )

    def battery_status(self) -> mavlink.MAVLink_battery_status_message:
        return self.mav.battery_status_encode(
            0,
            mavlink.MAV_BATTERY_FUNCTION_ALL,
            mavlink.MAV_BATTERY_TYPE_LIPO,
            32767,
            [4200, 4200, 4200, 4200] + [65535] * 6,
            -1,
            -1,
            -1,
            100,
            0,
            mavlink.MAV_BATTERY_CHARGE_STATE_OK,
        )
