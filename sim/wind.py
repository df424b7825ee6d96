"""Wind: constant mean wind plus seeded Dryden turbulence, world ENU [m/s].

Turbulence axes: u along the horizontal mean wind (east if there is none), v horizontal
to its left, w up. With T = L / V (scale length over the frozen-turbulence airspeed), the
Dryden (MIL-F-8785C) shaping filters driven by unit white noise are

    u:    sigma_u sqrt(2T) / (1 + T s)                     (first order)
    v, w: sigma sqrt(T) (1 + sqrt(3) T s) / (1 + T s)^2    (second order)

both scaled so that the stationary variance is exactly sigma^2. The turbulence is advanced
at ``update_rate_hz`` (100 Hz by default; 5 normal draws per vehicle per update are its
cost) and held over the physics steps in between. The filters are discretised exactly over
one update (transition matrix and integrated noise covariance, not Euler) and start in
their stationary distribution. Each vehicle draws its white noise from its own generator
seeded by ``(seed, stream)``, in blocks, so that one vehicle and the same vehicle in a
batch see identical wind.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mcopter_offboard.config.scenario import DrydenConfig

from .dynamics import Scalar

#: SeedSequence spawn key of the turbulence stream (sensors use other keys).
TURBULENCE_STREAM = 1
#: Turbulence steps of white noise drawn at a time per vehicle.
BLOCK = 256
_SQRT3 = math.sqrt(3.0)


@dataclass(frozen=True, slots=True)
class _Axis2:
    """Exact discretisation of the second-order Dryden filter over one step.

    Scaled states z1, z2 with z1' = (-z1 + sqrt(T) n)/T, z2' = (z1 - z2)/T; the output is
    sigma (sqrt(3) z1 + (1 - sqrt(3)) z2). Step: z <- e (z1, h z1 + z2) + L n, L lower
    triangular (l11, l21, l22), e = exp(-h), h = dt / T.
    """

    sigma: float
    e: float
    h: float
    l11: float
    l21: float
    l22: float

    @classmethod
    def build(cls, sigma: float, t_const_s: float, dt_s: float) -> _Axis2:
        h = dt_s / t_const_s
        nodes, weights = np.polynomial.legendre.leggauss(16)
        u = 0.5 * h * (nodes + 1.0)
        wts = 0.5 * h * weights * np.exp(-2.0 * u)
        i0, i1, i2 = float(wts.sum()), float((wts * u).sum()), float((wts * u * u).sum())
        l11 = math.sqrt(i0)
        l21 = i1 / l11
        l22 = math.sqrt(max(i2 - l21 * l21, 0.0))
        return cls(sigma, math.exp(-h), h, l11, l21, l22)


class WindField:
    """The wind seen by M vehicles, one value per physics step.

    ``scalar`` True (M = 1) returns floats, else ``(M,)`` arrays. ``next()`` gives the
    wind (x, y, z) world ENU [m/s] to hold over the coming step, then advances.
    """

    def __init__(
        self,
        mean_enu_m_s: Sequence[float],
        turbulence: DrydenConfig | None,
        dt_s: float,
        seeds: Sequence[int],
        *,
        scalar: bool,
    ) -> None:
        self.mean = tuple(float(x) for x in mean_enu_m_s)
        self._scalar = scalar
        self._seeds = tuple(int(s) for s in seeds)
        if scalar and len(self._seeds) != 1:
            raise ValueError("a scalar wind field is for one vehicle")
        self.turbulent = turbulence is not None
        heading = math.atan2(self.mean[1], self.mean[0]) if any(self.mean[:2]) else 0.0
        self._c, self._s = math.cos(heading), math.sin(heading)
        self.every = 1
        if turbulence is not None:
            sigma, length = turbulence.resolved()
            t_const = [L / turbulence.airspeed_m_s for L in length]
            self.every = max(1, round(1.0 / (turbulence.update_rate_hz * dt_s)))
            h = self.every * dt_s
            self._sigma_u = float(sigma[0])
            self._a_u = math.exp(-h / t_const[0])
            self._g_u = math.sqrt(1.0 - self._a_u * self._a_u)
            self._v = _Axis2.build(float(sigma[1]), t_const[1], h)
            self._w = _Axis2.build(float(sigma[2]), t_const[2], h)
        self.reset()

    def reset(self) -> None:
        """Back to the initial (seeded, stationary) turbulence state."""
        if not self.turbulent:
            return
        self._rngs = [
            np.random.default_rng(np.random.SeedSequence(s, spawn_key=(TURBULENCE_STREAM,)))
            for s in self._seeds
        ]
        # Stationary start: zu ~ N(0, 1); (z1, z2) ~ N(0, [[1/2, 1/4], [1/4, 1/4]]).
        n0 = self._draw(1)[0]
        c11, c21, c22 = math.sqrt(0.5), math.sqrt(0.125), math.sqrt(0.125)
        self._z = (
            n0[0],
            c11 * n0[1],
            c21 * n0[1] + c22 * n0[2],
            c11 * n0[3],
            c21 * n0[3] + c22 * n0[4],
        )
        self._block: list = []
        self._j = BLOCK
        self._held = 0
        self._out: tuple[Scalar, Scalar, Scalar] = self.mean  # type: ignore[assignment]

    def _draw(self, k: int) -> list:
        """k steps of 5 white-noise numbers: floats (scalar) or (M,) arrays per entry."""
        blocks = np.stack([rng.standard_normal((k, 5)) for rng in self._rngs], axis=-1)
        if self._scalar:
            return blocks[:, :, 0].tolist()
        return list(blocks)

    def next(self) -> tuple[Scalar, Scalar, Scalar]:
        """Wind over the coming physics step, world ENU [m/s]; advances the turbulence
        every ``every`` steps (zero-order hold in between)."""
        if not self.turbulent:
            return self.mean  # type: ignore[return-value]
        if self._held == 0:
            self._out = self._advance()
            self._held = self.every
        self._held -= 1
        return self._out

    def _advance(self) -> tuple[Scalar, Scalar, Scalar]:
        """The turbulent wind now, then one turbulence step."""
        mx, my, mz = self.mean
        zu, z1v, z2v, z1w, z2w = self._z
        v_ax, w_ax = self._v, self._w
        u = self._sigma_u * zu
        v = v_ax.sigma * (_SQRT3 * z1v + (1.0 - _SQRT3) * z2v)
        w = w_ax.sigma * (_SQRT3 * z1w + (1.0 - _SQRT3) * z2w)
        if self._j >= BLOCK:
            self._block, self._j = self._draw(BLOCK), 0
        n = self._block[self._j]
        self._j += 1
        self._z = (
            self._a_u * zu + self._g_u * n[0],
            v_ax.e * z1v + v_ax.l11 * n[1],
            v_ax.e * (v_ax.h * z1v + z2v) + v_ax.l21 * n[1] + v_ax.l22 * n[2],
            w_ax.e * z1w + w_ax.l11 * n[3],
            w_ax.e * (w_ax.h * z1w + z2w) + w_ax.l21 * n[3] + w_ax.l22 * n[4],
        )
        return mx + self._c * u - self._s * v, my + self._s * u + self._c * v, mz + w
