"""The law's sensing switches (controller.motor_sta.sensing, moment_point): each changes what
it says, and the sensing design flies a family scenario where the paper's gains diverge."""

from __future__ import annotations

import math
from functools import partial
from pathlib import Path

import numpy as np
import pytest

from mcopter_offboard.config import load_scenario, load_vehicle_file
from mcopter_offboard.config.gains import MotorSTAGains
from mcopter_offboard.control.interface import Reference, VehicleState
from mcopter_offboard.control.motor_form import error_motor
from mcopter_offboard.control.motor_sta import MotorSTAController
from mcopter_offboard.control.ops import FLOATS
from mcopter_offboard.control.predictor import predict_attitude
from mcopter_offboard.control.sta import super_twisting
from mcopter_offboard.control.sta_discrete import discrete_super_twisting
from mcopter_offboard.fleet import fly_fleet, load_spread

implicit_super_twisting = partial(discrete_super_twisting, kind="implicit")

ROOT = Path(__file__).resolve().parents[1]
VF = load_vehicle_file(ROOT / "configs" / "paper_quad.yaml")
SENSING = load_vehicle_file(ROOT / "configs" / "paper_quad_sensing.yaml")
DT = 1.0 / VF.controller.rate_hz
Q_TILT = (math.cos(0.05), math.sin(0.05), 0.0, 0.0)  # 0.1 rad roll


def _law(moment_point: str = "centre_of_mass", **sensing: object) -> MotorSTAController:
    g = VF.controller.motor_sta
    g = g.model_copy(
        update={"moment_point": moment_point, "sensing": g.sensing.model_copy(update=sensing)}
    )
    return MotorSTAController(VF.vehicle, MotorSTAGains.model_validate(g.model_dump()), 250.0)


def _state(t, p=(0.3, -0.2, 1.0), v=(0.2, 0.1, 0.0), q=Q_TILT, w=(0.0, 0.0, 0.5)):
    return VehicleState(t, np.array(p), np.array(v), np.array(q), np.array(w))


def _ref(p=(0.3, -0.2, 1.0), a=(0.0, 0.0, 0.0)):
    z = np.zeros(3)
    return Reference(np.array(p), z, np.array(a), z, 0.0)


def test_predictor_moves_the_position_and_velocity_through_a_held_sample():
    on, off = _law(predictor_velocity_rad_s=20.0), _law()
    for law in (on, off):
        law.update(_state(0.0), _ref())
    a1 = np.array(on.state.accel_cmd)  # what the first command asks of the vehicle
    assert np.linalg.norm(a1) > 0.01 and off.state.accel_cmd is None
    for law in (on, off):
        law.update(_state(DT), _ref())  # the same (held) sample: predicted, not corrected
    pred = on.state.prediction
    v0, p0 = np.array([0.2, 0.1, 0.0]), np.array([0.3, -0.2, 1.0])
    assert np.allclose(pred.v_hat, v0 + DT * a1, atol=1e-15)
    assert np.allclose(pred.p_hat, p0 + DT * v0 + 0.5 * DT * DT * a1, atol=1e-15)
    # the law flies the prediction: z1' = t_r - p_hat; without it the position filter's
    # p + dt v (paper_quad.yaml's position_filter_rad_s) and the held velocity
    assert np.allclose(on.diagnostics().z1[3:], p0 - np.array(pred.p_hat), atol=1e-15)
    assert np.allclose(off.diagnostics().z1[3:], -DT * v0, atol=1e-15)


def test_attitude_prediction_rotates_a_held_sample_at_the_measured_rates():
    on, off = _law(predict_attitude=True), _law()
    for law in (on, off):
        law.update(_state(0.0), _ref())
        law.update(_state(DT), _ref())
    expect = predict_attitude(Q_TILT, (0.0, 0.0, 0.5), DT, FLOATS)
    assert np.allclose(on.state.q_prev, expect, atol=1e-12)
    assert np.allclose(off.state.q_prev, Q_TILT, atol=1e-12)
    assert abs(2.0 * math.atan2(expect[3], expect[0]) - 0.5 * DT) < 1e-4  # 2 mrad of yaw


def test_command_filter_spreads_a_step_of_r_d():
    on, off = _law(command_filter_rad_s=30.0), _law()
    moves = []
    for law in (on, off):
        s0 = law.update(_state(0.0, q=(1.0, 0, 0, 0), v=(0, 0, 0), w=(0, 0, 0)), _ref())
        s1 = law.update(_state(DT, q=(1.0, 0, 0, 0), v=(0, 0, 0), w=(0, 0, 0)), _ref(a=(1.0, 0, 0)))
        dq = np.abs(np.dot(s0.q_enu_flu_d, s1.q_enu_flu_d))
        moves.append(2.0 * math.acos(min(1.0, dq)))
    raw = math.atan(1.0 / 9.81)  # the 1 m/s^2 step tilts R_d by 0.10 rad at once
    assert moves[1] == pytest.approx(raw, rel=0.02)
    # filtered: one semi-implicit step moves it by (wn dt)^2 of the jump
    assert moves[0] == pytest.approx((30.0 * DT) ** 2 * raw, rel=0.05)


