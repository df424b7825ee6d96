"""Closed-loop harness and metrics: recording, sensors, hold, determinism, metric values."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from mcopter_offboard.config import load_scenario, load_vehicle_file
from mcopter_offboard.harness import COLUMNS, run_closed_loop
from mcopter_offboard.metrics import (
    compute_metrics,
    recovery_time_s,
    total_variation,
    wrap_angle,
    yaw_from_quaternion,
)

VF = load_vehicle_file("configs/paper_quad.yaml")
HOVER = load_scenario("configs/scenarios/hover.yaml").model_copy(update={"duration_s": 2.0})
REALISTIC = load_scenario("configs/scenarios/paper_square_realistic.yaml")


@pytest.fixture(scope="module")
def hover_log():
    return run_closed_loop(VF, HOVER, "se3")


@pytest.fixture(scope="module")
def noisy_log():
    """The realistic twin's sensors and motors, on a 1.5 s hover."""
    sc = HOVER.model_copy(
        update={"sensors": REALISTIC.sensors, "motor_time_constant_s": 0.03, "duration_s": 1.5}
    )
    return run_closed_loop(VF, sc, "se3_realistic", seed=7), sc


def test_log_shapes_and_meta(hover_log):
    log = hover_log
    n = round(HOVER.duration_s * HOVER.controller_rate_hz)
    assert log.n_samples == n == 500
    np.testing.assert_allclose(log.t_s, np.arange(n) / 250.0, atol=1e-12)
    cols = log.columns()
    for name, (shape, _, _) in COLUMNS.items():
        want = {"()": (n,), "(3,)": (n, 3), "(4,)": (n, 4), "(n,)": (n, 4)}[shape]
        assert cols[name].shape == want, name
        assert not cols[name].flags.writeable
    assert log.meta()["controller"] == "se3" and log.meta()["scenario"] == "hover"
    assert not log.crashed and not log.landed


def test_exact_hover_stays_put(hover_log):
    log = hover_log
    assert log.active.all()  # exact, instantaneous sensors: a state at t = 0
    np.testing.assert_array_equal(log.meas_p_enu, log.true_p_enu)
    np.testing.assert_allclose(log.true_p_enu, [[0.0, 0.0, 1.0]] * log.n_samples, atol=1e-9)
    np.testing.assert_allclose(log.cmd_rotor_speeds_rad_s, VF.vehicle.omega_hover_rad_s, rtol=1e-9)
    np.testing.assert_allclose(log.cmd_thrust_n, VF.vehicle.mass_kg * 9.81, rtol=1e-9)
    assert "diag_e_p" in log.columns()
    np.testing.assert_allclose(log.diagnostics["e_p"], log.true_p_enu - log.ref_p_enu, atol=1e-12)


def test_sensors_latency_rates_and_noise(noisy_log):
    log, _ = noisy_log
    active = log.active
    assert not active[0]  # 5 ms latency: nothing delivered at t = 0 ...
    first = int(np.argmax(active))
    assert log.t_s[first] == pytest.approx(0.008)  # ... first poll after 5 ms: t = 8 ms
    age_p = log.meas_age_position_s[active]
    age_a = log.meas_age_attitude_s[active]
    assert age_p.min() >= 0.005 - 1e-9 and age_p.max() <= 0.005 + 1 / 30 + 0.004 + 1e-9
    assert age_a.min() >= 0.005 - 1e-9 and age_a.max() <= 0.005 + 1 / 100 + 0.004 + 1e-9
    # the measured position is the true one at the sample time plus 5 mm noise
    idx = np.flatnonzero(active)
    lag = np.round((log.t_s[idx] - log.meas_age_position_s[idx]) * 250.0)
    on_grid = np.abs(lag - (log.t_s[idx] - log.meas_age_position_s[idx]) * 250.0) < 1e-6
    noise = log.meas_p_enu[idx[on_grid]] - log.true_p_enu[lag[on_grid].astype(int)]
    assert 0.003 < noise.std() < 0.007
    # zero-order hold: the commanded speeds before the first state are the hover speeds
    np.testing.assert_allclose(log.cmd_rotor_speeds_rad_s[:first], VF.vehicle.omega_hover_rad_s)
    assert compute_metrics(log).max_rotor_speed_rad_s < VF.vehicle.omega_max_rad_s


