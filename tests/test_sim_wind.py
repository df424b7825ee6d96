"""Wind, drag and Dryden turbulence: statistics, correlation, and their effect on the body."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from pydantic import ValidationError

from mcopter_offboard.config import ScenarioConfig
from mcopter_offboard.config.scenario import DragConfig, DrydenConfig, mil_f_8785c_low_altitude
from mcopter_sim import Plant, RigidBodyState
from mcopter_sim.wind import WindField

ROOT = Path(__file__).resolve().parents[1]


def series(field: WindField, n: int) -> np.ndarray:
    return np.array([field.next() for _ in range(n)])


def test_dryden_variance_and_correlation():
    """sigma = (0.6, 0.4, 0.3) m/s, T = L/V = 0.5 s each, sampled at 100 Hz for 2000 s."""
    cfg = DrydenConfig(
        intensity_m_s=(0.6, 0.4, 0.3), length_scale_m=(2.5, 2.5, 2.5), airspeed_m_s=5.0
    )
    field = WindField((0.0, 3.0, 0.0), cfg, 0.01, [7], scalar=True)
    w = series(field, 200_000)
    # mean wind towards +y (north): u along y, v along -x, w up
    turb = w - [0.0, 3.0, 0.0]
    sigma_u, sigma_v, sigma_w = turb[:, 1].std(), turb[:, 0].std(), turb[:, 2].std()
    # ~ 2000 s / (2 T) = 2000 independent samples: the sd of the sd is ~1.6 %; allow 8 %
    assert sigma_u == pytest.approx(0.6, rel=0.08)
    assert sigma_v == pytest.approx(0.4, rel=0.08)
    assert sigma_w == pytest.approx(0.3, rel=0.08)
    np.testing.assert_allclose(turb.mean(axis=0), 0.0, atol=0.05)

    def acf(x: np.ndarray, lag: int) -> float:
        x = x - x.mean()
        return float(x[:-lag] @ x[lag:] / (x @ x))

    lag = 50  # tau = T = 0.5 s
    # first order (u): exp(-tau / T) = 0.368
    assert acf(turb[:, 1], lag) == pytest.approx(math.exp(-1.0), abs=0.06)
    # second-order Dryden autocorrelation: (1 - tau / (2T)) exp(-tau / T) = 0.5 e^-1 = 0.184
    assert acf(turb[:, 2], lag) == pytest.approx(0.5 * math.exp(-1.0), abs=0.06)


def test_turbulence_is_seeded():
    cfg = DrydenConfig(intensity_m_s=(1, 1, 1), length_scale_m=(10, 10, 10))
    a = series(WindField((0, 0, 0), cfg, 0.001, [3], scalar=True), 3000)
    b = series(WindField((0, 0, 0), cfg, 0.001, [3], scalar=True), 3000)
    c = series(WindField((0, 0, 0), cfg, 0.001, [4], scalar=True), 3000)
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 0.1
    # advanced at 100 Hz, held over the 10 physics steps in between
    steps = np.flatnonzero(np.any(np.diff(a, axis=0) != 0, axis=1)) + 1
    np.testing.assert_array_equal(steps, np.arange(10, 3000, 10))
    batch = series(WindField((0, 0, 0), cfg, 0.001, [4, 3], scalar=False), 3000)
    np.testing.assert_array_equal(batch[:, :, 1], a)
    np.testing.assert_array_equal(batch[:, :, 0], c)


def test_mil_f_8785c_low_altitude_formulas():
    # at 1000 ft the formulas give L_u = L_v = L_w = 1000 ft and sigma_u = sigma_w
    (su, sv, sw), (lu, lv, lw) = mil_f_8785c_low_altitude(15.0, 304.8)
    assert sw == pytest.approx(1.5) and su == pytest.approx(1.5) and sv == su
    assert lu == pytest.approx(304.8) and lw == pytest.approx(304.8) and lv == lu
    # at 50 ft: base = 0.177 + 0.04115
    (su, _, sw), (lu, _, lw) = mil_f_8785c_low_altitude(10.0, 50 * 0.3048)
    base = 0.177 + 0.000823 * 50
    assert su == pytest.approx(1.0 / base**0.4) and sw == pytest.approx(1.0)
    assert lu == pytest.approx(50 / base**1.2 * 0.3048) and lw == pytest.approx(50 * 0.3048)


def test_constant_wind_acts_through_drag(quad):
    sc = ScenarioConfig.model_validate(
        {
            "name": "t",
            "duration_s": 1.0,
            "initial": {"position_m": [0, 0, 5.0]},
            "trajectory": {"kind": "hover", "position_m": [0, 0, 5]},
            "disturbances": {
                "wind_enu_m_s": [2.0, -1.0, 0.0],
                "drag": {"linear_n_s_m": [0.25, 0.3, 0.35], "quadratic_n_s2_m2": [0.1, 0.1, 0.15]},
            },
        }
    )
    wh = quad.omega_hover_rad_s
    p = Plant(quad, sc, initial=RigidBodyState.hover(quad, (0, 0, 5.0), yaw_rad=math.pi / 2))
    p.step([wh] * 4)
    # yaw 90 deg: body x = north, body y = west. Airspeed u = R^T (v - wind) = (1, 2, 0).
    u = np.array([1.0, 2.0, 0.0])
    speed = float(np.linalg.norm(u))
    f_body = -(np.array([0.25, 0.3, 0.35]) + np.array([0.1, 0.1, 0.15]) * speed) * u
    f_world = np.array([-f_body[1], f_body[0], f_body[2]])
    np.testing.assert_allclose(p.acceleration_enu(), f_world / quad.mass_kg, rtol=2e-3, atol=1e-12)
    # the vehicle drifts downwind: its airspeed decays (time constant m / k_lin ~ 16-20 s)
    p.advance(30.0, [wh] * 4)
    v = p.state.v_enu
    assert v[0] > 1.0 and v[1] < -0.5
    assert np.linalg.norm(v - [2.0, -1.0, 0.0]) < 0.3 * math.sqrt(5.0)


def test_rotational_drag_decays_the_body_rates(quad):
    """``drag.angular_n_m_s_rad`` (0.02, 0.03, 0.08) N m s/rad on a vehicle spun at
    (0, 0, 1) rad/s with the rotors at hover (no net torque): the yaw rate decays as
    exp(-k t / J_zz); roll and pitch stay zero."""
    k = (0.02, 0.03, 0.08)
    sc = ScenarioConfig.model_validate(
        {
            "name": "t",
            "duration_s": 2.0,
            "initial": {"position_m": [0, 0, 5.0]},
            "trajectory": {"kind": "hover", "position_m": [0, 0, 5]},
            "disturbances": {"drag": {"angular_n_m_s_rad": list(k)}},
        }
    )
    start = dataclasses.replace(
        RigidBodyState.hover(quad, (0, 0, 5.0)), w_flu=np.array([0.0, 0.0, 1.0])
    )
    p = Plant(quad, sc, initial=start)
    wh = quad.omega_hover_rad_s
    p.advance(1.0, [wh] * 4)
    j_zz = quad.inertia[2, 2]
    assert p.state.w_flu[2] == pytest.approx(math.exp(-k[2] * 1.0 / j_zz), rel=1e-4)
    np.testing.assert_allclose(p.state.w_flu[:2], 0.0, atol=1e-12)
    undamped = Plant(quad, None, initial=start)
    undamped.advance(1.0, [wh] * 4)
    assert undamped.state.w_flu[2] == pytest.approx(1.0, rel=1e-9)
    for bad in ([0.0, -0.1, 0.0], [0.0, 0.0, 101.0]):
        with pytest.raises(ValidationError, match="angular_n_m_s_rad"):
            DragConfig.model_validate({"angular_n_m_s_rad": bad})
