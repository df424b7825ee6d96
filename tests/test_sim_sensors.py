"""Sensor model: exact by default; rates, latency and noise statistics as configured."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from mcopter_offboard.config import load_scenario
from mcopter_offboard.config.scenario import SensorsConfig
from mcopter_sim import Plant, RigidBodyState, SensorModel

ROOT = Path(__file__).resolve().parents[1]


def sensors(**kinds) -> SensorsConfig:
    return SensorsConfig.model_validate(kinds)


def fly(quad, model: SensorModel, seconds: float, cmd=None):
    """Hover-ish flight with a slow yaw; poll every physics step. (poll time, sample) list."""
    p = Plant(quad, initial=RigidBodyState.hover(quad, (0.5, -0.5, 1.0)))
    wh = quad.omega_hover_rad_s
    cmd = cmd or [0.99 * wh, 1.01 * wh, 0.99 * wh, 1.01 * wh]
    out = [(p.t_s, m, p.state) for m in model.poll(p.t_s, p)]
    truth = {0: p.state}
    for _ in range(round(seconds / p.dt_s)):
        p.step(cmd)
        truth[p.step_index] = p.state
        out += [(p.t_s, m, truth[round(m.t_s / p.dt_s)]) for m in model.poll(p.t_s, p)]
    return p, out


def test_default_is_exact_and_instantaneous(quad):
    p, out = fly(quad, SensorModel(), 0.05)
    assert len(out) == 3 * 51  # every kind at every poll
    for t_poll, m, truth in out:
        assert m.t_s == t_poll == m.delivered_s
        if m.kind == "position":
            np.testing.assert_array_equal(m.p_enu, truth.p_enu)
            np.testing.assert_array_equal(m.v_enu, truth.v_enu)
        elif m.kind == "attitude":
            np.testing.assert_array_equal(m.q_enu_flu, truth.q_enu_flu)
            np.testing.assert_array_equal(m.w_flu, truth.w_flu)
        else:
            np.testing.assert_array_equal(m.gyro_flu, truth.w_flu)
    imu = [m for _, m, _ in out if m.kind == "imu"][-1]
    np.testing.assert_array_equal(imu.accel_flu, p.specific_force_flu())


def test_rates_and_latency(quad):
    cfg = sensors(
        position={"rate_hz": 30.0, "latency_s": 0.005},
        attitude={"rate_hz": 100.0, "latency_s": 0.005},
        imu={"rate_hz": 250.0},
    )
    _, out = fly(quad, SensorModel(cfg), 3.0)
    dt = 1e-3
    for kind, rate, latency in (("position", 30, 0.005), ("attitude", 100, 0.005), ("imu", 250, 0)):
        got = [(t, m) for t, m, _ in out if m.kind == kind]
        times = np.array([m.t_s for _, m in got])
        # one sample per 1/rate, on the physics grid at or after the due time
        assert len(times) == pytest.approx(3.0 * rate + 1, abs=1)
        gaps = np.diff(times)
        assert gaps.min() >= 1 / rate - dt - 1e-9 and gaps.max() <= 1 / rate + dt + 1e-9
        assert abs((len(times) - 1) / (times[-1] - times[0]) - rate) < 0.01 * rate
        delay = np.array([t - m.t_s for t, m in got])
        assert delay.min() >= latency - 1e-9 and delay.max() < latency + dt - 1e-9


def _rotvec_error(q_meas: np.ndarray, q_true: np.ndarray) -> np.ndarray:
    """Body-frame rotation vector of q_true^-1 q_meas, rad."""
    w1, x1, y1, z1 = q_true
    w2, x2, y2, z2 = q_meas
    e = np.array(
        [
            w1 * w2 + x1 * x2 + y1 * y2 + z1 * z2,
            w1 * x2 - x1 * w2 - y1 * z2 + z1 * y2,
            w1 * y2 + x1 * z2 - y1 * w2 - z1 * x2,
            w1 * z2 - x1 * y2 + y1 * x2 - z1 * w2,
        ]
    )
    e *= np.sign(e[0])
    return 2.0 * e[1:]  # small angles


def test_noise_statistics(quad):
    sigma_p, sigma_v, sigma_att, sigma_w = 0.005, 0.02, 0.2, 0.01
    cfg = sensors(
        position={"position_sigma_m": sigma_p, "velocity_sigma_m_s": sigma_v},
        attitude={"attitude_sigma_deg": sigma_att, "rate_sigma_rad_s": sigma_w},
        imu={"accel_sigma_m_s2": 0.1, "gyro_sigma_rad_s": 0.003},
    )
    _, out = fly(quad, SensorModel(cfg, seed=4), 2.0)
    pos = [(m, s) for _, m, s in out if m.kind == "position"]
    att = [(m, s) for _, m, s in out if m.kind == "attitude"]
    imu = [(m, s) for _, m, s in out if m.kind == "imu"]
    n = len(pos)
    assert n == 2001
    dp = np.array([m.p_enu - s.p_enu for m, s in pos])
    dv = np.array([m.v_enu - s.v_enu for m, s in pos])
    dq = np.array([_rotvec_error(m.q_enu_flu, s.q_enu_flu) for m, s in att])
    dw = np.array([m.w_flu - s.w_flu for m, s in att])
    dg = np.array([m.gyro_flu - s.w_flu for m, s in imu])
    # sample sd within 6 % (the sd of the sd is sigma / sqrt(2 n) = 1.6 %),
    # means within 4 sigma / sqrt(n)
    cases = (
        (dp, sigma_p),
        (dv, sigma_v),
        (dq, math.radians(sigma_att)),
        (dw, sigma_w),
        (dg, 0.003),
    )
    for err, sigma in cases:
        np.testing.assert_allclose(err.std(axis=0), sigma, rtol=0.06)
        assert np.all(np.abs(err.mean(axis=0)) < 4 * sigma / math.sqrt(n))
    # noise is white: no correlation between successive samples
    r = np.corrcoef(dp[:-1, 0], dp[1:, 0])[0, 1]
    assert abs(r) < 4 / math.sqrt(n)
    # unit quaternions
    norms = np.linalg.norm([m.q_enu_flu for m, _ in att], axis=1)
    np.testing.assert_allclose(norms, 1.0, atol=1e-12)


def test_noise_is_deterministic_per_seed_and_reset(quad):
    cfg = load_scenario(ROOT / "configs/scenarios/paper_square_realistic.yaml").sensors
    _, a = fly(quad, SensorModel(cfg, seed=9), 0.3)
    _, b = fly(quad, SensorModel(cfg, seed=9), 0.3)
    _, c = fly(quad, SensorModel(cfg, seed=10), 0.3)
    pa = np.array([m.p_enu for _, m, _ in a if m.kind == "position"])
    pb = np.array([m.p_enu for _, m, _ in b if m.kind == "position"])
    pc = np.array([m.p_enu for _, m, _ in c if m.kind == "position"])
    np.testing.assert_array_equal(pa, pb)
    assert np.abs(pa - pc).max() > 1e-4
    model = SensorModel(cfg, seed=9)
    _, first = fly(quad, model, 0.3)
    model.reset()
    _, again = fly(quad, model, 0.3)
    np.testing.assert_array_equal(
        [m.p_enu for _, m, _ in first if m.kind == "position"],
        [m.p_enu for _, m, _ in again if m.kind == "position"],
    )