def test_determinism_per_seed(noisy_log):
    log, sc = noisy_log
    again = run_closed_loop(VF, sc, "se3_realistic", seed=7)
    np.testing.assert_array_equal(again.true_p_enu, log.true_p_enu)
    other = run_closed_loop(VF, sc, "se3_realistic", seed=8)
    assert np.abs(other.meas_p_enu[10:] - log.meas_p_enu[10:]).max() > 1e-3


def test_unknown_controller_is_a_clear_error():
    with pytest.raises(KeyError, match=r"known: .*se3"):
        run_closed_loop(VF, HOVER, "nope")


def _fake_log(t, err, saturated=None, omega=None, yaw=None):
    n = len(t)
    p_ref = np.zeros((n, 3))
    p_true = np.column_stack([err, np.zeros(n), np.zeros(n)])
    yaw = np.zeros(n) if yaw is None else yaw
    q = np.column_stack([np.cos(yaw / 2), np.zeros(n), np.zeros(n), np.sin(yaw / 2)])
    return SimpleNamespace(
        t_s=np.asarray(t, float),
        true_p_enu=p_true,
        ref_p_enu=p_ref,
        true_q_enu_flu=q,
        ref_yaw_rad=np.zeros(n),
        cmd_rotor_speeds_rad_s=np.full((n, 4), 600.0) if omega is None else omega,
        saturated=np.zeros(n, bool) if saturated is None else saturated,
        crashed=False,
    )


def test_recovery_time_cases():
    t = np.arange(0.0, 20.0, 0.5)
    assert recovery_time_s(t, np.zeros_like(t), 10.0, 0.01) == 0.0
    err = np.where((t >= 10.0) & (t < 11.5), 0.05, 0.001)  # out of band at 10, 10.5, 11
    assert recovery_time_s(t, err, 10.0, 0.01) == pytest.approx(1.5)
    err_end = np.where(t >= 19.5, 0.02, 0.0)
    assert recovery_time_s(t, err_end, 10.0, 0.01) == math.inf
    assert math.isnan(recovery_time_s(t, err, 30.0, 0.01))


def test_metrics_values_on_a_synthetic_log():
    t = np.arange(0.0, 20.0, 0.01)
    err = np.where(t < 2.0, 1.0, 0.003)  # the start transient is outside the RMSE window
    err = np.where((t >= 10.0) & (t < 10.25), 0.02, err)
    sat = np.zeros(t.size, bool)
    sat[:20] = True
    omega = np.full((t.size, 4), 600.0)
    omega[100, 2] = 850.0
    yaw = np.full(t.size, 0.1)
    m = compute_metrics(_fake_log(t, err, sat, omega, yaw))
    in_window = err[t >= 2.0]
    assert m.rmse_position_m == pytest.approx(np.sqrt(np.mean(in_window**2)))
    assert m.max_error_after_perturbation_m == pytest.approx(0.02)
    assert m.recovery_time_s == pytest.approx(0.25)
    assert m.recovered
    assert m.rmse_yaw_rad == pytest.approx(0.1)
    assert m.mean_offset_m == pytest.approx(np.mean(in_window))  # error along +x only
    assert m.max_rotor_speed_rad_s == 850.0
    assert m.saturation_fraction == pytest.approx(20 / t.size)
    assert m.control_total_variation == pytest.approx(2 * 250.0)
    never = compute_metrics(_fake_log(t, np.full(t.size, 0.02)))
    assert never.to_json_dict()["recovery_time_s"] is None
    assert never.to_json_dict()["recovered"] is False


def test_metric_helpers():
    assert total_variation(np.array([[0.0, 1.0], [2.0, 0.0], [1.0, 0.0]])) == 4.0
    assert wrap_angle(np.array([3 * np.pi / 2]))[0] == pytest.approx(-np.pi / 2)
    q = np.array([np.cos(1.2), 0.0, 0.0, np.sin(1.2)])
    assert yaw_from_quaternion(q) == pytest.approx(2.4)
