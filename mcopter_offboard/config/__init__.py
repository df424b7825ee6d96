"""Typed, immutable configuration loaded from YAML, with clear errors.

Every loader raises :class:`ConfigError` naming the file, the key path and the reason.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import TypeVar

import yaml
from pydantic import BaseModel, Field, ValidationError

from .autopilot import AutopilotInterfaceConfig
from .errors import ConfigError, from_validation_error
from .gains import ControllerConfig
from .scenario import ScenarioConfig
from .types import Frozen
from .vehicle import GRAVITY_M_S2, RotorConfig, VehicleConfig

__all__ = [
    "GRAVITY_M_S2",
    "AutopilotInterfaceConfig",
    "ConfigError",
    "ConfigLoader",
    "ControllerConfig",
    "RotorConfig",
    "ScenarioConfig",
    "VehicleConfig",
    "VehicleFile",
    "load_model",
    "load_scenario",
    "load_vehicle_file",
    "parse_yaml",
    "read_yaml",
]

M = TypeVar("M", bound=BaseModel)


class VehicleFile(Frozen):
    """A vehicle YAML such as ``configs/paper_quad.yaml``."""

    vehicle: VehicleConfig
    controller: ControllerConfig = Field(description="control law settings and gains")
    autopilot: AutopilotInterfaceConfig = Field(
        default_factory=AutopilotInterfaceConfig,
        description="attitude / rates outputs: thrust mapping and the autopilot's attitude loop",
    )


#: Largest YAML file read [bytes]: the shipped configs are below 4 kB; a file 250 times that
#: is no hand-written configuration, and reading stops there (PyYAML needs ~ 30 x a file's
#: size in memory and minutes for 100 MB).
MAX_YAML_BYTES = 1024 * 1024
#: Largest number of nodes after expanding aliases (anchors referenced many times can make a
#: small file a huge document, the "billion laughs").
MAX_YAML_NODES = 1_000_000

#: YAML 1.2 floats that YAML 1.1 (PyYAML) reads as strings: an exponent without a dot
#: (1e3, -2E-5) or without its sign (1.5e3); ``.inf`` / ``.nan`` stay what they were.
_FLOAT_WITH_EXPONENT = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")


#: libyaml's parser when PyYAML has it (5 x faster: ~ 2 s for a 1 MiB file of numbers).
_SafeLoader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class ConfigLoader(_SafeLoader):
    """PyYAML's safe loader, stricter: a key given twice in one mapping is an error (not the
    last one silently winning), and ``1e300`` is a number as in YAML 1.2."""

    def construct_mapping(self, node: yaml.Node, deep: bool = False) -> dict:
        if isinstance(node, yaml.MappingNode):
            seen: dict[object, yaml.Node] = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue  # '<<: *base' merges; a key given beside it overrides
                key = self.construct_object(key_node, deep=deep)
                try:
                    first = seen.setdefault(key, key_node)
                except TypeError:
                    continue  # unhashable: the base class says so
                if first is not key_node:
                    raise yaml.constructor.ConstructorError(
                        None,
                        None,
                        f"duplicate key {key!r} (first given at line {first.start_mark.line + 1})",
                        key_node.start_mark,
                    )
        return super().construct_mapping(node, deep=deep)


ConfigLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float", _FLOAT_WITH_EXPONENT, list("-+0123456789.")
)


def _expanded_nodes(node: yaml.Node, memo: dict[int, int]) -> int:
    """Nodes of ``node`` with every alias expanded (memoised: linear in the file)."""
    key = id(node)
    if key not in memo:
        memo[key] = 1  # a recursive alias counts once (and is refused by pydantic later)
        if isinstance(node, yaml.SequenceNode):
            memo[key] = 1 + sum(_expanded_nodes(child, memo) for child in node.value)
        elif isinstance(node, yaml.MappingNode):
            memo[key] = 1 + sum(
                _expanded_nodes(k, memo) + _expanded_nodes(v, memo) for k, v in node.value
            )
    return memo[key]


def _read_text(path: Path) -> str:
    """The file's text, refused beyond :data:`MAX_YAML_BYTES` before it is read in full."""
    limit = f"too large for a configuration file (the limit is {MAX_YAML_BYTES} bytes = 1 MiB)"
    try:
        with path.open("rb") as f:
            size = os.fstat(f.fileno()).st_size
            if size > MAX_YAML_BYTES:
                raise ConfigError(f"{path}: {size} bytes: {limit}")
            raw = f.read(MAX_YAML_BYTES + 1)  # a pipe or /dev/zero has no size: bound the read
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read file ({exc.strerror or exc})") from None
    if len(raw) > MAX_YAML_BYTES:
        raise ConfigError(f"{path}: more than {MAX_YAML_BYTES} bytes: {limit}")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        byte = exc.object[exc.start]
        raise ConfigError(
            f"{path}: not UTF-8 text (byte 0x{byte:02x} at offset {exc.start})"
        ) from None


def parse_yaml(text: str) -> object:
    """Parse YAML text with :class:`ConfigLoader` (duplicate keys refused, 1e3 a float,
    at most :data:`MAX_YAML_NODES` nodes after aliases); raises ``yaml.YAMLError``."""
    loader = ConfigLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        nodes = _expanded_nodes(node, {})
        if nodes > MAX_YAML_NODES:
            raise yaml.YAMLError(
                f"{nodes} nodes once its aliases are expanded (the limit is {MAX_YAML_NODES})"
            )
        return loader.construct_document(node)
    finally:
        loader.dispose()


def read_yaml(path: str | Path) -> dict:
    """Read a YAML mapping; any I/O, size (over :data:`MAX_YAML_BYTES`), encoding (not
    UTF-8), syntax or duplicate-key problem becomes a :class:`ConfigError`."""
    path = Path(path)
    text = _read_text(path)
    try:
        data = parse_yaml(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or exc
        raise ConfigError(f"{path}: invalid YAML{where}: {problem}") from None
    except RecursionError:
        raise ConfigError(f"{path}: invalid YAML: nested too deeply") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: <root>: expected a mapping of keys, got {type(data).__name__}")
    return data


def load_model(path: str | Path, model: type[M]) -> M:
    """Load ``path`` into ``model``, raising :class:`ConfigError` on any problem."""
    data = read_yaml(path)
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise from_validation_error(path, exc) from None


def load_vehicle_file(path: str | Path) -> VehicleFile:
    """Load a vehicle YAML (``vehicle`` + ``controller`` sections)."""
    return load_model(path, VehicleFile)


def load_scenario(path: str | Path) -> ScenarioConfig:
    """Load a scenario YAML such as ``configs/scenarios/paper_square.yaml``."""
    return load_model(path, ScenarioConfig)
