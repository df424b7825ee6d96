"""Ground contact: resting, take-off, soft landing, crash by speed and by tilt."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from mcopter_offboard.config import ScenarioConfig
from mcopter_sim import Plant, RigidBodyState

ROOT = Path(__file__).resolve().parents[1]
G = 9.81


def state(p, v=(0, 0, 0), q=(1, 0, 0, 0), w=(0, 0, 0), omega=(0, 0, 0, 0)) -> RigidBodyState:
    return RigidBodyState(*(np.array(x, dtype=float) for x in (p, v, q, w, omega)))


def run(plant: Plant, seconds: float, cmd) -> list[float]:
    """Step, returning the altitude after every step."""
    z = []
    for _ in range(round(seconds / plant.dt_s)):
        plant.step(cmd)
        z.append(float(plant.state.p_enu[2]))
    return z


def test_rests_on_the_ground_below_hover_thrust(quad):
    p = Plant(quad)  # no scenario: at rest on the ground at the origin
    assert p.landed and not p.crashed
    run(p, 1.0, [0.95 * quad.omega_hover_rad_s] * 4)
    s = p.state
    assert p.landed
    np.testing.assert_array_equal(s.p_enu, [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(s.v_enu, 0.0)
    np.testing.assert_allclose(p.specific_force_flu(), [0, 0, G], atol=1e-12)


def test_takes_off_above_hover_thrust(quad):
    p = Plant(quad)
    k = 1.05
    run(p, 1.0, [k * quad.omega_hover_rad_s] * 4)
    assert not p.landed
    a = G * (k * k - 1)
    assert p.state.p_enu[2] == pytest.approx(0.5 * a, rel=1e-2)
    assert p.state.v_enu[2] == pytest.approx(a, rel=1e-2)


def test_soft_landing_comes_to_rest_level(quad):
    tilt = math.radians(10)
    q = (math.cos(tilt / 2), math.sin(tilt / 2), 0.0, 0.0)
    wh = quad.omega_hover_rad_s
    # 0.5 m up, 1 m/s down, 99 % hover thrust: touches down at about 1.05 m/s
    p = Plant(quad, initial=state((0.2, 0.1, 0.5), v=(0.0, 0.0, -1.0), q=q, omega=[wh] * 4))
    z = run(p, 1.0, [0.99 * wh] * 4)
    assert min(z) >= 0.0
    assert p.landed and not p.crashed
    s = p.state
    assert s.p_enu[2] == 0.0
    np.testing.assert_array_equal(s.v_enu, 0.0)
    np.testing.assert_array_equal(s.w_flu, 0.0)
    np.testing.assert_allclose(s.q_enu_flu, [1, 0, 0, 0], atol=1e-12)  # settled level


def test_hard_impact_is_a_crash_and_stays_down(quad):
    p = Plant(quad, initial=state((0, 0, 2.0)))  # motors off: v = sqrt(2 g 2) = 6.3 m/s
    z = run(p, 1.0, [0.0] * 4)
    assert min(z) >= 0.0
    assert p.landed and p.crashed
    run(p, 0.5, [quad.omega_max_rad_s] * 4)  # full throttle after a crash: stays down
    assert p.state.p_enu[2] == 0.0 and p.crashed


def test_touch_down_just_below_crash_speed_is_not_a_crash(quad):
    # free fall from h reaches v = sqrt(2 g h); h for 2.9 m/s (threshold 3 m/s)
    h = 2.9**2 / (2 * G)
    p = Plant(quad, initial=state((0, 0, h)))
    run(p, 1.0, [0.0] * 4)
    assert p.landed and not p.crashed
    h = 3.1**2 / (2 * G)
    p = Plant(quad, initial=state((0, 0, h)))
    run(p, 1.0, [0.0] * 4)
    assert p.crashed


def test_large_tilt_on_contact_is_a_crash(quad):
    tilt = math.radians(60)
    q = (math.cos(tilt / 2), 0.0, math.sin(tilt / 2), 0.0)
    p = Plant(quad, initial=state((0, 0, 0.02), v=(0, 0, -0.3), q=q))
    run(p, 0.3, [0.0] * 4)
    assert p.landed and p.crashed
    np.testing.assert_allclose(p.state.q_enu_flu, q, atol=1e-3)  # lies where it fell


def test_crash_limits_come_from_the_scenario(quad):
    sc = ScenarioConfig.model_validate(
        {
            "name": "t",
            "duration_s": 1.0,
            "trajectory": {"kind": "hover", "position_m": [0, 0, 1]},
            "initial": {"position_m": [0, 0, 2.0]},
            "ground": {"crash_speed_m_s": 10.0},
        }
    )
    p = Plant(quad, sc)
    run(p, 1.0, [0.0] * 4)
    assert p.landed and not p.crashed
    sc = sc.model_copy(update={"ground": sc.ground.model_copy(update={"enabled": False})})
    p = Plant(quad, sc)
    run(p, 1.0, [0.0] * 4)
    assert p.state.p_enu[2] == pytest.approx(2.0 - G / 2, abs=1e-9) and not p.landed
