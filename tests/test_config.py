"""Vehicle YAML: the paper's Table 1 loads; every bad input is one clear error."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest
import yaml
from pydantic import BaseModel

from mcopter_offboard import config as cfg
from mcopter_offboard.config import ConfigError, load_vehicle_file

ROOT = Path(__file__).resolve().parents[1]
PAPER_QUAD = ROOT / "configs" / "paper_quad.yaml"


def _write(tmp_path: Path, data: object, name: str = "v.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def _paper() -> dict:
    return yaml.safe_load(PAPER_QUAD.read_text(encoding="utf-8"))


def test_paper_table_1_values() -> None:
    v = load_vehicle_file(PAPER_QUAD).vehicle
    assert v.mass_kg == 4.9
    assert v.inertia[0, 0] == v.inertia[1, 1] == 21.6e-3
    assert v.inertia[2, 2] == 43.2e-3
    assert v.rotor_inertia_kg_m2 == 3.357e-5
    assert v.arm_length_m == 0.45
    assert v.drag_coefficient == 1.14e-7
    assert v.thrust_coefficient == 2.98e-5
    assert v.n_rotors == 4
    # w_hover = sqrt(m g / (4 b))
    assert math.isclose(v.omega_hover_rad_s, math.sqrt(4.9 * 9.81 / (4 * 2.98e-5)), rel_tol=1e-12)
    assert 1.9 < v.thrust_to_weight < 2.1


def test_config_objects_are_immutable() -> None:
    v = load_vehicle_file(PAPER_QUAD).vehicle
    with pytest.raises(Exception, match="frozen"):
        v.mass_kg = 1.0  # type: ignore[misc]
    j = v.inertia
    j[0, 0] = 99.0
    assert v.inertia[0, 0] == 21.6e-3


def _mutate(data: dict, path: str, value: object) -> dict:
    node = data
    keys = path.split(".")
    for key in keys[:-1]:
        node = node[int(key)] if isinstance(node, list) else node[key]
    last = keys[-1]
    if value is _DELETE:
        del node[last]
    elif isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value
    return data


_DELETE = object()

BAD_INPUTS = [
    ("vehicle.mass_kg", -4.9, r"vehicle\.mass_kg: .*greater than 0"),
    ("vehicle.mass_kg", "heavy", r"vehicle\.mass_kg: .*valid number"),
    ("vehicle.mass_kg", True, r"vehicle\.mass_kg: .*valid number"),
    ("vehicle.mass_kg", float("nan"), r"vehicle\.mass_kg: .*finite"),
    ("vehicle.mass_kg", _DELETE, r"vehicle\.mass_kg: missing required key"),
    ("vehicle.wingspan_m", 2.0, r"vehicle\.wingspan_m: unknown key"),
    ("vehicle.inertia_kg_m2", [[1, 0, 0], [0, -1, 0], [0, 0, 1]], r"positive definite"),
    ("vehicle.inertia_kg_m2", [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]], r"symmetric"),
    ("vehicle.inertia_kg_m2", [[1, 0, 0], [0, 1, 0]], r"vehicle\.inertia_kg_m2"),
    ("vehicle.omega_max_rad_s", 600.0, r"cannot hover.*635\.0 rad/s"),
    ("vehicle.omega_min_rad_s", 950.0, r"omega_min_rad_s must be below"),
    ("vehicle.rotors.0.spin", 2, r"vehicle\.rotors\[0\]\.spin"),
    ("vehicle.rotors.1.axis", [0, 0, 2], r"vehicle\.rotors\[1\]: .*unit vector"),
    ("vehicle.rotors.2.position_m", [0, 0], r"vehicle\.rotors\[2\]\.position_m"),
    ("controller.rate_hz", 0, r"controller\.rate_hz: .*greater than 0"),
    ("controller", _DELETE, r"controller: missing required key"),
]


@pytest.mark.parametrize(("path", "value", "pattern"), BAD_INPUTS)
def test_bad_input_names_file_key_and_reason(
    tmp_path: Path, path: str, value: object, pattern: str
) -> None:
    bad = _write(tmp_path, _mutate(_paper(), path, value))
    with pytest.raises(ConfigError) as info:
        load_vehicle_file(bad)
    message = str(info.value)
    assert message.startswith(f"{bad}: ")
    assert "\n" not in message
    assert re.search(pattern, message), message


def test_missing_file_and_bad_yaml_and_wrong_root(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"nope\.yaml: cannot read file"):
        load_vehicle_file(tmp_path / "nope.yaml")
    broken = tmp_path / "broken.yaml"
    broken.write_text("vehicle: [1, 2\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=r"broken\.yaml: invalid YAML at line \d+"):
        load_vehicle_file(broken)
    scalar = _write(tmp_path, 42, "scalar.yaml")
    with pytest.raises(ConfigError, match=r"<root>: expected a mapping"):
        load_vehicle_file(scalar)


def test_hexacopter_is_configuration_not_code(tmp_path: Path) -> None:
    data = _paper()
    rotors = []
    for i in range(6):
        a = i * math.pi / 3
        pos = [0.45 * math.cos(a), 0.45 * math.sin(a), 0.0]
        rotors.append({"position_m": pos, "spin": 1 if i % 2 == 0 else -1})
    data["vehicle"]["rotors"] = rotors
    data["vehicle"]["omega_max_rad_s"] = 700.0
    v = load_vehicle_file(_write(tmp_path, data)).vehicle
    assert v.n_rotors == 6
    assert math.isclose(v.omega_hover_rad_s, math.sqrt(4.9 * 9.81 / (6 * 2.98e-5)))


def _models(module: object) -> list[type[BaseModel]]:
    found = []
    for name in dir(module):
        obj = getattr(module, name)
        if (
            isinstance(obj, type)
            and issubclass(obj, BaseModel)
            and obj.__module__.startswith("mcopter_offboard.config")
        ):
            found.append(obj)
    return found


def test_every_public_parameter_is_documented() -> None:
    """python-control style: every config field has a description (units live there)."""
    import importlib
    import pkgutil

    undocumented = []
    for info in pkgutil.iter_modules(cfg.__path__):
        module = importlib.import_module(f"mcopter_offboard.config.{info.name}")
        for model in _models(module):
            for field_name, field in model.model_fields.items():
                if field_name != "kind" and not field.description:
                    undocumented.append(f"{model.__name__}.{field_name}")
    assert undocumented == []
