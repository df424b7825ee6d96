"""SPREAD.yaml: what each run of a fleet draws (seeds, model error, sensing, start).

Every key but ``seed`` is optional (absent: no spread, the nominal value) and holds one
distribution, sampled by the inverse CDF truncated to its bounds (no rejection loop):

- ``{distribution: uniform, low, high}``;
- ``{distribution: normal, mean, std, low, high}``;
- ``{distribution: lognormal, median, sigma, low, high}`` (ln x ~ N(ln median, sigma^2));
- ``{distribution: fixed, value}``.

``low`` / ``high`` default to the key's physical range (:data:`RANGES`). Run i flies the
sensor-noise and turbulence seed ``seed + i`` (the ``simulate --seed`` of that flight) and
draws its parameters from ``SeedSequence(seed, spawn_key=(i,))``: a fixed number of uniforms
in the fixed order of :data:`KEYS`, whichever keys are present, so that a run's draw
depends neither on the fleet size nor on the other keys (common random numbers).
"""

from __future__ import annotations

import math
from pathlib import Path
from statistics import NormalDist
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, ValidationInfo, field_validator, model_validator

from ..config import load_model
from ..config.types import Frozen, Real
from .draw import Draw

#: Keys of the parameter draws, in draw order; initial_offset_m takes three (x, y, z ENU).
KEYS = (
    "mass_scale",
    "inertia_scale",
    "thrust_coefficient_scale",
    "drag_coefficient_scale",
    "motor_time_constant_scale",
    "sensor_latency_scale",
    "sensor_noise_scale",
    "initial_offset_m",
)
#: Uniforms drawn per run (one per key, three for the offset).
N_UNIFORMS = len(KEYS) + 2
#: Physical range of each kind of key: a scale beyond 100x is another vehicle; an offset
#: within 10 m (radio range is larger, but a start 10 m off is another mission).
RANGES = {"scale": (0.01, 100.0), "offset": (-10.0, 10.0)}
#: Smallest probability the bounds of a distribution may hold.
MIN_MASS = 1e-9


class _Bounded(Frozen):
    low: Real | None = Field(default=None, description="lower bound (default: the key's range)")
    high: Real | None = Field(default=None, description="upper bound (default: the key's range)")


class Uniform(Frozen):
    """Uniform on [low, high]."""

    distribution: Literal["uniform"]
    low: Real = Field(description="lower bound")
    high: Real = Field(description="upper bound, > low")

    @model_validator(mode="after")
    def _order(self) -> Uniform:
        if not self.low < self.high:
            raise ValueError(f"low ({self.low:g}) must be below high ({self.high:g})")
        return self

    def bounds(self, _rng: tuple[float, float]) -> tuple[float, float]:
        return self.low, self.high

    def sample(self, u: float, rng: tuple[float, float]) -> float:
        return self.low + u * (self.high - self.low)


class Normal(_Bounded):
    """Normal N(mean, std^2) truncated to [low, high]."""

    distribution: Literal["normal"]
    mean: Real = Field(description="mean")
    std: Real = Field(gt=0.0, le=100.0, description="standard deviation, 0 .. 100")

    def _normal(self) -> NormalDist:
        return NormalDist(self.mean, self.std)

    def bounds(self, rng: tuple[float, float]) -> tuple[float, float]:
        return _bounds(self.low, self.high, rng)

    def sample(self, u: float, rng: tuple[float, float]) -> float:
        return _truncated(self._normal(), u, *self.bounds(rng))


class LogNormal(_Bounded):
    """ln x ~ N(ln median, sigma^2), truncated to [low, high] (low > 0)."""

    distribution: Literal["lognormal"]
    median: Real = Field(gt=0.0, le=100.0, description="median, 0 .. 100")
    sigma: Real = Field(gt=0.0, le=5.0, description="sd of ln x, 0 .. 5 (e^5 = 148x)")

    def bounds(self, rng: tuple[float, float]) -> tuple[float, float]:
        return _bounds(self.low, self.high, rng)

    def sample(self, u: float, rng: tuple[float, float]) -> float:
        lo, hi = self.bounds(rng)
        dist = NormalDist(math.log(self.median), self.sigma)
        return math.exp(_truncated(dist, u, math.log(lo), math.log(hi)))


