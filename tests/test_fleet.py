"""The batched closed loop: member k = the single flight with the same draw; the spread."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from mcopter_offboard.config import load_scenario, load_vehicle_file
from mcopter_offboard.control.registry import make_controller
from mcopter_offboard.fleet import Draw, Spread, fly_fleet
from mcopter_offboard.harness import run_closed_loop
from mcopter_offboard.metrics import compute_metrics

ROOT = Path(__file__).resolve().parents[1]
CONTROLLERS = ("motor_sta", "se3", "pid")


@pytest.fixture(scope="module")
def vf():
    return load_vehicle_file(ROOT / "configs/paper_quad.yaml")


@pytest.fixture(scope="module")
def scenario():
    """The paper's square for 10.4 s (the +30 % step included) with a 10 ms motor lag,
    noisy, delayed, jittered and dropped samples and Dryden turbulence in drag: every part
    of the plant and the sensors a draw changes, and every controller (even on the law's
    bandwidth) flies it."""
    base = load_scenario(ROOT / "configs/scenarios/paper_square_realistic.yaml")
    d = base.model_dump()
    d["duration_s"] = 10.4
    d["motor_time_constant_s"] = 0.01
    d["disturbances"]["drag"] = {"linear_n_s_m": [0.25, 0.25, 0.35]}
    d["disturbances"]["turbulence"] = {
        "intensity_m_s": [0.3, 0.3, 0.15],
        "length_scale_m": [20.0, 20.0, 5.0],
        "airspeed_m_s": 2.0,
    }
    d["sensors"] = {
        "position": {
            "rate_hz": 50.0,
            "latency_s": 0.002,
            "jitter_s": 0.002,
            "drop_fraction": 0.05,
            "position_sigma_m": 0.002,
            "velocity_sigma_m_s": 0.005,
            "velocity_markov_sigma_m_s": 0.005,
        },
        "attitude": {
            "rate_hz": 250.0,
            "latency_s": 0.001,
            "attitude_sigma_deg": 0.05,
            "rate_sigma_rad_s": 0.005,
            "rate_bias_sigma_rad_s": 0.002,
        },
    }
    return type(base).model_validate(d)


DRAWS = (
    Draw(0, 11),
    Draw(
        1,
        12,
        mass_scale=1.08,
        inertia_scale=0.9,
        thrust_coefficient_scale=1.04,
        drag_coefficient_scale=0.8,
        motor_time_constant_scale=1.3,
        sensor_latency_scale=3.0,  # starts a control step later than the others
        sensor_noise_scale=1.5,
        initial_offset_m=(0.03, -0.02, 0.01),
    ),
    Draw(2, 13, mass_scale=0.95, sensor_noise_scale=0.5, initial_offset_m=(0.0, 0.02, 0.0)),
)


def _single(vf, scenario, controller, draw):
    """The single flight of ``draw``: the perturbed plant, the nominal controller."""
    plant_file = vf.model_copy(update={"vehicle": draw.plant_vehicle(vf.vehicle, scenario)})
    ctrl = make_controller(controller, vf, scenario.controller_rate_hz)
    log = run_closed_loop(plant_file, draw.plant_scenario(scenario), ctrl, seed=draw.seed)
    return compute_metrics(log)


def test_member_equals_the_single_flight(vf, scenario):
    """Three controllers x three draws in one batch: every member's metrics equal those of
    run_closed_loop with the same draw to round-off: 1e-6 relative (a batched law differs
    from its float form in the last bit, and 2600 closed-loop steps with saturating
    allocations grew that to ~3e-8 for motor_sta when measured)."""
    names = [c for c in CONTROLLERS for _ in DRAWS]
    fleet = fly_fleet(names, [vf] * len(names), scenario, list(DRAWS) * len(CONTROLLERS))
    assert [r.controller for r in fleet] == names
    for r in fleet:
        single = _single(vf, scenario, r.controller, r.draw).to_json_dict()
        got = r.metrics.to_json_dict()
        assert got.keys() == single.keys()
        for key, want in single.items():
            if isinstance(want, bool) or want is None:
                assert got[key] == want, (r.controller, r.draw.index, key)
            else:
                assert got[key] == pytest.approx(want, rel=1e-6, abs=1e-12), (
                    r.controller,
                    r.draw.index,
                    key,
                )
        assert not r.failed
        assert 1e-4 < r.metrics.rmse_position_m < 0.05  # flew: mm, not metres
    # the draws matter: another draw, another flight
    rmse = [r.metrics.rmse_position_m for r in fleet[:3]]
    assert len(set(rmse)) == 3


def test_a_fleet_does_not_depend_on_its_size(vf, scenario):
    """Run i's row is the same in a fleet of 1 and in a fleet of 3 (the draws of the others
    and the batch size change nothing)."""
    short = scenario.model_copy(update={"duration_s": 2.4})
    three = fly_fleet("pid", [vf] * 3, short, list(DRAWS))
    one = fly_fleet("pid", [vf], short, [DRAWS[1]])
    values = [
        np.array(list(r.metrics.to_json_dict().values()), dtype=float) for r in (one[0], three[1])
    ]
    np.testing.assert_allclose(values[0], values[1], rtol=1e-12)
    assert values[0][0] != three[0].metrics.rmse_position_m


def test_spread_draws_follow_their_distributions():
    """2000 draws: uniform bounds and mean, truncated normal mean and sd (scipy's truncnorm),
    log-normal median, fixed; run i's draw independent of the fleet and the other keys."""
    from scipy.stats import truncnorm

    spread = Spread.model_validate(
        {
            "seed": 7,
            "mass_scale": {"distribution": "uniform", "low": 0.8, "high": 1.2},
            "inertia_scale": {
                "distribution": "normal",
                "mean": 1.0,
                "std": 0.2,
                "low": 0.9,
                "high": 1.5,
            },
            "sensor_noise_scale": {"distribution": "lognormal", "median": 2.0, "sigma": 0.5},
            "drag_coefficient_scale": {"distribution": "fixed", "value": 1.1},
            "initial_offset_m": {"distribution": "normal", "mean": 0.0, "std": 0.1},
        }
    )
    draws = spread.draws(2000)
    assert [d.seed for d in draws[:3]] == [7, 8, 9]
    mass = np.array([d.mass_scale for d in draws])
    assert mass.min() >= 0.8 and mass.max() <= 1.2
    assert mass.mean() == pytest.approx(1.0, abs=4 * 0.4 / math.sqrt(12 * 2000))
    inertia = np.array([d.inertia_scale for d in draws])
    tn = truncnorm((0.9 - 1.0) / 0.2, (1.5 - 1.0) / 0.2, loc=1.0, scale=0.2)
    assert inertia.min() >= 0.9 and inertia.max() <= 1.5
    assert inertia.mean() == pytest.approx(tn.mean(), abs=4 * tn.std() / math.sqrt(2000))
    assert inertia.std() == pytest.approx(tn.std(), rel=0.06)
    noise = np.array([d.sensor_noise_scale for d in draws])
    assert np.median(noise) == pytest.approx(2.0, rel=0.05)
    assert np.log(noise).std() == pytest.approx(0.5, rel=0.06)
    assert {d.drag_coefficient_scale for d in draws} == {1.1}
    offsets = np.array([d.initial_offset_m for d in draws])
    assert offsets.std(axis=0) == pytest.approx([0.1] * 3, rel=0.06)
    assert {d.thrust_coefficient_scale for d in draws} == {1.0}  # absent key: nominal
    # run 5 alone, and with a key fewer, draws the same mass
    assert spread.draw(5) == draws[5]
    fewer = spread.model_copy(update={"inertia_scale": None})
    assert fewer.draw(5).mass_scale == draws[5].mass_scale
