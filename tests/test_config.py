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


# --- input gaps (issue 10, item 9): size, duplicate keys, 1e300, bounds ---------------------

CONFIGS = sorted([*ROOT.glob("configs/*.yaml"), *ROOT.glob("configs/*/*.yaml")])


def _loader_for(path: Path) -> object:
    from mcopter_offboard.config.mission import load_mission
    from mcopter_offboard.fleet import load_spread
    from mcopter_offboard.tune.space import load_space

    if path.parent.name == "scenarios":
        return cfg.load_scenario
    if path.parent.name == "missions":
        return load_mission
    if path.parent.name == "spreads":
        return load_spread
    if path.parent.name == "spaces":  # gain paths checked against the paper's vehicle with
        # its sensing section (paper_quad.yaml's keys and the sensing design's)
        return lambda p: load_space(p, cfg.read_yaml(ROOT / "configs/paper_quad_sensing.yaml"))
    return load_vehicle_file


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_shipped_config_loads(path: Path) -> None:
    assert _loader_for(path)(path) is not None


def test_shipped_configs_are_found() -> None:
    names = {str(p.relative_to(ROOT)) for p in CONFIGS}
    assert {"configs/paper_quad.yaml", "configs/missions/paper_square.yaml"} <= names
    assert len([n for n in names if n.startswith("configs/scenarios/")]) >= 4


def test_huge_yaml_is_refused_before_parsing(tmp_path: Path) -> None:
    """A 100 MB file (sparse: no disk used) fails at once, naming the file and the limit."""
    import time

    big = tmp_path / "big.yaml"
    with big.open("wb") as f:
        f.truncate(100 * 1024 * 1024)
    t0 = time.monotonic()
    with pytest.raises(ConfigError) as info:
        load_vehicle_file(big)
    assert time.monotonic() - t0 < 0.5
    assert str(info.value) == (
        f"{big}: 104857600 bytes: too large for a configuration file (the limit is "
        f"{cfg.MAX_YAML_BYTES} bytes = 1 MiB)"
    )


def test_yaml_just_over_the_limit_and_a_device_without_size(tmp_path: Path) -> None:
    over = tmp_path / "over.yaml"
    over.write_bytes(b"#" * (cfg.MAX_YAML_BYTES + 1))
    with pytest.raises(ConfigError, match=r"over\.yaml: 1048577 bytes: too large .*1 MiB"):
        cfg.load_scenario(over)
    if Path("/dev/zero").exists():  # st_size 0: the bounded read catches it
        with pytest.raises(ConfigError, match=r"^/dev/zero: more than 1048576 bytes: too large"):
            cfg.load_scenario("/dev/zero")


