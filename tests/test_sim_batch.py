"""Batched plant equals N single runs; a fixed seed gives a fixed flight."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mcopter_offboard.config import VehicleConfig, load_scenario
from mcopter_offboard.config.scenario import ParameterEvent
from mcopter_sim import BatchPlant, Plant, RigidBodyState

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def windy():
    """figure_eight_wind (drag, 2 m/s wind, Dryden) plus 30 ms motor lag."""
    sc = load_scenario(ROOT / "configs/scenarios/figure_eight_wind.yaml")
    return sc.model_copy(update={"motor_time_constant_s": 0.03})


def commands(quad: VehicleConfig, n_vehicles: int, n_steps: int, seed: int) -> np.ndarray:
    """(steps, N, 4) rotor commands around hover, a few saturating."""
    rng = np.random.default_rng(seed)
    wh = quad.omega_hover_rad_s
    return (
        wh
        + rng.normal(0.0, 40.0, (n_steps, n_vehicles, 4))
        + rng.choice([0, 400], (n_steps, n_vehicles, 4), p=[0.95, 0.05])
    )


def test_batched_equals_n_single_runs(quad, windy):
    n, steps = 5, 400
    starts = [
        RigidBodyState.hover(quad, (0.1 * i, -0.2 * i, 1.0 + 0.3 * i), yaw_rad=0.4 * i)
        for i in range(n)
    ]
    seeds = [11, 3, 3, 8, 100]
    cmd = commands(quad, n, steps, seed=1)
    batch = BatchPlant(quad, windy, n=n, seeds=seeds, initial=starts)
    singles = [Plant(quad, windy, seed=s, initial=x) for s, x in zip(seeds, starts, strict=True)]
    for k in range(steps):
        batch.step(cmd[k])
        for i, p in enumerate(singles):
            p.step(cmd[k, i])
    b = batch.state
    for i, p in enumerate(singles):
        s = p.state
        np.testing.assert_allclose(b.p_enu[i], s.p_enu, rtol=0, atol=1e-12)
        np.testing.assert_allclose(b.v_enu[i], s.v_enu, rtol=0, atol=1e-12)
        np.testing.assert_allclose(b.q_enu_flu[i], s.q_enu_flu, rtol=0, atol=1e-12)
        np.testing.assert_allclose(b.w_flu[i], s.w_flu, rtol=0, atol=1e-12)
        np.testing.assert_allclose(b.omega_rad_s[i], s.omega_rad_s, rtol=0, atol=1e-9)
    # the flights really differ from one another (seeds, starts, commands)
    assert np.ptp(b.p_enu[:, 2]) > 0.5
    assert not np.allclose(b.w_flu[1], b.w_flu[2])


def test_batch_of_different_vehicles_equals_single_runs(quad):
    sc = load_scenario(ROOT / "configs/scenarios/paper_square.yaml")
    sc = sc.model_copy(
        update={"events": (ParameterEvent(t_s=0.5, mass_scale=1.3, inertia_scale=1.3),)}
    )
    heavy = quad.model_copy(update={"mass_kg": 5.5})
    vehicles = [quad, heavy, quad]
    batch = BatchPlant(vehicles, sc)
    singles = [Plant(v, sc) for v in vehicles]
    wh = quad.omega_hover_rad_s
    cmd = np.array([wh + 5, wh - 3, wh + 5, wh - 3])
    batch.advance(1.0, cmd)  # through the parameter event at 0.5 s
    for i, p in enumerate(singles):
        p.advance(1.0, cmd)
        np.testing.assert_allclose(batch.state.p_enu[i], p.state.p_enu, rtol=0, atol=1e-10)
        np.testing.assert_allclose(batch.state.q_enu_flu[i], p.state.q_enu_flu, rtol=0, atol=1e-12)
    assert batch.state.p_enu[1, 2] < batch.state.p_enu[0, 2] - 0.2  # heavier one sank


def test_batch_ground_contact_per_vehicle(quad):
    starts = [
        RigidBodyState.at_rest(quad, (0, 0, 0)),
        RigidBodyState.hover(quad, (0, 0, 2.0)),
        RigidBodyState.hover(quad, (0, 0, 0.3)),
    ]
    batch = BatchPlant(quad, n=3, initial=starts)
    wh = quad.omega_hover_rad_s
    cmd = np.array([[0.9 * wh] * 4, [0.0] * 4, [0.95 * wh] * 4])
    batch.advance(1.0, cmd)
    np.testing.assert_array_equal(batch.landed, [True, True, True])
    np.testing.assert_array_equal(batch.crashed, [False, True, False])
    assert np.all(batch.state.p_enu[:, 2] == 0.0)
    singles = [Plant(quad, initial=s) for s in starts]
    for i, p in enumerate(singles):
        p.advance(1.0, cmd[i])
        assert p.crashed == batch.crashed[i]


def test_fixed_seed_gives_identical_flights_other_seed_differs(quad, windy):
    wh = quad.omega_hover_rad_s

    def fly(seed: int) -> np.ndarray:
        p = Plant(quad, windy, seed=seed)
        p.advance(2.0, [wh] * 4)
        return np.concatenate([p.state.p_enu, p.state.q_enu_flu, p.wind_enu])

    a, b, c = fly(5), fly(5), fly(6)
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 1e-3
