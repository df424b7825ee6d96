"""Sensor model: exact by default; rates, latency and noise statistics as configured."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from mcopter_offboard.config import load_scenario
from mcopter_offboard.config.scenario import SensorsConfig
from mcopter_sim import Plant, RigidBodyState, SensorModel
from mcopter_sim.sensors import BatchSensorModel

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


# -- the sensing family: coloured errors, bias, jitter, drops; batched = single ------------

#: The severe end of the sensing family (configs/scenarios/sensing_*.yaml) with every error.
SEVERE = {
    "position": {
        "rate_hz": 50.0,
        "latency_s": 0.02,
        "jitter_s": 0.004,
        "drop_fraction": 0.1,
        "position_sigma_m": 0.01,
        "position_markov_sigma_m": 0.015,
        "position_markov_tau_s": 2.0,
        "position_bias_sigma_m": 0.005,
        "velocity_sigma_m_s": 0.03,
        "velocity_markov_sigma_m_s": 0.04,
        "velocity_markov_tau_s": 0.5,
        "velocity_bias_sigma_m_s": 0.01,
    },
    "attitude": {
        "rate_hz": 100.0,
        "latency_s": 0.01,
        "jitter_s": 0.002,
        "drop_fraction": 0.05,
        "attitude_sigma_deg": 0.3,
        "attitude_markov_sigma_deg": 0.4,
        "attitude_bias_sigma_deg": 0.2,
        "rate_sigma_rad_s": 0.03,
        "rate_bias_sigma_rad_s": 0.02,
    },
}


def _truth_zero(n: int):
    """Signals of N vehicles at rest at the origin, level: measurements are the errors."""
    zero, q = np.zeros((n, 3)), np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    return lambda kind: (q, zero) if kind == "attitude" else (zero, zero)


def _collect(model: BatchSensorModel, seconds: float, dt: float, kind: str):
    """Poll every ``dt`` for ``seconds``: per member the lists (t_valid, delivered, a, b)."""
    truth = _truth_zero(model.n)
    out = [[] for _ in range(model.n)]
    for k in range(round(seconds / dt) + 1):
        t = k * dt
        for m in model.poll(t, truth):
            if m.kind != kind:
                continue
            for i in np.flatnonzero(m.members):
                out[i].append((m.t_s[i], t, m.a[i], m.b[i]))
    return out


def test_batch_member_equals_the_single_model(quad):
    """Member k of a batch (its own config and seed) delivers exactly what one SensorModel
    with that config and seed delivers, polled on the same plant."""
    mild = sensors(
        position={"rate_hz": 30.0, "latency_s": 0.005, "position_sigma_m": 0.002},
        attitude={"rate_hz": 250.0, "latency_s": 0.005, "rate_markov_sigma_rad_s": 0.01},
    )
    cfgs = [sensors(**SEVERE), mild, sensors(), sensors(**SEVERE)]
    seeds = [3, 4, 5, 6]
    batch = BatchSensorModel(cfgs, seeds, kinds=("position", "attitude"))
    singles = [
        SensorModel(c, s, kinds=("position", "attitude")) for c, s in zip(cfgs, seeds, strict=True)
    ]
    p = Plant(quad, initial=RigidBodyState.hover(quad, (0.5, -0.5, 1.0)))
    wh = quad.omega_hover_rad_s
    cmd = [0.99 * wh, 1.01 * wh, 0.99 * wh, 1.01 * wh]
    got_b = [[] for _ in cfgs]
    got_s = [[] for _ in cfgs]

    def truth(kind):
        s = p.state
        if kind == "position":
            return np.tile(s.p_enu, (4, 1)), np.tile(s.v_enu, (4, 1))
        return np.tile(s.q_enu_flu, (4, 1)), np.tile(s.w_flu, (4, 1))

    for step in range(1500):
        for m in batch.poll(p.t_s, truth):
            for i in np.flatnonzero(m.members):
                got_b[i].append((m.kind, m.t_s[i], m.delivered_s[i], *m.a[i], *m.b[i]))
        for i, single in enumerate(singles):
            for m in single.poll(p.t_s, p):
                a, b = (m.p_enu, m.v_enu) if m.kind == "position" else (m.q_enu_flu, m.w_flu)
                got_s[i].append((m.kind, m.t_s, m.delivered_s, *a, *b))
        if step < 1499:
            p.step(cmd)
    for i in range(4):
        assert len(got_b[i]) == len(got_s[i]) > 100
        for kind in ("position", "attitude"):
            rows_b = np.array([r[1:] for r in got_b[i] if r[0] == kind])
            rows_s = np.array([r[1:] for r in got_s[i] if r[0] == kind])
            np.testing.assert_allclose(rows_b, rows_s, rtol=0, atol=1e-15)
    # the members differ from each other (own seeds and configs)
    assert len(got_b[0]) != len(got_b[1])
    assert got_b[0][5][3] != got_b[3][5][3]


def test_white_markov_and_bias_statistics():
    """Measured sigma of each error component, the Gauss-Markov correlation time and the
    per-flight bias, over 300 members x 400 samples at 100 Hz (truth zero)."""
    n, rate, tau = 300, 100.0, 0.05
    cfg = sensors(
        position={
            "rate_hz": rate,
            "position_sigma_m": 0.01,
            "velocity_markov_sigma_m_s": 0.05,
            "velocity_markov_tau_s": tau,
        },
        attitude={"rate_hz": rate, "rate_bias_sigma_rad_s": 0.05, "attitude_sigma_deg": 0.5},
    )
    model = BatchSensorModel(cfg, range(100, 100 + n))
    pos = _collect(model, 4.0, 0.01, "position")
    model.reset()
    att = _collect(model, 4.0, 0.01, "attitude")
    p = np.array([[r[2] for r in rows] for rows in pos])  # (n, K, 3)
    v = np.array([[r[3] for r in rows] for rows in pos])
    w = np.array([[r[3] for r in rows] for rows in att])
    q = np.array([[r[2] for r in rows] for rows in att])
    assert p.shape == (n, 401, 3)
    # white position: sd 1 cm within 2 %, no correlation between successive samples
    np.testing.assert_allclose(p.std(), 0.01, rtol=0.02)
    r1 = np.corrcoef(p[:, :-1].ravel(), p[:, 1:].ravel())[0, 1]
    assert abs(r1) < 0.01
    # Gauss-Markov velocity: stationary sd 5 cm/s, correlation exp(-lag / tau)
    np.testing.assert_allclose(v.std(), 0.05, rtol=0.03)
    for lag in (1, 3, 5):
        r = np.corrcoef(v[:, :-lag].ravel(), v[:, lag:].ravel())[0, 1]
        tau_measured = -lag / rate / math.log(r)
        assert tau_measured == pytest.approx(tau, rel=0.06), (lag, tau_measured)
    # gyro bias: constant within a flight, N(0, 0.05^2) across flights
    np.testing.assert_array_equal(np.ptp(w, axis=1), 0.0)
    np.testing.assert_allclose(w[:, 0].std(), 0.05, rtol=0.1)
    assert abs(w[:, 0].mean()) < 4 * 0.05 / math.sqrt(n)
    # attitude: small rotation of sd 0.5 deg per axis (unit quaternions)
    np.testing.assert_allclose(np.linalg.norm(q, axis=2), 1.0, atol=1e-12)
    np.testing.assert_allclose((2 * q[..., 1:]).std(), math.radians(0.5), rtol=0.02)


def test_jitter_drops_and_latency():
    """Sample times k / rate + U(0, jitter), a drop fraction, delivery after the latency
    (polled every 0.1 ms): measured against the configuration."""
    n, rate, jitter, drop, latency, dt = 200, 50.0, 0.006, 0.2, 0.015, 1e-4
    cfg = sensors(
        position={"rate_hz": rate, "jitter_s": jitter, "drop_fraction": drop, "latency_s": latency}
    )
    model = BatchSensorModel(cfg, range(n), kinds=("position",))
    rows = _collect(model, 2.0, dt, "position")
    t_valid = np.concatenate([[r[0] for r in m] for m in rows])
    delivered = np.concatenate([[r[1] for r in m] for m in rows])
    k = np.floor(t_valid * rate + 1e-9)
    offset = t_valid - k / rate
    assert offset.min() >= -1e-9 and offset.max() <= jitter + dt + 1e-9
    assert offset.mean() == pytest.approx(jitter / 2 + dt / 2, abs=2e-4)
    assert offset.std() == pytest.approx(jitter / math.sqrt(12), rel=0.05)
    # delivered on the first poll at or after t_valid + latency
    late = delivered - t_valid - latency
    assert late.min() >= -1e-9 and late.max() < dt + 1e-9
    # samples due in [0, 2 - latency - jitter): 2 s x 50 Hz per member, a share `drop` lost
    scheduled = n * math.floor((2.0 - latency - jitter) * rate + 1)
    kept = int(np.sum(t_valid < (2.0 - latency - jitter)))
    lost = 1.0 - kept / scheduled
    assert lost == pytest.approx(drop, abs=4 * math.sqrt(drop * (1 - drop) / scheduled))
    # members differ: each its own jitter and drop stream
    assert len({len(m) for m in rows}) > 5


def test_sensing_schema_refuses_bad_timing():
    with pytest.raises(ValueError, match="jitter_s needs a rate_hz"):
        sensors(position={"jitter_s": 0.001})
    with pytest.raises(ValueError, match="below one period"):
        sensors(attitude={"rate_hz": 100.0, "jitter_s": 0.01})
    with pytest.raises(ValueError, match=r"less than or equal to 0\.9"):
        sensors(attitude={"drop_fraction": 0.95})