def test_huge_yaml_is_one_line_exit_2_on_the_command_line(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    from mcopter_offboard.cli import main

    big = tmp_path / "big.yaml"
    with big.open("wb") as f:
        f.truncate(100 * 1024 * 1024)
    hover = str(ROOT / "configs/scenarios/hover.yaml")
    argv = ["simulate", "--config", str(big), "--scenario", hover, "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"mcopter-offboard: error: {big}: ")
    assert "1 MiB" in err and not (tmp_path / "o").exists()


def test_alias_bomb_is_refused(tmp_path: Path) -> None:
    """Anchors referenced ten times per level: 10^9 nodes from a few hundred bytes."""
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 9):
        lines.append(f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]")
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text("\n".join(lines) + "\n")
    with pytest.raises(ConfigError, match=r"bomb\.yaml: invalid YAML: \d+ nodes once its aliases"):
        load_vehicle_file(bomb)


def test_duplicate_key_is_refused_naming_key_and_line(tmp_path: Path) -> None:
    text = PAPER_QUAD.read_text(encoding="utf-8")
    dup = tmp_path / "dup.yaml"
    dup.write_text(text.replace("  mass_kg: 4.9\n", "  mass_kg: 4.9\n  mass_kg: 9.8\n", 1))
    line = text.splitlines().index("  mass_kg: 4.9") + 1
    with pytest.raises(ConfigError) as info:
        load_vehicle_file(dup)
    assert str(info.value) == (
        f"{dup}: invalid YAML at line {line + 1}, column 3: duplicate key 'mass_kg' "
        f"(first given at line {line})"
    )
    top = tmp_path / "top.yaml"
    top.write_text(text + "\ncontroller:\n  rate_hz: 100\n")
    with pytest.raises(ConfigError, match=r"duplicate key 'controller' \(first given at line"):
        load_vehicle_file(top)
    # YAML 1.1 reads on / yes both as True: the same key twice
    with pytest.raises(ConfigError, match=r"duplicate key True"):
        cfg.read_yaml(_raw(tmp_path, "on: 1\nyes: 2\n"))


def _raw(tmp_path: Path, text: str, name: str = "raw.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_merge_key_override_is_not_a_duplicate(tmp_path: Path) -> None:
    data = cfg.read_yaml(_raw(tmp_path, "base: &b {x: 1, y: 2}\nother:\n  <<: *b\n  x: 3\n"))
    assert data == {"base": {"x": 1, "y": 2}, "other": {"x": 3, "y": 2}}


def test_exponent_without_a_dot_is_a_number(tmp_path: Path) -> None:
    text = "a: 1e3\nb: -2E-5\nc: 1.5e3\nd: +4e+2\ne: 1_000e-3\nf: .5e1\ng: 12\nh: 1e\ni: e5\n"
    data = cfg.read_yaml(_raw(tmp_path, text))
    assert data == {"a": 1000.0, "b": -2e-5, "c": 1500.0, "d": 400.0, "e": 1.0, "f": 5.0,
                    "g": 12, "h": "1e", "i": "e5"}  # fmt: skip
    assert all(isinstance(data[k], float) for k in "abcdef")
    # so 1e300 reaches the bounds (not 'a valid number'), and 1e400 (inf) the finiteness check
    text = PAPER_QUAD.read_text(encoding="utf-8")
    for value, pattern in (("1e300", r"less than or equal to 1000 \(got 1e\+300\)"),
                           ("1e400", r"finite number"), ("49e-1", None)):  # fmt: skip
        path = _raw(tmp_path, text.replace("mass_kg: 4.9", f"mass_kg: {value}"), "m.yaml")
        if pattern is None:
            assert load_vehicle_file(path).vehicle.mass_kg == 4.9
            continue
        with pytest.raises(ConfigError, match=r"vehicle\.mass_kg: .*" + pattern):
            load_vehicle_file(path)


ABSURD_VEHICLE = [
    ("vehicle.mass_kg", 1e-300, r"vehicle\.mass_kg: must be >= 0\.001: lighter than 1 g"),
    ("vehicle.mass_kg", 1e300, r"vehicle\.mass_kg: .*less than or equal to 1000"),
    ("vehicle.mass_kg", 1001, r"vehicle\.mass_kg: .*less than or equal to 1000"),
    ("vehicle.arm_length_m", 1e-9, r"arm_length_m: must be >= 0\.001"),
    ("vehicle.arm_length_m", 100.0, r"arm_length_m: .*less than or equal to 10"),
    ("vehicle.inertia_kg_m2", [[1e300, 0, 0], [0, 1, 0], [0, 0, 1]],
     r"inertia_kg_m2\[0\]\[0\]: .*less than or equal to 100000"),
    ("vehicle.inertia_kg_m2", [[1e-300, 0, 0], [0, 1e-300, 0], [0, 0, 1e-300]],
     r"smallest eigenvalue 1e-300 below 1e-09 kg m\^2"),
    ("vehicle.thrust_coefficient", 1e300, r"thrust_coefficient: .*less than or equal to 10"),
    ("vehicle.thrust_coefficient", 1e-300, r"thrust_coefficient: must be >= 1e-12"),
    ("vehicle.rotor_inertia_kg_m2", 1e300, r"rotor_inertia_kg_m2: .*less than or equal to 10"),
    ("vehicle.drag_coefficient", 5.0, r"drag_coefficient: .*less than or equal to 1"),
    ("vehicle.omega_max_rad_s", 1e300, r"omega_max_rad_s: .*less than or equal to 10000"),
    ("vehicle.motor_time_constant_s", 1e300, r"motor_time_constant_s: .*less than or equal to 2"),
    ("vehicle.gravity_m_s2", 1e-300, r"gravity_m_s2: must be >= 0\.1"),
    ("vehicle.gravity_m_s2", 1000.0, r"gravity_m_s2: .*less than or equal to 30"),
    ("vehicle.rotors.0.position_m", [1e300, 0, 0], r"rotors\[0\]\.position_m\[0\]: .*10"),
    ("controller.rate_hz", 1e300, r"controller\.rate_hz: .*less than or equal to 10000"),
    ("controller.rate_hz", 1e-300, r"controller\.rate_hz: must be >= 1"),
    ("controller.motor_sta.k1_rotation", [1e300, 30, 4],
     r"k1_rotation\[0\]: .*less than or equal to 100000"),
    ("controller.motor_sta.alpha_translation", [2, 2, 1e300],
     r"alpha_translation\[2\]: .*less than or equal to 10000000000 "),
    ("controller.motor_sta.integral_limit_translation", 1e300,
     r"integral_limit_translation: .*less than or equal to 100"),
    ("controller.motor_sta.estimator.gamma1", 1e300, r"estimator\.gamma1: .*less than"),
    ("controller.se3.ki", [1e300, 0, 0], r"se3\.ki\[0\]: .*or equal to 1000000000000000 "),
    ("controller.pid.rate_d", [1e300, 0, 0], r"pid\.rate_d\[0\]: .*less than or equal to 100"),
    ("autopilot.attitude_time_constant_s", 1e300,
     r"autopilot\.attitude_time_constant_s: .*less than or equal to 2"),
]  # fmt: skip


@pytest.mark.parametrize(("path", "value", "pattern"), ABSURD_VEHICLE)
def test_absurd_vehicle_values_are_refused(
    tmp_path: Path, path: str, value: object, pattern: str
) -> None:
    data = _paper()
    data.setdefault("autopilot", {})
    bad = _write(tmp_path, _mutate(data, path, value))
    with pytest.raises(ConfigError) as info:
        load_vehicle_file(bad)
    assert "\n" not in str(info.value)
    assert re.search(pattern, str(info.value)), str(info.value)


ABSURD_SCENARIO = [
    ("duration_s", 1e300, r"duration_s: .*less than or equal to 86400"),
    ("duration_s", 1e-300, r"duration_s: must be >= 0\.001"),
    ("physics_rate_hz", 1e300, r"physics_rate_hz: .*less than or equal to 100000"),
    ("trajectory.segment_time_s", 1e300, r"segment_time_s: .*less than or equal to 86400"),
    ("trajectory.segment_time_s", 1e-300, r"segment_time_s: must be >= 0\.001"),
    ("trajectory.points_m.1", [1e308, 0, 1], r"points_m\[1\]\[0\]: .*less than or equal to 10000"),
    ("trajectory.yaw_rad", 90.0, r"trajectory\..*yaw_rad: .*less than or equal to 6\.28"),
    ("initial.velocity_m_s", [0, 1e300, 0], r"velocity_m_s\[1\]: .*less than or equal to 100"),
    ("disturbances.acceleration_enu.steps.0.t_s", 1e300, r"steps\[0\]\.t_s: .*86400"),
    ("disturbances.acceleration_enu.sinusoids.0.frequency_hz", 1e300, r"frequency_hz: .*1000"),
    ("events.0.mass_scale", 1e-300, r"events\[0\]\.mass_scale: must be >= 0\.01"),
    ("events.0.mass_scale", 1e300, r"events\[0\]\.mass_scale: .*less than or equal to 100"),
]  # fmt: skip


@pytest.mark.parametrize(("path", "value", "pattern"), ABSURD_SCENARIO)
def test_absurd_scenario_values_are_refused(
    tmp_path: Path, path: str, value: object, pattern: str
) -> None:
    data = yaml.safe_load((ROOT / "configs/scenarios/paper_square.yaml").read_text("utf-8"))
    bad = _write(tmp_path, _mutate(data, path, value))
    with pytest.raises(ConfigError) as info:
        cfg.load_scenario(bad)
    assert "\n" not in str(info.value)
    assert re.search(pattern, str(info.value)), str(info.value)


ABSURD_MISSION = [
    ("safety.geofence.min_m", [-1e308, -2, -1], r"geofence\.min_m\[0\]: .*-10000"),
    ("safety.geofence.max_m", [3, 3, 1e308], r"geofence\.max_m\[2\]: .*or equal to 10000"),
    ("trajectory.segment_time_s", 1e300, r"segment_time_s: .*86400"),
    ("trajectory_duration_s", 1e300, r"trajectory_duration_s: .*86400"),
    ("takeoff.climb_speed_m_s", 1e300, r"climb_speed_m_s: .*less than or equal to 100"),
    ("land.timeout_s", 1e300, r"land\.timeout_s: .*86400"),
    ("safety.link_timeout_s", 1e300, r"link_timeout_s: .*less than or equal to 60"),
    ("safety.max_rate_rad_s", 1e300, r"max_rate_rad_s: .*less than or equal to 100"),
    ("safety.hold_s", 1e300, r"hold_s: .*less than or equal to 3600"),
]  # fmt: skip


@pytest.mark.parametrize(("path", "value", "pattern"), ABSURD_MISSION)
def test_absurd_mission_values_are_refused(
    tmp_path: Path, path: str, value: object, pattern: str
) -> None:
    from mcopter_offboard.config.mission import load_mission

    data = yaml.safe_load((ROOT / "configs/missions/paper_square.yaml").read_text("utf-8"))
    bad = _write(tmp_path, _mutate(data, path, value))
    with pytest.raises(ConfigError) as info:
        load_mission(bad)
    assert "\n" not in str(info.value)
    assert re.search(pattern, str(info.value)), str(info.value)


def _unbounded_numbers(node: object, where: str, defs: dict, seen: set) -> list[str]:
    """Key paths of the numbers in a JSON schema without a maximum."""
    if not isinstance(node, dict):
        return []
    if "$ref" in node:
        name = node["$ref"].rsplit("/", 1)[-1]
        if (name, where) in seen:
            return []
        seen.add((name, where))
        return _unbounded_numbers(defs[name], where, defs, seen)
    found = []
    number = node.get("type") in ("number", "integer") and not {"enum", "const"} & set(node)
    if number and not {"maximum", "exclusiveMaximum"} & set(node):
        found.append(where)
    for key, value in node.get("properties", {}).items():
        found += _unbounded_numbers(value, f"{where}.{key}", defs, seen)
    for i, value in enumerate(node.get("prefixItems", [])):
        found += _unbounded_numbers(value, f"{where}[{i}]", defs, seen)
    if isinstance(node.get("items"), dict):
        found += _unbounded_numbers(node["items"], f"{where}[]", defs, seen)
    for key in ("anyOf", "oneOf", "allOf"):
        for value in node.get(key, []):
            found += _unbounded_numbers(value, where, defs, seen)
    return found


def test_every_number_in_the_config_schemas_has_an_upper_bound() -> None:
    from mcopter_offboard.config.mission import MissionConfig

    unbounded = []
    for model in (cfg.VehicleFile, cfg.ScenarioConfig, MissionConfig):
        schema = model.model_json_schema()
        unbounded += _unbounded_numbers(schema, model.__name__, schema.get("$defs", {}), set())
    # the rotor axis is bounded by its unit norm (checked by RotorConfig)
    assert [u for u in unbounded if ".rotors[].axis[" not in u] == []
