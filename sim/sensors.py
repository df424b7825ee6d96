"""What the vehicle reports: sampled, delayed, noisy measurements of the plant.

Three kinds, each with its own rate, latency, jitter, drops and seeded errors
(:class:`mcopter_offboard.config.scenario.SensorsConfig`); exact and instantaneous by
default. One model serves the in-process harness, the fleets and the MAVLink endpoint, so a
scenario means the same in all of them. :class:`BatchSensorModel` is the model of N
vehicles, each its own configuration and seed; :class:`SensorModel` is that model at N = 1
with its samples as :class:`Measurement` values.

- ``position``: ``p_enu`` [m], ``v_enu`` [m/s], world ENU, each axis + error.
- ``attitude``: ``q_enu_flu`` = q_true * exp(delta / 2) with a body-frame rotation-vector
  error delta [rad]; ``w_flu`` [rad/s] + error (the gyro bias is its bias).
- ``imu``: ``accel_flu`` the specific force [m/s^2], ``gyro_flu`` [rad/s], body FLU, + error.

The error of each signal, per axis, is the sum of white noise N(0, sigma^2) drawn per
sample, a first-order Gauss-Markov process x_k = phi x_(k-1) + sigma_m sqrt(1 - phi^2) n_k,
phi = exp(-(t_k - t_(k-1)) / tau) over the sample times (started in its stationary
distribution N(0, sigma_m^2)), and a bias drawn once per flight N(0, sigma_b^2).

Timing, per kind: sample k is due at t = k / rate_hz + j_k (j_k ~ U(0, jitter_s); every
poll when the rate is null). :meth:`BatchSensorModel.poll` takes a due sample from the
plant's current state, so its time of validity ``t_s`` is the time of the first poll at
or after the due time (poll every physics step for exact rates; missed samples are
skipped, not bunched). A sample is lost with probability ``drop_fraction``, else it is
returned by the first poll at or after ``t_s + latency_s``.

Random streams: each member and kind draws from generators seeded by
``SeedSequence(seed, spawn_key=(stream,))`` (white noise, as before the other errors
existed) and ``(stream, j)`` for the Gauss-Markov noise, the bias, the jitter and the drops,
in blocks of :data:`BLOCK` draws, so that a member of a batch and the same vehicle alone
see identical samples.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np

from mcopter_offboard.config.scenario import TIME_TOLERANCE_S, SensorsConfig

from .state import RigidBodyState

Kind = Literal["position", "attitude", "imu"]
KINDS: tuple[Kind, ...] = ("position", "attitude", "imu")
#: SeedSequence spawn keys of the white-noise streams (turbulence uses 1).
_STREAMS = {"position": 2, "attitude": 3, "imu": 4}
#: Second spawn-key element of the other streams of a kind.
_MARKOV, _BIAS, _JITTER, _DROP = 1, 2, 3, 4
#: Draws per refill of a member's stream.
BLOCK = 64
#: Widths of the two signals of each kind (the attitude travels as a quaternion).
_WIDTH = {"position": 3, "attitude": 4, "imu": 3}

#: ``truth(kind) -> (a, b)``: the true signals of every member now, (N, 3) or (N, 4), (N, 3).
Truth = Callable[[Kind], tuple[np.ndarray, np.ndarray]]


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


@dataclass(frozen=True, slots=True)
class BatchMeasurement:
    """Samples of one kind delivered at one poll to the members in ``members`` (N,) bool.

    ``a`` (N, 3) ``p_enu`` / ``accel_flu`` or (N, 4) ``q_enu_flu``, ``b`` (N, 3) ``v_enu`` /
    ``w_flu`` / ``gyro_flu``, ``t_s`` (N,) times of validity [s]; rows of the other members
    are meaningless."""

    kind: Kind
    members: np.ndarray
    t_s: np.ndarray
    delivered_s: np.ndarray
    a: np.ndarray
    b: np.ndarray


def quat_exp_mul(q: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """q * exp(delta / 2) of (N, 4) quaternions (w, x, y, z) and (N, 3) body-frame rotation
    vectors [rad], renormalised."""
    angle = np.sqrt(np.sum(delta * delta, axis=1))
    half = 0.5 * angle
    safe = np.where(angle > 0.0, angle, 1.0)
    s = np.where(angle > 0.0, np.sin(half) / safe, 0.0)
    w2 = np.cos(half)
    x2, y2, z2 = (s * delta[:, i] for i in range(3))
    w1, x1, y1, z1 = q.T
    out = np.stack(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ],
        axis=1,
    )
    out = out / np.sqrt(np.sum(out * out, axis=1))[:, None]
    return np.where((angle > 0.0)[:, None], out, q)


class _Stream:
    """One random stream per member, drawn BLOCK rows of ``width`` at a time."""

    def __init__(
        self, seeds: Sequence[int], key: tuple[int, ...], width: int, uniform: bool
    ) -> None:
        self._gens = [
            np.random.default_rng(np.random.SeedSequence(s, spawn_key=key)) for s in seeds
        ]
        self._width, self._uniform = width, uniform
        self._buf = np.empty((len(seeds), BLOCK, width))
        self._next = np.full(len(seeds), BLOCK)

    def _draw(self, i: int, rows: int) -> np.ndarray:
        g = self._gens[i]
        size = (rows, self._width)
        return g.random(size) if self._uniform else g.standard_normal(size)

    def once(self) -> np.ndarray:
        """(N, width): one row of every member, outside the blocks (a per-flight draw)."""
        return np.array([self._draw(i, 1)[0] for i in range(len(self._gens))])

    def take(self, idx: np.ndarray) -> np.ndarray:
        """(len(idx), width): the next row of each member in ``idx``."""
        for i in idx[self._next[idx] >= BLOCK]:
            self._buf[i] = self._draw(int(i), BLOCK)
            self._next[i] = 0
        out = self._buf[idx, self._next[idx]]
        self._next[idx] += 1
        return out


def _column(values: Sequence[float]) -> np.ndarray:
    return np.array(values, dtype=float)


class _Channel:
    """Schedule, errors and delay line of one kind for N members."""

    def __init__(self, kind: Kind, cfgs: Sequence[SensorsConfig], seeds: Sequence[int]) -> None:
        subs = [getattr(c, kind) for c in cfgs]
        self.kind, self.n, self._seeds = kind, len(subs), list(seeds)
        self.exact = all(s.is_exact for s in subs)
        self._every = np.array([s.rate_hz is None for s in subs])
        self._rate = _column([s.rate_hz or 1.0 for s in subs])
        self._latency = _column([s.latency_s for s in subs])
        self._jitter = _column([s.jitter_s for s in subs])
        self._drop = _column([s.drop_fraction for s in subs])
        sig = [s.signals() for s in subs]

        def six(field: str) -> np.ndarray:
            return np.array([[getattr(x, field)] * 3 + [getattr(y, field)] * 3 for x, y in sig])

        self._white, self._markov, self._tau, self._bias_sigma = (
            six(f) for f in ("white", "markov", "tau_s", "bias")
        )
        self.reset()

    def reset(self) -> None:
        n, stream = self.n, _STREAMS[self.kind]

        def make(
            sub: int | None, width: int, used: np.ndarray, uniform: bool = False
        ) -> _Stream | None:
            if not used.any():
                return None
            key = (stream,) if sub is None else (stream, sub)
            return _Stream(self._seeds, key, width, uniform)

        self._s_white = make(None, 6, self._white > 0.0)
        self._s_markov = make(_MARKOV, 6, self._markov > 0.0)
        self._s_jitter = make(_JITTER, 1, self._jitter > 0.0, uniform=True)
        self._s_drop = make(_DROP, 1, self._drop > 0.0, uniform=True)
        s_bias = make(_BIAS, 6, self._bias_sigma > 0.0)
        self._bias = self._bias_sigma * s_bias.once() if s_bias is not None else np.zeros((n, 6))
        self._x = np.zeros((n, 6))
        self._t_last = np.full(n, math.nan)
        self._k = np.zeros(n)
        self._due_s = np.where(self._every, -math.inf, 0.0)
        self._due_s = self._due_s + self._jitter_of(np.arange(n)[~self._every], ~self._every)
        cap = 4
        width = _WIDTH[self.kind]
        self._qa = np.zeros((cap, n, width))
        self._qb = np.zeros((cap, n, 3))
        self._qt = np.zeros((cap, n))
        self._qd = np.full((cap, n), math.inf)
        self._head = np.zeros(n, dtype=int)
        self._count = np.zeros(n, dtype=int)
        self._next_due = float(self._due_s.min()) if n else math.inf
        self._next_out = math.inf

    def _jitter_of(self, idx: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """(N,) jitter of the members in ``idx`` (``mask`` the same as (N,) bool), else 0."""
        out = np.zeros(self.n)
        if self._s_jitter is not None and idx.size:
            out[mask] = self._jitter[idx] * self._s_jitter.take(idx)[:, 0]
        return out

    def _schedule(self, t_s: float) -> np.ndarray:
        """(N,) bool: members due at ``t_s``; their next due times advanced."""
        due = t_s >= self._due_s - TIME_TOLERANCE_S
        timed = due & ~self._every
        if timed.any():
            idx = np.flatnonzero(timed)
            # next sample: the first k / rate after t_s (missed ones are skipped)
            self._k[idx] = np.floor((t_s + TIME_TOLERANCE_S) * self._rate[idx]) + 1.0
            self._due_s[idx] = self._k[idx] / self._rate[idx]
            self._due_s += self._jitter_of(idx, timed)
        self._next_due = float(self._due_s.min())
        return due

    def _errors(self, idx: np.ndarray) -> np.ndarray:
        """(len(idx), 6) errors of the two signals of the members sampled now."""
        if self._s_white is not None:
            e = self._white[idx] * self._s_white.take(idx)
        else:
            e = np.zeros((idx.size, 6))
        if self._s_markov is not None:
            e = e + self._x[idx]
        return e + self._bias[idx]

    def _advance_markov(self, idx: np.ndarray, t_s: float) -> None:
        if self._s_markov is None:
            return
        n = self._s_markov.take(idx)
        sigma, tau, last = self._markov[idx], self._tau[idx], self._t_last[idx]
        first = np.isnan(last)[:, None]
        phi = np.exp(-(t_s - np.where(np.isnan(last), t_s, last))[:, None] / tau)
        step = phi * self._x[idx] + sigma * np.sqrt(1.0 - phi * phi) * n
        self._x[idx] = np.where(first, sigma * n, step)
        self._t_last[idx] = t_s

    def _sample(self, idx: np.ndarray, truth: Truth) -> tuple[np.ndarray, np.ndarray]:
        a, b = truth(self.kind)
        e = self._errors(idx)
        a, b = a[idx], b[idx]
        a = quat_exp_mul(a, e[:, :3]) if self.kind == "attitude" else a + e[:, :3]
        return a, b + e[:, 3:]

    def _push(self, idx: np.ndarray, t_s: float, a: np.ndarray, b: np.ndarray) -> None:
        cap = self._qt.shape[0]
        if int(self._count[idx].max()) >= cap:
            self._grow()
            cap = self._qt.shape[0]
        slot = (self._head[idx] + self._count[idx]) % cap
        self._qa[slot, idx], self._qb[slot, idx] = a, b
        self._qt[slot, idx] = t_s
        self._qd[slot, idx] = t_s + self._latency[idx]
        self._count[idx] += 1

    def _grow(self) -> None:
        """Double the delay line, unrolling every member's ring to start at slot 0."""
        cap, cols = self._qt.shape[0], np.arange(self.n)
        order = (self._head[None, :] + np.arange(cap)[:, None]) % cap
        for name in ("_qa", "_qb", "_qt", "_qd"):
            q = getattr(self, name)
            q = q[order, cols]
            pad = np.full_like(q, math.inf if name == "_qd" else 0.0)
            setattr(self, name, np.concatenate([q, pad]))
        self._head[:] = 0

    def _heads_delivery(self) -> np.ndarray:
        d = self._qd[self._head, np.arange(self.n)]
        return np.where(self._count > 0, d, math.inf)

    def poll(self, t_s: float, truth: Truth) -> list[BatchMeasurement]:
        if self.exact:
            a, b = truth(self.kind)
            t = np.full(self.n, t_s)
            return [BatchMeasurement(self.kind, np.ones(self.n, bool), t, t, a, b)]
        if t_s >= self._next_due - TIME_TOLERANCE_S:
            idx = np.flatnonzero(self._schedule(t_s))
            if idx.size:
                # the error processes advance through a lost sample too
                self._advance_markov(idx, t_s)
                if self._s_drop is not None:
                    idx = idx[self._s_drop.take(idx)[:, 0] >= self._drop[idx]]
            if idx.size:
                a, b = self._sample(idx, truth)
                self._push(idx, t_s, a, b)
                self._next_out = float(self._heads_delivery().min())
        out: list[BatchMeasurement] = []
        cols = np.arange(self.n)
        while t_s >= self._next_out - TIME_TOLERANCE_S:
            heads = self._heads_delivery()
            ready = heads <= t_s + TIME_TOLERANCE_S
            h = self._head
            out.append(
                BatchMeasurement(
                    self.kind,
                    ready,
                    self._qt[h, cols].copy(),
                    heads,
                    self._qa[h, cols].copy(),
                    self._qb[h, cols].copy(),
                )
            )
            cap = self._qt.shape[0]
            self._head = np.where(ready, (h + 1) % cap, h)
            self._count -= ready
            self._next_out = float(self._heads_delivery().min())
        return out


