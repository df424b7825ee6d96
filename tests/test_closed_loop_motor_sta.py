"""The paper's law closing the loop on the plant: the targets of issue 5.

Paper scenario (ideal motors, exact state) and its realistic twin through the harness;
hover recoveries and constant wind through the simulator's small simulate loop (the harness
starts every flight level, these need other initial states).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from mcopter_offboard.config import load_scenario, load_vehicle_file
from mcopter_offboard.config.scenario import DisturbanceConfig, DragConfig
from mcopter_offboard.control.interface import Reference, VehicleState
from mcopter_offboard.control.motor_sta import MotorSTAController
from mcopter_offboard.harness import run_closed_loop
from mcopter_offboard.metrics import compute_metrics
from mcopter_sim.plant import Plant
from mcopter_sim.simulate import simulate
from mcopter_sim.state import RigidBodyState

ROOT = Path(__file__).resolve().parents[1]
VF = load_vehicle_file(ROOT / "configs" / "paper_quad.yaml")
VEHICLE = VF.vehicle
SCENARIOS = ROOT / "configs" / "scenarios"


def _law() -> MotorSTAController:
    return MotorSTAController.from_config(VEHICLE, VF.controller)


def _finite_setpoints(log) -> bool:
    act = log.active
    cols = (log.cmd_rotor_speeds_rad_s, log.cmd_torque_flu_nm, log.cmd_q_enu_flu_d)
    return all(np.all(np.isfinite(c[act])) for c in cols) and bool(
        np.all(np.isfinite(log.cmd_thrust_n[act]))
    )


@pytest.mark.parametrize(
    ("scenario", "rmse_m", "max_after_m", "recovery_s"),
    [("paper_square", 0.005, 0.015, 0.5), ("paper_square_realistic", 0.01, 0.03, 1.0)],
)
def test_paper_square_meets_the_targets(scenario, rmse_m, max_after_m, recovery_s):
    log = run_closed_loop(VF, SCENARIOS / f"{scenario}.yaml", _law(), seed=0)
    m = compute_metrics(log)
    assert not m.crashed
    assert _finite_setpoints(log)
    assert m.rmse_position_m <= rmse_m, m
    assert m.max_error_after_perturbation_m <= max_after_m, m
    assert m.recovery_time_s <= recovery_s, m
    assert m.saturation_fraction <= 0.01, m


@pytest.fixture(scope="module")
def realistic_law_metrics():
    log = run_closed_loop(VF, SCENARIOS / "paper_square_realistic.yaml", _law(), seed=0)
    return compute_metrics(log)


@pytest.mark.parametrize("baseline", ["se3", "pid", "se3_realistic", "pid_realistic"])
def test_realistic_twin_beats_every_baseline_after_the_mass_step(realistic_law_metrics, baseline):
    """Issue 5: on paper_square_realistic the law is better than every baseline on the largest
    error after t = 10 s and on the recovery time (never recovered counts as infinite)."""
    from mcopter_offboard.control.registry import make_controller

    scenario = SCENARIOS / "paper_square_realistic.yaml"
    other = compute_metrics(run_closed_loop(VF, scenario, make_controller(baseline, VF), seed=0))
    law = realistic_law_metrics

    def recovery(m) -> float:
        return math.inf if m.recovery_time_s is None else m.recovery_time_s

    assert law.max_error_after_perturbation_m < other.max_error_after_perturbation_m, other
    assert recovery(law) < recovery(other), other


def _tilted(axis, angle_deg: float) -> np.ndarray:
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    h = math.radians(angle_deg) / 2.0
    return np.concatenate([[math.cos(h)], math.sin(h) * axis])


def _fly(start: RigidBodyState, target, duration_s: float, scenario=None):
    """The law holding ``target`` from ``start`` with exact state, 250 Hz."""
    ctrl = _law()
    ref = Reference(np.asarray(target, float), np.zeros(3), np.zeros(3), np.zeros(3), 0.0)
    plant = Plant(VEHICLE, scenario, initial=start)

    def policy(t_s, s, _inbox):
        st = VehicleState(t_s, s.p_enu, s.v_enu, s.q_enu_flu, s.w_flu)
        return ctrl.update(st, ref).rotor_speeds_rad_s

    log = simulate(plant, policy, duration_s, control_rate_hz=250.0)
    return log, np.linalg.norm(log.p_enu - np.asarray(target), axis=1)


def _tilt_deg(q: np.ndarray) -> np.ndarray:
    """Angle between body z and world z, (K,) [deg]."""
    _w, x, y, _z = q.T
    return np.degrees(np.arccos(np.clip(1.0 - 2.0 * (x * x + y * y), -1.0, 1.0)))


@pytest.mark.parametrize("axis", [(1.0, 0.0, 0.0), (1.0, -1.0, 0.0)])
def test_hover_recovers_from_a_30_degree_tilt(axis):
    start = RigidBodyState(
        p_enu=np.array([0.0, 0.0, 2.0]),
        v_enu=np.zeros(3),
        q_enu_flu=_tilted(axis, 30.0),
        w_flu=np.zeros(3),
        omega_rad_s=np.full(4, VEHICLE.omega_hover_rad_s),
    )
    log, err = _fly(start, (0.0, 0.0, 2.0), 5.0)
    t = log.t_s
    assert not log.crashed.any()
    assert np.abs(log.p_enu[:, 2] - 2.0).max() < 0.02  # no height lost while levelling
    assert err.max() < 0.25  # the tilted start pushes it sideways by some 20 cm
    assert err[t >= 3.0].max() < 0.005
    assert _tilt_deg(log.q_enu_flu)[t >= 4.0].max() < 1.0


def test_hover_recovers_from_a_1_m_offset():
    start = RigidBodyState.hover(VEHICLE, (1.0, 0.0, 2.0))
    log, err = _fly(start, (0.0, 0.0, 2.0), 5.0)
    t = log.t_s
    assert not log.crashed.any()
    assert err[t >= 4.0].max() < 0.005
    assert err.max() <= 1.0 + 1e-9  # no overshoot beyond the start
    tilt = _tilt_deg(log.q_enu_flu)
    assert tilt.max() <= VF.controller.motor_sta.max_tilt_deg + 2.0


def test_no_steady_offset_under_constant_wind():
    base = load_scenario(SCENARIOS / "hover.yaml")
    windy = base.model_copy(
        update={
            "disturbances": DisturbanceConfig(
                wind_enu_m_s=(2.0, -1.0, 0.0),
                drag=DragConfig(linear_n_s_m=(0.5, 0.5, 0.8), quadratic_n_s2_m2=(0.2, 0.2, 0.3)),
            ),
            "duration_s": 8.0,
        }
    )
    log = run_closed_loop(VF, windy, _law())
    err = log.true_p_enu - log.ref_p_enu
    late = log.t_s >= 5.0
    assert np.abs(err[late].mean(axis=0)).max() < 2e-4  # no bias: the integrals absorbed it
    assert np.linalg.norm(err[late], axis=1).max() < 1e-3
    assert np.linalg.norm(err, axis=1).max() > 2e-3  # the wind did push: not a vacuous test
