"""What the vehicle reports: sampled, delayed, noisy measurements of the plant.

Three kinds, each with its own rate, latency and seeded Gaussian noise
(:class:`mcopter_offboard.config.scenario.SensorsConfig`); exact and instantaneous by
default. One model serves the in-process harness and the MAVLink endpoint, so a scenario
means the same in both.

- ``position``: ``p_enu`` [m], ``v_enu`` [m/s], world ENU, each axis + N(0, sigma^2).
- ``attitude``: ``q_enu_flu`` = q_true * exp(delta / 2) with a body-frame rotation vector
  delta ~ N(0, sigma^2 I) [rad]; ``w_flu`` [rad/s] + N(0, sigma^2).
- ``imu``: ``accel_flu`` the specific force [m/s^2], ``gyro_flu`` [rad/s], body FLU, + noise.

Timing, per kind: a sample is due at t = k / rate_hz (k = 0, 1, ...; every poll when the
rate is null). :meth:`SensorModel.poll` takes a due sample from the plant's current state,
so its time of validity ``t_s`` is the plant time of the first poll at or after the due
time (poll every physics step for exact rates; missed samples are skipped, not bunched).
A sample is returned by the first poll at or after ``t_s + latency_s``.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np

from mcopter_offboard.config.scenario import TIME_TOLERANCE_S, SensorsConfig

from .state import RigidBodyState

Kind = Literal["position", "attitude", "imu"]
KINDS: tuple[Kind, ...] = ("position", "attitude", "imu")
#: SeedSequence spawn keys of the noise streams (turbulence uses 1).
_STREAMS = {"position": 2, "attitude": 3, "imu": 4}


class _PlantLike(Protocol):
    @property
    def t_s(self) -> float: ...
    @property
    def state(self) -> RigidBodyState: ...
    def specific_force_flu(self) -> np.ndarray: ...


@dataclass(frozen=True, slots=True)
class Measurement:
    """One delivered sample. ``t_s`` is its time of validity [s] (plant time when taken).

    ``position``: ``p_enu``, ``v_enu``; ``attitude``: ``q_enu_flu``, ``w_flu``;
    ``imu``: ``accel_flu``, ``gyro_flu``; the other fields are None. ``delivered_s`` is
    the earliest time it may be used (``t_s + latency``).
    """

    kind: Kind
    t_s: float
    delivered_s: float
    p_enu: np.ndarray | None = None
    v_enu: np.ndarray | None = None
    q_enu_flu: np.ndarray | None = None
    w_flu: np.ndarray | None = None
    accel_flu: np.ndarray | None = None
    gyro_flu: np.ndarray | None = None


def _quat_exp_mul(q: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """q * exp(delta / 2): q (w, x, y, z) rotated by the body-frame rotation vector delta."""
    angle = float(np.linalg.norm(delta))
    if angle == 0.0:
        return q.copy()
    half = 0.5 * angle
    e = np.concatenate([[math.cos(half)], math.sin(half) / angle * delta])
    w1, x1, y1, z1 = q
    w2, x2, y2, z2 = e
    out = np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )
    return out / np.linalg.norm(out)


class _Channel:
    """Schedule, delay line and noise of one kind."""

    def __init__(
        self,
        kind: Kind,
        rate_hz: float | None,
        latency_s: float,
        sigmas: tuple[float, float],
        seed: int,
    ) -> None:
        self.kind = kind
        self.rate_hz = rate_hz
        self.latency_s = latency_s
        self.sigmas = sigmas
        self._seed = seed
        self.reset()

    def reset(self) -> None:
        self._k = 0
        self._queue: deque[Measurement] = deque()
        seq = np.random.SeedSequence(self._seed, spawn_key=(_STREAMS[self.kind],))
        self._rng = np.random.default_rng(seq)

    def _due(self, t_s: float) -> bool:
        if self.rate_hz is None:
            return True
        if t_s < self._k / self.rate_hz - TIME_TOLERANCE_S:
            return False
        # next sample: the first k / rate after t_s (missed ones are skipped)
        self._k = math.floor((t_s + TIME_TOLERANCE_S) * self.rate_hz) + 1
        return True

    def _noise(self) -> tuple[np.ndarray, np.ndarray]:
        s1, s2 = self.sigmas
        if s1 == 0.0 and s2 == 0.0:
            return np.zeros(3), np.zeros(3)
        n = self._rng.standard_normal(6)
        return s1 * n[:3], s2 * n[3:]

    def poll(self, t_s: float, plant: _PlantLike, sample: Callable[..., Measurement]) -> list:
        if self._due(t_s):
            n1, n2 = self._noise()
            t_valid = plant.t_s
            self._queue.append(sample(plant, t_valid, t_valid + self.latency_s, n1, n2))
        out = []
        while self._queue and self._queue[0].delivered_s <= t_s + TIME_TOLERANCE_S:
            out.append(self._queue.popleft())
        return out


def _position(
    plant: _PlantLike, t: float, t_out: float, n1: np.ndarray, n2: np.ndarray
) -> Measurement:
    s = plant.state
    return Measurement("position", t, t_out, p_enu=s.p_enu + n1, v_enu=s.v_enu + n2)


def _attitude(
    plant: _PlantLike, t: float, t_out: float, n1: np.ndarray, n2: np.ndarray
) -> Measurement:
    s = plant.state
    q = _quat_exp_mul(np.array(s.q_enu_flu), n1)
    return Measurement("attitude", t, t_out, q_enu_flu=q, w_flu=s.w_flu + n2)


def _imu(plant: _PlantLike, t: float, t_out: float, n1: np.ndarray, n2: np.ndarray) -> Measurement:
    s = plant.state
    return Measurement(
        "imu", t, t_out, accel_flu=plant.specific_force_flu() + n1, gyro_flu=s.w_flu + n2
    )


_SAMPLERS = {"position": _position, "attitude": _attitude, "imu": _imu}


class SensorModel:
    """Sensors of one vehicle, from ``cfg`` (None: exact and instantaneous) and ``seed``."""

    def __init__(
        self, cfg: SensorsConfig | None = None, seed: int = 0, *, kinds: tuple[Kind, ...] = KINDS
    ) -> None:
        cfg = cfg or SensorsConfig()
        self.cfg = cfg
        self.seed = int(seed)
        pos, att, imu = cfg.position, cfg.attitude, cfg.imu
        spec = {
            "position": (pos, (pos.position_sigma_m, pos.velocity_sigma_m_s)),
            "attitude": (att, (math.radians(att.attitude_sigma_deg), att.rate_sigma_rad_s)),
            "imu": (imu, (imu.accel_sigma_m_s2, imu.gyro_sigma_rad_s)),
        }
        self._channels = [
            _Channel(k, spec[k][0].rate_hz, spec[k][0].latency_s, spec[k][1], self.seed)
            for k in kinds
        ]

    def reset(self) -> None:
        """Forget queued samples; restart the schedules and the noise streams."""
        for ch in self._channels:
            ch.reset()

    def poll(self, t_s: float, plant: _PlantLike) -> list[Measurement]:
        """Measurements delivered at ``t_s`` (normally ``plant.t_s``), oldest first."""
        out: list[Measurement] = []
        for ch in self._channels:
            out.extend(ch.poll(t_s, plant, _SAMPLERS[ch.kind]))
        out.sort(key=lambda m: m.t_s)
        return out