@pytest.mark.parametrize("kind", ["implicit", "explicit"])
def test_discretisation_switch_selects_the_step(kind):
    # yaw rate 1e-4 rad/s: inside the implicit zone tau h alpha of both horizons, where the
    # selection w / (tau h alpha) depends on the horizon
    law = _law(discretization_rotation=kind, horizon_rotation_s=0.016, horizon_yaw_s=0.1)
    law.update(_state(0.0, q=(1.0, 0, 0, 0), v=(0, 0, 0), w=(0.01, 0, 1e-4)), _ref())
    z2 = law.diagnostics().z2[:3]
    g = law.gains
    limit = g.integral_limit_rotation

    def implicit_nu(horizons):
        return implicit_super_twisting(
            z2, (0.0,) * 3, g.k2_rotation, g.alpha_rotation, DT, limit, horizons
        )[1]

    implicit = implicit_nu((0.016, 0.016, 0.1))
    explicit = super_twisting(
        z2, (0.0,) * 3, g.k2_rotation, g.alpha_rotation, DT, limit, g.boundary_layer_rotation
    )[1]
    want, other = (implicit, explicit) if kind == "implicit" else (explicit, implicit)
    assert np.allclose(law.state.nu_rotation, want, atol=1e-15)
    assert np.abs(np.subtract(want, other)).max() > 1e-4
    # the yaw horizon acts on yaw only: with the roll/pitch horizon on yaw, yaw's nu differs
    same = implicit_nu((0.016,) * 3)
    assert same[:2] == implicit[:2] and abs(same[2] - implicit[2]) > 1e-3


def test_yaw_torque_from_yaw_drops_the_tilt_projection_of_roll_and_pitch():
    # tilted 0.1 rad in roll, 0.1 m behind in x (a pitch demand): off, the body-z torque
    # carries Jz (R^T alpha_world)_z with the world pitch acceleration's tilt share; on, the
    # yaw row alone. Level, the two are one law.
    on, off = _law(yaw_torque_from_yaw=True), _law()
    for q, tilted in ((Q_TILT, True), ((1.0, 0.0, 0.0, 0.0), False)):
        for law in (on, off):
            law.reset()
            law.update(_state(0.0, q=q), _ref(p=(0.4, -0.2, 1.0)))
        t_on, t_off = (np.array(law.diagnostics().torque_request_nm) for law in (on, off))
        assert np.allclose(t_on[:2], t_off[:2], atol=1e-12)
        assert (abs(t_on[2] - t_off[2]) > 1e-3) == tilted, (t_on, t_off)


def test_moment_point_switch_moves_the_translational_error_by_the_moment_arm():
    far = (3.0, -2.0, 1.0)
    com, org = _law(), _law(moment_point="world_origin")
    for law in (com, org):
        law.update(_state(0.0, p=far, v=(0, 0, 0)), _ref(p=far))
    q_d = org.state.q_d_prev
    for law in (com, org):
        law.update(_state(DT, p=far, v=(0, 0, 0)), _ref(p=far))
    # about the centre of mass: t_r - t = 0; about the origin: t_r - R_e t, R_e = R_d ~R_s
    assert np.allclose(com.diagnostics().z1[3:], 0.0, atol=1e-12)
    d = error_motor(q_d, far, Q_TILT, far, "world_origin", FLOATS).translation()
    assert np.allclose(org.diagnostics().z1[3:], d, atol=1e-12)
    assert np.linalg.norm(d) > 0.1  # about 0.1 rad of error times 3.6 m
    # at the origin at rest the two laws are the same law
    at0 = [_law(), _law(moment_point="world_origin")]
    sps = [
        [law.update(_state(k * DT, p=(0, 0, 0), v=(0, 0, 0)), _ref(p=(0.05, 0, 0))) for k in (0, 1)]
        for law in at0
    ]
    for a, b in zip(*sps, strict=True):
        assert np.allclose(a.rotor_speeds_rad_s, b.rotor_speeds_rad_s, rtol=1e-12)


