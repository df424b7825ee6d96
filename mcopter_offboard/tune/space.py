"""The search space of ``tune``: which gains of the vehicle YAML vary, over which range.

A SPACE file (``configs/spaces/*.yaml``)::

    controller: se3                  # the registry controller every trial flies
    parameters:                      # path into the vehicle YAML -> range
      controller.se3.kx[0,1]: {low: 5.0, high: 500.0, log: true}
      controller.se3.kx[2]: {low: 5.0, high: 500.0, log: true}
      controller.se3.kv: {low: 2.0, high: 40.0}
    cost: {max_error_weight: 0.5}    # optional: the cost's weights (tune.cost.CostWeights)
    start: {controller.se3.kx[0,1]: 75.0, ...}  # optional: the first trial's values

A path is dotted keys under ``controller``; an optional ``[i,j]`` picks components of a
vector gain (per axis x, y, z), which then share one value (``[0,1]``: x and y tied);
without it every component takes the value. ``log: true`` samples the range log-uniformly
(``low > 0``). The first trial flies ``start`` (every parameter, inside its range) or,
without it, the vehicle file's own values when they lie in the space. Every path must name a
number or a vector of numbers in the vehicle YAML, and both ends of every range must be
values that file accepts (its own bounds), checked at load: a bad file is one
:class:`~mcopter_offboard.config.ConfigError` naming the file, the key and the reason.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from pydantic import Field, ValidationError, model_validator

from ..config import ConfigError, VehicleFile, read_yaml
from ..config.errors import from_validation_error
from ..config.types import Frozen
from .cost import CostWeights

#: ``a.b.c`` or ``a.b.c[0,1]``: dotted identifiers, optional component indices.
_PATH = re.compile(
    r"^(?P<keys>[A-Za-z_]\w*(?:\.[A-Za-z_]\w*)*)(?:\[(?P<idx>\d+(?:\s*,\s*\d+)*)\])?$"
)
#: Most parameters of one space (Optuna's samplers degrade far earlier).
MAX_PARAMETERS = 64


class GainRange(Frozen):
    """The range of one tuned value (in the unit of the gain it sets)."""

    low: float = Field(allow_inf_nan=False, description="lowest value")
    high: float = Field(allow_inf_nan=False, description="highest value, above low")
    log: bool = Field(default=False, description="sample log-uniformly (low > 0)")

    @model_validator(mode="after")
    def _ordered(self) -> GainRange:
        if not self.low < self.high:
            raise ValueError(f"low ({self.low:g}) must be below high ({self.high:g})")
        if self.log and self.low <= 0:
            raise ValueError(f"log: true needs low > 0 (got {self.low:g})")
        return self


class SpaceFile(Frozen):
    """A SPACE YAML as written (paths checked against a vehicle by :func:`load_space`)."""

    controller: str = Field(default="motor_sta", max_length=100, description="registry name")
    parameters: dict[str, GainRange] = Field(
        min_length=1, max_length=MAX_PARAMETERS, description="path -> range"
    )
    cost: CostWeights = Field(default_factory=CostWeights, description="the cost's weights")
    start: dict[str, float] | None = Field(
        default=None, description="the first trial's value of every parameter"
    )

    @model_validator(mode="after")
    def _start_in_space(self) -> SpaceFile:
        if self.start is None:
            return self
        if set(self.start) != set(self.parameters):
            missing = sorted(set(self.parameters) - set(self.start))
            extra = sorted(set(self.start) - set(self.parameters))
            raise ValueError(
                f"start must give every parameter (missing {missing}, not parameters {extra})"
            )
        for name, value in self.start.items():
            rng = self.parameters[name]
            if not rng.low <= value <= rng.high:
                raise ValueError(f"start: {name} = {value:g} outside {rng.low:g} .. {rng.high:g}")
        return self


@dataclass(frozen=True)
class Parameter:
    """One tuned value: YAML ``keys`` (from the root), vector ``indices`` (None: a scalar,
    () : every component) and its range."""

    name: str
    keys: tuple[str, ...]
    indices: tuple[int, ...] | None
    range: GainRange


@dataclass(frozen=True)
class SearchSpace:
    """The checked space: the controller, the parameters, the cost weights, the vehicle
    YAML (as a mapping) that every trial modifies and the SPACE file's ``start``."""

    source: Path
    controller: str
    parameters: tuple[Parameter, ...]
    cost: CostWeights
    base: Mapping
    given_start: Mapping[str, float] | None = None

    def vehicle_data(self, values: Mapping[str, float]) -> dict:
        """The vehicle YAML mapping with each parameter set to ``values[name]``."""
        data = copy.deepcopy(dict(self.base))
        for p in self.parameters:
            _set(data, p, float(values[p.name]))
        return data

    def vehicle(self, values: Mapping[str, float]) -> VehicleFile:
        """The vehicle file of one trial; ConfigError if a value is refused by its schema."""
        try:
            return VehicleFile.model_validate(self.vehicle_data(values))
        except ValidationError as exc:
            raise from_validation_error(f"{self.source} (trial {dict(values)})", exc) from None

    def start(self) -> dict[str, float] | None:
        """The first trial: the SPACE file's ``start``, else the vehicle's own values (tied
        components equal, inside every range), else None."""
        if self.given_start is not None:
            return dict(self.given_start)
        out = {}
        for p in self.parameters:
            node = _get(self.base, p.keys)
            vals = [node] if p.indices is None else [node[i] for i in p.indices or range(len(node))]
            if len({float(v) for v in vals}) != 1:
                return None
            v = float(vals[0])
            if not p.range.low <= v <= p.range.high:
                return None
            out[p.name] = v
        return out


