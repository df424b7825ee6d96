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
    # gains: a sign error is refused, naming the entry (0 only where it switches a term off)
    ("controller.motor_sta.k1_rotation", [-1, 2, 3],
     r"controller\.motor_sta\.k1_rotation\[0\]: .*greater than 0 \(got -1\)"),
    ("controller.motor_sta.k1_translation", [5, 5, 0],
     r"controller\.motor_sta\.k1_translation\[2\]: .*greater than 0 \(got 0\)"),
    ("controller.motor_sta.k2_rotation", [20, -20, 3],
     r"motor_sta\.k2_rotation\[1\]: .*greater than 0"),
    ("controller.motor_sta.alpha_translation", [2, 2, -20],
     r"motor_sta\.alpha_translation\[2\]: .*greater than or equal to 0"),
    ("controller.motor_sta.boundary_layer_rotation", [0.1, -0.1, 0.1],
     r"motor_sta\.boundary_layer_rotation\[1\]: .*greater than or equal to 0"),
    ("controller.motor_sta.position_filter_rad_s", -2.0,
     r"motor_sta\.position_filter_rad_s: .*greater than or equal to 0"),
    ("controller.motor_sta.linear.k_translation", [11, 11, -31.3],
     r"motor_sta\.linear\.k_translation\[2\]: .*greater than 0"),
    ("controller.motor_sta.linear.ki_rotation", [-200, 200, 20],
     r"motor_sta\.linear\.ki_rotation\[0\]: .*greater than or equal to 0"),
    ("controller.motor_sta.k1_rotation", [30, "fast", 4],
     r"motor_sta\.k1_rotation\[1\]: .*valid number"),
    ("controller.se3.kx", [115.5, -115.5, 224.92], r"controller\.se3\.kx\[1\]: .*greater than 0"),
    ("controller.se3.kw", [89.9, 89.9, 0], r"controller\.se3\.kw\[2\]: .*greater than 0"),
    ("controller.se3.ki", [-1, 0, 0], r"controller\.se3\.ki\[0\]: .*greater than or equal to 0"),
    ("controller.pid.rate_p", [-89.9, 89.9, 10.3],
     r"controller\.pid\.rate_p\[0\]: .*greater than 0"),
    ("controller.pid.velocity_i", [0, 0, -1],
     r"controller\.pid\.velocity_i\[2\]: .*greater than or equal to 0"),
]  # fmt: skip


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


def test_gains_may_be_zero_where_zero_switches_a_term_off(tmp_path: Path) -> None:
    data = _paper()
    sta = data["controller"]["motor_sta"]
    for key in ("alpha_rotation", "alpha_translation", "boundary_layer_rotation",
                "boundary_layer_translation"):  # fmt: skip
        sta[key] = [0.0, 0.0, 0.0]
    sta["position_filter_rad_s"] = 0.0
    sta["linear"]["ki_rotation"] = sta["linear"]["ki_translation"] = [0, 0, 0]
    data["controller"]["se3"]["ki"] = [0, 0, 0]
    pid = data["controller"]["pid"]
    pid["velocity_i"] = pid["rate_i"] = pid["rate_d"] = pid["velocity_d"] = [0, 0, 0]
    controller = load_vehicle_file(_write(tmp_path, data)).controller
    assert controller.motor_sta.boundary_layer_rotation == (0.0, 0.0, 0.0)
    assert controller.se3.ki == (0.0, 0.0, 0.0) and controller.pid.velocity_i == (0.0, 0.0, 0.0)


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
    utf16 = tmp_path / "utf16.yaml"
    utf16.write_bytes(b"\xff\xfev\x00e\x00h\x00:\x00")  # UTF-16 with its byte-order mark
    with pytest.raises(ConfigError) as info:
        load_vehicle_file(utf16)
    assert str(info.value) == f"{utf16}: not UTF-8 text (byte 0xff at offset 0)"
    latin1 = tmp_path / "latin1.yaml"
    latin1.write_bytes("vehicle:\n  name: quadricopt\xe8re\n".encode("latin-1"))
    with pytest.raises(
        ConfigError, match=r"latin1\.yaml: not UTF-8 text \(byte 0xe8 at offset 27\)"
    ):
        cfg.load_scenario(latin1)


def test_non_utf8_yaml_is_a_clean_cli_error(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """simulate (and mcopter-sim, same loader) on a non-UTF-8 file: one line, exit 2."""
    from mcopter_offboard.cli import main
    from mcopter_sim.cli import main as sim_main

    bad = tmp_path / "bad.yaml"
    bad.write_bytes(b"\xff\xfe\x00\x01garbage")
    why = f"{bad}: not UTF-8 text (byte 0xff at offset 0)"
    hover = str(ROOT / "configs/scenarios/hover.yaml")
    argv = ["simulate", "--config", str(bad), "--scenario", hover, "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    assert capsys.readouterr().err == f"mcopter-offboard: error: {why}\n"
    assert not (tmp_path / "o").exists()
    assert sim_main(["--config", str(bad)]) == 2
    assert capsys.readouterr().err == f"mcopter-sim: error: {why}\n"
    assert sim_main(["--config", str(PAPER_QUAD), "--scenario", str(bad)]) == 2
    assert capsys.readouterr().err == f"mcopter-sim: error: {why}\n"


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
