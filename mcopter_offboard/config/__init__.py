"""Typed, immutable configuration loaded from YAML, with clear errors.

Every loader raises :class:`ConfigError` naming the file, the key path and the reason.
"""

from __future__ import annotations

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
    "ControllerConfig",
    "RotorConfig",
    "ScenarioConfig",
    "VehicleConfig",
    "VehicleFile",
    "load_model",
    "load_scenario",
    "load_vehicle_file",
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


def read_yaml(path: str | Path) -> dict:
    """Read a YAML mapping; any I/O, encoding (not UTF-8) or syntax problem becomes a
    :class:`ConfigError`."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read file ({exc.strerror or exc})") from None
    except UnicodeDecodeError as exc:
        byte = exc.object[exc.start]
        raise ConfigError(
            f"{path}: not UTF-8 text (byte 0x{byte:02x} at offset {exc.start})"
        ) from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise ConfigError(f"{path}: invalid YAML{where}: {getattr(exc, 'problem', exc)}") from None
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