def test_ablation_names_turn_one_switch_off():
    g = SENSING.controller.motor_sta
    assert (
        g.sensing.predictor_velocity_rad_s > 0 and g.sensing.discretization_rotation == "implicit"
    )
    assert g.ablation("no_predictor").sensing.predictor_velocity_rad_s == 0.0
    assert g.ablation("explicit").sensing.discretization_rotation == "explicit"
    assert g.ablation("world_origin").moment_point == "world_origin"
    assert g.ablation("no_command_filter").sensing.command_filter_rad_s == 0.0
    yaw = g.model_copy(
        update={"sensing": g.sensing.model_copy(update={"yaw_torque_from_yaw": True})}
    )
    assert not yaw.ablation("yaw_coupled").sensing.yaw_torque_from_yaw
    with pytest.raises(ValueError, match="unknown ablation"):
        g.ablation("nonsense")


def test_sensing_design_flies_sensing_moderate_within_the_total_variation_bound():
    """Issue 13's Done-when: a short fleet on a family scenario, no divergence, and the law's
    rotor-command total variation at most 1.5x the best baseline's (pid_tuned_model_error,
    the lowest RMSE of the baselines there: 33.7 mm, 20 seeds, docs/results.md); the
    paper's gains diverge on the same draws."""
    sc = load_scenario(ROOT / "configs" / "scenarios" / "sensing_moderate.yaml")
    sc = sc.model_copy(
        update={"duration_s": 12.0}
    )  # through the +0.5 m/s^2 step and the mass event
    draws = load_spread(ROOT / "configs" / "spreads" / "seeds.yaml").draws(3)
    pid = load_vehicle_file(ROOT / "configs" / "tuned" / "pid_model_error.yaml")
    runs = fly_fleet(
        ["motor_sta"] * 6 + ["pid"] * 3, [SENSING] * 3 + [VF] * 3 + [pid] * 3, sc, draws * 3
    )
    law, paper, base = runs[:3], runs[3:6], runs[6:]
    for r in law + base:
        assert not r.failed
        assert r.metrics.rmse_position_m < 0.05
        assert r.metrics.saturation_fraction <= 0.01
    assert sum(r.failed for r in paper) >= 2  # the paper's gains: 1.1 m / 0.8 m (issue 13)
    tv_law = np.median([r.metrics.control_total_variation for r in law])
    tv_base = np.median([r.metrics.control_total_variation for r in base])
    assert tv_law <= 1.5 * tv_base, (tv_law, tv_base)


def test_sensing_designs_fly_the_slow_corner_of_the_family_ranges():
    """Draws 14 and 36 of configs/spreads/sensing.yaml (latency 19.9 / 19.2 ms, motor lag 48 /
    49 ms: the family's slow corner) on sensing_moderate. Both crashed with the predictor at
    20 / 2 rad/s and the old moderate gains (0.92 m / 1.96 m, docs/derivation.md); the
    moderate design now flies them, the severe one without saturating."""
    sc = load_scenario(ROOT / "configs" / "scenarios" / "sensing_moderate.yaml")
    spread = load_spread(ROOT / "configs" / "spreads" / "sensing.yaml")
    corner = [spread.draw(14), spread.draw(36)]
    assert all(d.sensor_latency_scale > 1.9 and d.motor_time_constant_scale > 1.35 for d in corner)
    severe = load_vehicle_file(ROOT / "configs" / "paper_quad_sensing_severe.yaml")
    runs = fly_fleet(["motor_sta"] * 4, [SENSING] * 2 + [severe] * 2, sc, corner * 2)
    for r in runs:
        assert not r.failed
        assert r.metrics.rmse_position_m < 0.15
    for r in runs[2:]:
        assert r.metrics.saturation_fraction <= 0.01


def test_the_moderate_design_is_the_searched_design_it_says():
    """configs/paper_quad_sensing.yaml is design 56 of ``bench/sensing_design.py --seed 1``
    (docs/derivation.md, "Inter-sample predictor") to 3 significant digits: the command the
    docs give reproduces the file's gains."""
    import importlib.util

    from mcopter_offboard.config import read_yaml
    from mcopter_offboard.tune.space import load_space

    spec = importlib.util.spec_from_file_location(
        "sensing_design", ROOT / "bench/sensing_design.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    data = read_yaml(ROOT / "configs" / "paper_quad_sensing.yaml")
    space = load_space(ROOT / "configs" / "spaces" / "motor_sta_sensing_ranges.yaml", data)
    design = module.designs(space, 1, 60)[56]
    searched = space.vehicle(design).controller.motor_sta
    g = SENSING.controller.motor_sta
    for name in ("k1_rotation", "k1_translation", "k2_translation", "alpha_translation"):
        assert np.allclose(getattr(g, name), getattr(searched, name), rtol=5e-3), name
    for name in ("predictor_velocity_rad_s", "predictor_position_rad_s", "horizon_rotation_s"):
        assert getattr(g.sensing, name) == pytest.approx(getattr(searched.sensing, name), rel=5e-3)
    assert g.boundary_layer_translation == searched.boundary_layer_translation