class BatchSensorModel:
    """Sensors of N vehicles: ``cfgs`` one :class:`SensorsConfig` each (or one for all with
    ``n``), ``seeds`` one each; ``kinds`` the kinds sampled."""

    def __init__(
        self,
        cfgs: SensorsConfig | Sequence[SensorsConfig],
        seeds: Sequence[int],
        *,
        kinds: tuple[Kind, ...] = KINDS,
    ) -> None:
        seeds = [int(s) for s in seeds]
        if isinstance(cfgs, SensorsConfig):
            cfgs = [cfgs] * len(seeds)
        if len(cfgs) != len(seeds):
            raise ValueError(f"{len(cfgs)} sensor configs for {len(seeds)} seeds")
        self.n = len(seeds)
        self.kinds = kinds
        self._channels = [_Channel(k, cfgs, seeds) for k in kinds]

    def reset(self) -> None:
        """Forget queued samples; restart the schedules and every random stream."""
        for ch in self._channels:
            ch.reset()

    def poll(self, t_s: float, truth: Truth) -> list[BatchMeasurement]:
        """Samples delivered at ``t_s`` (the plant's time), per kind oldest first.

        ``truth(kind)`` is asked only when some member takes a sample."""
        out: list[BatchMeasurement] = []
        for ch in self._channels:
            out.extend(ch.poll(t_s, truth))
        return out


