"""The inter-sample predictor and the SO(3) command filter (control/predictor.py,
control/command_filter.py) on cases with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mcopter_offboard.control.command_filter import filter_attitude
from mcopter_offboard.control.ops import ARRAYS, FLOATS
from mcopter_offboard.control.predictor import hold_age, predict_attitude, predict_translation

DT = 0.004


def _run(l_v, samples_every, a, v0, noise=0.0, n=400, seed=0):
    """Constant acceleration a from v0; exact (p, v) samples every few steps, held between."""
    rng = np.random.default_rng(seed)
    pred, held, out = None, None, []
    for k in range(n):
        t = k * DT
        if k % samples_every == 0:
            vk = v0 + a * t + noise * rng.normal(size=3)
            held = (tuple(v0 * t + 0.5 * a * t * t), tuple(vk))
        pred = predict_translation(pred, held[0], held[1], tuple(a), DT, l_v, 2.0, FLOATS)
        out.append((t, pred, held))
    return out


def test_prediction_between_samples_is_exact_for_the_commanded_acceleration():
    a, v0 = np.array([0.5, -1.0, 0.2]), np.array([1.0, 0.0, -0.5])
    worst_pred = worst_hold = 0.0
    for t, pred, held in _run(20.0, 8, a, v0):
        p_true = v0 * t + 0.5 * a * t * t
        v_true = v0 + a * t
        worst_pred = max(worst_pred, np.abs(np.subtract(pred.p_hat, p_true)).max())
        worst_pred = max(worst_pred, np.abs(np.subtract(pred.v_hat, v_true)).max())
        worst_hold = max(worst_hold, np.abs(np.subtract(held[1], v_true)).max())
    assert worst_pred < 1e-12  # the trapezoid is exact for a constant acceleration
    assert worst_hold == pytest.approx(7 * DT * 1.0, rel=1e-9)  # 7 steps of |a_y| = 1


def test_off_returns_the_samples_and_noise_is_reduced_as_the_gain_says():
    a, v0 = np.zeros(3), np.zeros(3)
    for _, pred, held in _run(0.0, 8, a, v0, noise=0.02, n=50):
        assert pred.p_hat == held[0] and pred.v_hat == held[1]
    # a correction k = 1 - exp(-L T) per sample: the steady noise is sigma sqrt(k / (2 - k))
    L, every = 10.0, 8
    k = 1.0 - math.exp(-L * every * DT)
    out = _run(L, every, a, v0, noise=0.02, n=40000, seed=3)
    v = np.array([o[1].v_hat for o in out[2000::every]])
    assert v.std() == pytest.approx(0.02 * math.sqrt(k / (2.0 - k)), rel=0.08)


def test_hold_age_and_attitude_prediction_at_a_constant_rate():
    w = (0.0, 0.0, 0.8)  # rad/s about body z
    q0 = (1.0, 0.0, 0.0, 0.0)
    age = hold_age(None, q0, 0.0, DT, FLOATS)
    assert age == 0.0
    age = hold_age(q0, q0, age, DT, FLOATS)
    age = hold_age(q0, q0, age, DT, FLOATS)
    assert age == pytest.approx(2 * DT)
    assert hold_age(q0, (0.0, 1.0, 0.0, 0.0), age, DT, FLOATS) == 0.0
    q = predict_attitude(q0, w, age, FLOATS)
    half = 0.5 * 0.8 * 2 * DT
    assert q == pytest.approx((math.cos(half), 0.0, 0.0, math.sin(half)), abs=1e-15)
    assert predict_attitude(q0, (0.0, 0.0, 0.0), age, FLOATS) == pytest.approx(q0)


def test_command_filter_follows_a_step_as_the_linear_filter_and_continuously():
    wn, zeta, theta = 30.0, 1.0, 0.02  # a 20 mrad kick of R_d about x
    q_raw = (math.cos(theta / 2), math.sin(theta / 2), 0.0, 0.0)
    f = filter_attitude(None, (1.0, 0.0, 0.0, 0.0), DT, wn, zeta, FLOATS)
    angle, prev, worst_jump, worst_err = 0.0, 0.0, 0.0, 0.0
    # the same semi-implicit Euler on the scalar error, for the linear filter's response
    x, xd = 0.0, 0.0
    for _ in range(200):
        f = filter_attitude(f, q_raw, DT, wn, zeta, FLOATS)
        angle = 2.0 * math.atan2(f.q[1], f.q[0])
        xd += DT * (wn * wn * (theta - x) - 2.0 * zeta * wn * xd)
        x += DT * xd
        worst_err = max(worst_err, abs(angle - x))
        worst_jump = max(worst_jump, abs(angle - prev))
        prev = angle
    assert worst_err < 1e-6 * theta
    assert worst_jump < 0.15 * theta  # no step: at most 15 % of the kick per 4 ms
    assert angle == pytest.approx(theta, rel=1e-4)
    assert f.omega[0] == pytest.approx(0.0, abs=1e-4)


def test_command_filter_batched_equals_single():
    rng = np.random.default_rng(5)
    raw = np.c_[np.ones(3), 0.1 * rng.normal(size=(3, 3))]
    raw = raw / np.linalg.norm(raw, axis=1, keepdims=True)
    fb = filter_attitude(None, tuple(np.tile([1.0, 0, 0, 0], (3, 1)).T), DT, 30.0, 0.9, ARRAYS)
    fs = [filter_attitude(None, (1.0, 0.0, 0.0, 0.0), DT, 30.0, 0.9, FLOATS) for _ in range(3)]
    for _ in range(20):
        fb = filter_attitude(fb, tuple(raw.T), DT, 30.0, 0.9, ARRAYS)
        fs = [filter_attitude(f, tuple(raw[k]), DT, 30.0, 0.9, FLOATS) for k, f in enumerate(fs)]
    for k in range(3):
        assert np.allclose([c[k] for c in fb.q], fs[k].q, atol=1e-15)
        assert np.allclose([c[k] for c in fb.omega], fs[k].omega, atol=1e-13)


@pytest.mark.parametrize(
    "l_v, l_p, want_mm", [(20.0, 2.0, 56.7), (80.0, 8.0, 4.6), (38.2, 7.7, 7.6)]
)
def test_a_model_error_shifts_the_estimate_by_its_discrete_steady_state(l_v, l_p, want_mm):
    """After the +30 % mass step the nominal-mass prediction misses 0.3 g / 1.3 = 2.26 m/s^2
    of the vehicle's downward acceleration until the law's integral absorbs it. With samples
    every T the errors after a correction settle where E_v = q_v (E_v + a_e T) and
    E_p = q_p (E_p + T E_v + a_e T^2 / 2), q = exp(-L T): 56.7 mm of position at L_v, L_p =
    20, 2 rad/s (the sensing file before, 21-47 mm measured in flight), 4.6 mm at 80, 8, and
    7.6 mm at the file's 38.2, 7.7."""
    a_e, every = 0.3 * 9.81 / 1.3, 8
    t_s = every * DT
    pred = None
    for k in range(5000):
        t = k * DT
        if k % every == 0:  # the truth falls at a_e; the model predicts no acceleration
            held = ((0.0, 0.0, -0.5 * a_e * t * t), (0.0, 0.0, -a_e * t))
        pred = predict_translation(pred, held[0], held[1], (0.0,) * 3, DT, l_v, l_p, FLOATS)
    q_v, q_p = math.exp(-l_v * t_s), math.exp(-l_p * t_s)
    e_v = q_v * a_e * t_s / (1.0 - q_v)
    e_p = q_p * (t_s * e_v + 0.5 * a_e * t_s * t_s) / (1.0 - q_p)
    assert k % every == every - 1  # the last step is the one before a sample
    # the estimate is above the truth by the settled error, grown over the 7 held steps
    late = (every - 1) * DT
    v_true, p_true = -a_e * t, -0.5 * a_e * t * t
    assert pred.v_hat[2] - v_true == pytest.approx(e_v + a_e * late, rel=1e-6)
    assert pred.p_hat[2] - p_true == pytest.approx(e_p + late * e_v + 0.5 * a_e * late**2, rel=1e-6)
    assert 1000.0 * e_p == pytest.approx(want_mm, abs=0.1)
