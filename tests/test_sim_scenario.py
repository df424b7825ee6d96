"""Scenario YAML: the shipped files load with the paper's numbers; bad input is a ConfigError."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from mcopter_offboard.config import ConfigError, load_scenario, load_vehicle_file
from mcopter_sim import Plant
from mcopter_sim.disturbances import AeroAcceleration

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "configs/scenarios").glob("*.yaml"))


def paper_acceleration(t: float) -> tuple[float, float, float]:
    return (
        0.5 * math.sin(2 * math.pi * 0.25 * t) + 0.5 * (t >= 6),
        0.5 * math.cos(2 * math.pi * 0.2 * t),
        0.3 * math.sin(2 * math.pi * 0.5 * t),
    )


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_shipped_scenarios_load_and_start_where_they_say(path):
    sc = load_scenario(path)
    assert sc.name == path.stem
    vehicle = load_vehicle_file(ROOT / "configs/paper_quad.yaml").vehicle
    p = Plant(vehicle, sc)
    np.testing.assert_array_equal(p.state.p_enu, sc.initial.position_m)
    assert p.landed == sc.initial.starts_on_ground


def test_expected_scenarios_exist():
    names = {p.stem for p in SCENARIOS}
    assert {"paper_square", "paper_square_realistic", "hover", "figure_eight_wind"} <= names


@pytest.mark.parametrize("name", ["paper_square", "paper_square_realistic"])
def test_paper_scenario_numbers(name):
    sc = load_scenario(ROOT / f"configs/scenarios/{name}.yaml")
    assert sc.duration_s == 20.0 and sc.physics_rate_hz == 1000.0
    assert sc.controller_rate_hz == 250.0 and sc.steps_per_control == 4
    assert sc.trajectory.kind == "waypoints" and sc.trajectory.mode == "smooth"
    assert sc.trajectory.points_m == ((0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1), (0, 0, 1))
    assert sc.trajectory.segment_time_s == 4.0
    assert sc.initial.position_m == (0, 0, 1) and not sc.initial.starts_on_ground
    assert [(e.t_s, e.mass_scale, e.inertia_scale) for e in sc.events] == [(10.0, 1.3, 1.3)]
    aero = AeroAcceleration.from_config(sc.disturbances.acceleration_enu)
    for t in np.linspace(0.0, 20.0, 401):
        np.testing.assert_allclose(aero.at(t), paper_acceleration(t), rtol=0, atol=1e-15)
        np.testing.assert_allclose(
            sc.disturbances.acceleration_enu.at(t), paper_acceleration(t), rtol=0, atol=1e-15
        )
    if name == "paper_square":
        assert sc.motor_time_constant_s == 0.0
        assert sc.sensors.position.rate_hz is None and sc.sensors.position.position_sigma_m == 0
    else:
        assert sc.motor_time_constant_s == 0.030
        pos, att = sc.sensors.position, sc.sensors.attitude
        assert (pos.rate_hz, pos.latency_s, pos.position_sigma_m) == (30.0, 0.005, 0.005)
        assert (att.rate_hz, att.latency_s) == (100.0, 0.005)
        assert (att.attitude_sigma_deg, att.rate_sigma_rad_s) == (0.2, 0.01)


def test_figure_eight_has_2_m_s_wind():
    sc = load_scenario(ROOT / "configs/scenarios/figure_eight_wind.yaml")
    assert sc.trajectory.kind == "figure_eight"
    assert np.linalg.norm(sc.disturbances.wind_enu_m_s) == 2.0
    assert not sc.disturbances.drag.is_zero


BASE = {"name": "t", "duration_s": 5.0, "trajectory": {"kind": "hover", "position_m": [0, 0, 1]}}


def merge(base: dict, patch: dict) -> dict:
    out = dict(base)
    for k, v in patch.items():
        out[k] = merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


BAD = [
    ({"duration_s": -1.0}, "duration_s: Input should be greater than 0"),
    ({"duration_s": "long"}, "duration_s: Input should be a valid number"),
    ({"bogus": 1}, "bogus: unknown key"),
    (
        {"disturbances": {"drag": {"linear_n_s_m": [0.1, -0.1, 0.1]}}},
        "disturbances.drag.linear_n_s_m[1]: Input should be greater than or equal to 0 (got -0.1)",
    ),
    (
        {"disturbances": {"drag": {"linear": [0.1, 0.1, 0.1]}}},
        "disturbances.drag.linear: unknown key",
    ),
    ({"disturbances": {"wind_enu_m_s": [1.0, 2.0]}}, "disturbances.wind_enu_m_s"),
    (
        {"disturbances": {"acceleration_enu": {"sinusoids": [{"amplitude_m_s2": [1, 0, 0]}]}}},
        "disturbances.acceleration_enu.sinusoids[0].frequency_hz: missing required key",
    ),
    (
        {"disturbances": {"turbulence": {"airspeed_m_s": 3.0}}},
        "disturbances.turbulence: give either",
    ),
    (
        {"disturbances": {"turbulence": {"intensity_m_s": [1, 1, 1], "altitude_m": 10.0}}},
        "disturbances.turbulence: give either",
    ),
    (
        {"events": [{"t_s": 5.0, "mass_scale": 0.0}]},
        "events[0].mass_scale: Input should be greater than 0",
    ),
    ({"events": [{"t_s": 5.0}, {"t_s": 2.0}]}, "events must be in time order"),
    (
        {"physics_rate_hz": 1000.0, "controller_rate_hz": 300.0},
        "whole multiple of controller_rate_hz",
    ),
    (
        {"initial": {"position_m": [0, 0, 1], "on_ground": True}},
        "initial: on_ground needs position_m z = 0 (got 1)",
    ),
    ({"initial": {"position_m": [0, 0, -1]}}, "below the ground"),
    ({"trajectory": {"kind": "spiral"}}, "trajectory: Input tag 'spiral'"),
    (
        {"sensors": {"position": {"rate_hz": 0}}},
        "sensors.position.rate_hz: Input should be greater than 0",
    ),
    ({"sensors": {"attitude": {"sigma": 0.1}}}, "sensors.attitude.sigma: unknown key"),
    (
        {"motor_time_constant_s": -0.01},
        "motor_time_constant_s: Input should be greater than or equal to 0",
    ),
    ({"ground": {"crash_tilt_deg": 200}}, "ground.crash_tilt_deg"),
]


@pytest.mark.parametrize(("patch", "expected"), BAD, ids=[str(i) for i in range(len(BAD))])
def test_bad_scenario_names_file_key_and_reason(tmp_path, patch, expected):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(merge(BASE, patch)))
    with pytest.raises(ConfigError) as err:
        load_scenario(path)
    msg = str(err.value)
    assert msg.startswith(f"{path}: ")
    assert expected in msg


def test_missing_file_and_bad_yaml(tmp_path):
    with pytest.raises(ConfigError, match="cannot read file"):
        load_scenario(tmp_path / "nope.yaml")
    path = tmp_path / "broken.yaml"
    path.write_text("name: [unclosed\n")
    with pytest.raises(ConfigError, match="invalid YAML at line"):
        load_scenario(path)