_FIELDS = {
    "position": ("p_enu", "v_enu"),
    "attitude": ("q_enu_flu", "w_flu"),
    "imu": ("accel_flu", "gyro_flu"),
}


class SensorModel:
    """Sensors of one vehicle, from ``cfg`` (None: exact and instantaneous) and ``seed``:
    :class:`BatchSensorModel` at N = 1."""

    def __init__(
        self, cfg: SensorsConfig | None = None, seed: int = 0, *, kinds: tuple[Kind, ...] = KINDS
    ) -> None:
        self.cfg = cfg or SensorsConfig()
        self.seed = int(seed)
        self._batch = BatchSensorModel(self.cfg, [self.seed], kinds=kinds)

    def reset(self) -> None:
        """Forget queued samples; restart the schedules and the random streams."""
        self._batch.reset()

    def poll(self, t_s: float, plant: _PlantLike) -> list[Measurement]:
        """Measurements delivered at ``t_s`` (normally ``plant.t_s``), oldest first."""

        def truth(kind: Kind) -> tuple[np.ndarray, np.ndarray]:
            s = plant.state
            if kind == "position":
                return s.p_enu[None], s.v_enu[None]
            if kind == "attitude":
                return np.asarray(s.q_enu_flu, dtype=float)[None], s.w_flu[None]
            return plant.specific_force_flu()[None], s.w_flu[None]

        out = [
            Measurement(
                m.kind,
                float(m.t_s[0]),
                float(m.delivered_s[0]),
                **dict(zip(_FIELDS[m.kind], (m.a[0].copy(), m.b[0].copy()), strict=True)),
            )
            for m in self._batch.poll(t_s, truth)
            if m.members[0]
        ]
        out.sort(key=lambda m: m.t_s)
        return out