class Fixed(Frozen):
    """Always ``value``."""

    distribution: Literal["fixed"]
    value: Real = Field(description="the value of every run")

    def bounds(self, _rng: tuple[float, float]) -> tuple[float, float]:
        return self.value, self.value

    def sample(self, u: float, rng: tuple[float, float]) -> float:
        return self.value


Distribution = Annotated[Uniform | Normal | LogNormal | Fixed, Field(discriminator="distribution")]


def _bounds(low: float | None, high: float | None, rng: tuple[float, float]) -> tuple[float, float]:
    return (rng[0] if low is None else low), (rng[1] if high is None else high)


def _truncated(dist: NormalDist, u: float, lo: float, hi: float) -> float:
    """The u-quantile (0 <= u < 1) of ``dist`` truncated to [lo, hi]."""
    a, b = dist.cdf(lo), dist.cdf(hi)
    p = min(max(a + u * (b - a), 1e-300), 1.0 - 2.0**-53)
    return min(max(dist.inv_cdf(p), lo), hi)


def _kind(key: str) -> str:
    return "offset" if key == "initial_offset_m" else "scale"


class Spread(Frozen):
    """A SPREAD.yaml: the seed and one optional distribution per key of :data:`KEYS`."""

    seed: int = Field(
        default=0,
        ge=0,
        le=2**63 - 1,
        description="run i flies seed + i and draws from SeedSequence(seed, spawn_key=(i,))",
    )
    mass_scale: Distribution | None = Field(default=None, description="plant mass / nominal")
    inertia_scale: Distribution | None = Field(default=None, description="plant J / nominal")
    thrust_coefficient_scale: Distribution | None = Field(
        default=None, description="plant rotor thrust coefficient b / nominal"
    )
    drag_coefficient_scale: Distribution | None = Field(
        default=None, description="plant rotor drag-torque coefficient c / nominal"
    )
    motor_time_constant_scale: Distribution | None = Field(
        default=None, description="plant motor lag / the scenario's (or vehicle's)"
    )
    sensor_latency_scale: Distribution | None = Field(
        default=None, description="every sensor latency / the scenario's"
    )
    sensor_noise_scale: Distribution | None = Field(
        default=None, description="every sensor error sigma / the scenario's"
    )
    initial_offset_m: Distribution | None = Field(
        default=None,
        description="added to the initial position per ENU axis (three independent draws) [m]",
    )

    @field_validator(*KEYS)
    @classmethod
    def _in_range(cls, dist: Distribution | None, info: ValidationInfo) -> Distribution | None:
        if dist is None:
            return dist
        rng = RANGES[_kind(str(info.field_name))]
        lo, hi = dist.bounds(rng)
        if not (rng[0] <= lo <= hi <= rng[1]):
            raise ValueError(f"bounds [{lo:g}, {hi:g}] outside the range [{rng[0]:g}, {rng[1]:g}]")
        if isinstance(dist, Normal | LogNormal):
            if not lo < hi:
                raise ValueError(f"low ({lo:g}) must be below high ({hi:g})")
            log = isinstance(dist, LogNormal)
            nd = NormalDist(math.log(dist.median), dist.sigma) if log else dist._normal()
            a, b = (math.log(lo), math.log(hi)) if log else (lo, hi)
            if nd.cdf(b) - nd.cdf(a) < MIN_MASS:
                raise ValueError(f"the bounds [{lo:g}, {hi:g}] hold no probability")
        return dist

    def draw(self, i: int) -> Draw:
        """Run ``i``'s draw."""
        rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(i,)))
        u = rng.random(N_UNIFORMS).tolist()
        values: dict[str, object] = {}
        for j, key in enumerate(KEYS[:-1]):
            dist = getattr(self, key)
            if dist is not None:
                values[key] = dist.sample(u[j], RANGES["scale"])
        offset = self.initial_offset_m
        if offset is not None:
            j0 = len(KEYS) - 1
            values["initial_offset_m"] = tuple(
                offset.sample(u[j0 + a], RANGES["offset"]) for a in range(3)
            )
        return Draw(index=i, seed=self.seed + i, **values)  # type: ignore[arg-type]

    def draws(self, runs: int, first: int = 0) -> list[Draw]:
        """The draws of runs ``first`` .. ``first + runs - 1``."""
        return [self.draw(i) for i in range(first, first + runs)]


def load_spread(path: str | Path) -> Spread:
    """Load a SPREAD.yaml; ConfigError names the file, the key and the reason."""
    return load_model(path, Spread)
