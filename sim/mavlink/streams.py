"""Telemetry streams: which message goes out how often, in simulated time.

Default rates are those of PX4's onboard MAVLink instance (``mavlink_main.cpp``,
MAVLINK_MODE_ONBOARD, the port 14540 of PX4 SITL), used for both personalities.
SET_MESSAGE_INTERVAL: interval -1 stops a stream, 0 restores its default, > 0 sets it
(the command refuses other negative values, intervals beyond int32 and intervals shorter
than the physics step: :func:`.commands.set_message_interval`). HEARTBEAT stays at 1 Hz,
as in PX4.

A stream with interval ``T`` that was (re)configured at ``t0`` emits at the first physics
step at or after ``t0 + k T`` (k = 0, 1, ...), so its average rate is exact in simulated
time whatever the physics step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .dialect import mavlink

#: Default rates [Hz]; 0 = available on request (SET_MESSAGE_INTERVAL / REQUEST_MESSAGE).
DEFAULT_RATES_HZ: dict[str, float] = {
    "HEARTBEAT": 1.0,
    "ATTITUDE": 100.0,
    "ATTITUDE_QUATERNION": 50.0,
    "HIGHRES_IMU": 50.0,
    "GLOBAL_POSITION_INT": 50.0,
    "LOCAL_POSITION_NED": 30.0,
    "ODOMETRY": 30.0,
    "GPS_RAW_INT": 10.0,
    "ATTITUDE_TARGET": 10.0,
    "POSITION_TARGET_LOCAL_NED": 10.0,
    "SERVO_OUTPUT_RAW": 10.0,
    "TIMESYNC": 10.0,
    "VFR_HUD": 10.0,
    "SYS_STATUS": 5.0,
    "EXTENDED_SYS_STATE": 5.0,
    "SYSTEM_TIME": 1.0,
    "HOME_POSITION": 0.5,
    "BATTERY_STATUS": 0.5,
    "ACTUATOR_OUTPUT_STATUS": 0.0,
}

#: Message ids by name and back.
ID_OF: dict[str, int] = {
    name: getattr(mavlink, f"MAVLINK_MSG_ID_{name}") for name in DEFAULT_RATES_HZ
}
NAME_OF: dict[int, str] = {v: k for k, v in ID_OF.items()}
FIXED = {"HEARTBEAT"}


@dataclass
class _Stream:
    interval_s: float  # 0: off
    t0: float
    k: int = 0

    def next_due(self) -> float:
        return self.t0 + self.k * self.interval_s


class StreamScheduler:
    """Intervals and due times of the telemetry streams (simulated seconds)."""

    def __init__(self, dt_s: float, defaults: dict[str, float] | None = None) -> None:
        self.dt_s = float(dt_s)
        self.defaults = dict(DEFAULT_RATES_HZ if defaults is None else defaults)
        self._streams = {
            name: _Stream(self._interval(rate), 0.0) for name, rate in self.defaults.items()
        }
        self._next = 0.0  # earliest due time of any stream

    def _interval(self, rate_hz: float) -> float:
        if rate_hz <= 0.0:
            return 0.0
        return max(1.0 / rate_hz, self.dt_s)

    def interval_us(self, msg_id: int) -> int:
        """MESSAGE_INTERVAL semantics: -1 stopped, 0 unknown id, else the interval [us]."""
        name = NAME_OF.get(msg_id)
        if name not in self._streams:
            return 0
        interval = self._streams[name].interval_s
        return min(round(interval * 1e6), 2**31 - 1) if interval > 0 else -1

    def rate_hz(self, name: str) -> float:
        interval = self._streams[name].interval_s
        return 1.0 / interval if interval > 0 else 0.0

    def set_interval(self, msg_id: int, interval_us: float, now_s: float) -> bool:
        """SET_MESSAGE_INTERVAL; False if the id is not a stream or cannot change."""
        name = NAME_OF.get(msg_id)
        if name not in self.defaults or name in FIXED or not math.isfinite(interval_us):
            return False
        if interval_us < 0:
            interval = 0.0
        elif interval_us == 0:
            interval = self._interval(self.defaults[name])
        else:
            interval = max(interval_us * 1e-6, self.dt_s)
        self._streams[name] = _Stream(interval, now_s)
        self._next = min(self._next, now_s)
        return True

    def due(self, now_s: float) -> list[str]:
        """Streams due at ``now_s``, each at most once; advances their schedules."""
        tol = 1e-9
        if now_s + tol < self._next:
            return []
        out = []
        nxt = math.inf
        for name, s in self._streams.items():
            if s.interval_s <= 0.0:
                continue
            if s.next_due() <= now_s + tol:
                out.append(name)
                s.k += 1
                if s.next_due() <= now_s + tol:  # fell behind (clock jump): skip, no burst
                    s.k = math.floor((now_s + tol - s.t0) / s.interval_s) + 1
            nxt = min(nxt, s.next_due())
        self._next = nxt
        return out