def load_space(path: str | Path, vehicle_data: Mapping) -> SearchSpace:
    """Read and check a SPACE file against a vehicle YAML mapping (see the module doc)."""
    path = Path(path)
    data = read_yaml(path)
    try:
        spec = SpaceFile.model_validate(data)
    except ValidationError as exc:
        raise from_validation_error(path, exc) from None
    params = tuple(
        _parameter(path, name, rng, vehicle_data) for name, rng in spec.parameters.items()
    )
    space = SearchSpace(path, spec.controller, params, spec.cost, vehicle_data, spec.start)
    for p in params:
        for end in (p.range.low, p.range.high):
            try:
                VehicleFile.model_validate(_with(vehicle_data, p, end))
            except ValidationError as exc:
                reasons = (e["msg"].removeprefix("Value error, ") for e in exc.errors())
                reason = "; ".join(dict.fromkeys(reasons))
                raise ConfigError(
                    f"{path}: parameters.{p.name}: {end:g} is refused by the vehicle file "
                    f"({reason})"
                ) from None
    return space


def _parameter(path: Path, name: str, rng: GainRange, vehicle: Mapping) -> Parameter:
    where = f"{path}: parameters.{name}"
    m = _PATH.match(name)
    if m is None:
        raise ConfigError(f"{where}: not a path like controller.se3.kx or controller.se3.kx[0,1]")
    keys = tuple(m["keys"].split("."))
    if keys[0] != "controller" or len(keys) < 2:
        raise ConfigError(f"{where}: a tuned gain lies under controller (controller.<law>.<gain>)")
    try:
        node = _get(vehicle, keys)
    except (KeyError, TypeError):
        raise ConfigError(f"{where}: no such key in the vehicle file") from None
    if m["idx"] is None:
        if isinstance(node, list | tuple):
            return Parameter(name, keys, (), rng)
        if isinstance(node, bool) or not isinstance(node, int | float):
            raise ConfigError(f"{where}: not a number in the vehicle file (got {node!r:.40})")
        return Parameter(name, keys, None, rng)
    idx = tuple(int(i) for i in m["idx"].split(","))
    if not isinstance(node, list | tuple):
        raise ConfigError(f"{where}: [..] indexes a vector, but the vehicle file has {node!r:.40}")
    bad = [i for i in idx if i >= len(node)]
    if bad or len(set(idx)) != len(idx):
        raise ConfigError(f"{where}: indices {list(idx)} outside 0..{len(node) - 1} or repeated")
    return Parameter(name, keys, idx, rng)


def _get(data: Mapping, keys: tuple[str, ...]) -> object:
    node: object = data
    for k in keys:
        node = node[k]  # type: ignore[index]
    return node


def _set(data: dict, p: Parameter, value: float) -> None:
    parent = _get(data, p.keys[:-1])
    leaf = p.keys[-1]
    if p.indices is None:
        parent[leaf] = value  # type: ignore[index]
        return
    vec = list(parent[leaf])  # type: ignore[index]
    for i in p.indices or range(len(vec)):
        vec[i] = value
    parent[leaf] = vec  # type: ignore[index]


def _with(data: Mapping, p: Parameter, value: float) -> dict:
    out = copy.deepcopy(dict(data))
    _set(out, p, value)
    return out
