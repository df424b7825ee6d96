"""Trajectories: endpoints exact, continuity, derivatives against finite differences."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import TypeAdapter, ValidationError

from mcopter_offboard.config.trajectory import (
    CircleTrajectory,
    FigureEightTrajectory,
    HoverTrajectory,
    TrajectoryConfig,
    WaypointsTrajectory,
)
from mcopter_offboard.trajectory import make_trajectory
from mcopter_offboard.trajectory.smooth import min_jerk, ramped_phase

SQUARE = ((0.0, 0.0, 1.0), (1.0, 0.0, 1.0), (1.0, 1.0, 1.0), (0.0, 1.0, 1.0), (0.0, 0.0, 1.0))
T_SEG = 4.0


def _square(mode: str = "smooth") -> WaypointsTrajectory:
    return WaypointsTrajectory(kind="waypoints", points_m=SQUARE, segment_time_s=T_SEG, mode=mode)


def _circle() -> CircleTrajectory:
    return CircleTrajectory(
        kind="circle", center_m=(1.0, -2.0, 1.5), radius_m=1.2, period_s=5.0, ramp_s=2.0
    )


def _eight() -> FigureEightTrajectory:
    return FigureEightTrajectory(
        kind="figure_eight", center_m=(0.5, 0.0, 2.0), amplitude_m=(2.0, 1.5), period_s=8.0
    )


def _stack(traj, times):
    refs = [traj.reference(float(t)) for t in times]
    return [np.array([getattr(r, k) for r in refs]) for k in ("p_enu", "v_enu", "a_enu", "j_enu")]


def test_min_jerk_profile_values():
    assert min_jerk(0.0, 2.0) == (0.0, 0.0, 0.0, 0.0)
    assert min_jerk(2.0, 2.0) == (1.0, 0.0, 0.0, 0.0)
    mid = min_jerk(1.0, 2.0)
    assert mid.s == pytest.approx(0.5, abs=1e-15)
    assert mid.d1 == pytest.approx(1.875 / 2.0, rel=1e-14)  # peak speed 15/8 d/T
    assert mid.d2 == pytest.approx(0.0, abs=1e-14)
    assert mid.d3 == pytest.approx(-30.0 / 8.0, rel=1e-14)  # 60 - 180 + 90 = -30, / T^3


def test_ramped_phase_matches_constant_rate_after_ramp():
    after = ramped_phase(5.0, 2.0, 3.0)
    assert after.s == pytest.approx(2.0 * (5.0 - 1.5), rel=1e-15)
    assert (after.d1, after.d2, after.d3) == (2.0, 0.0, 0.0)
    end = ramped_phase(3.0 - 1e-12, 2.0, 3.0)
    assert end.s == pytest.approx(3.0, abs=1e-10)
    assert end.d1 == pytest.approx(2.0, abs=1e-10)
    no_ramp = ramped_phase(0.7, 2.0, 0.0)
    assert no_ramp == (1.4, 2.0, 0.0, 0.0)


def test_waypoints_exact_at_waypoint_times_and_held_outside():
    traj = make_trajectory(_square())
    assert traj.duration_s == 16.0
    for k, point in enumerate(SQUARE):
        ref = traj.reference(k * T_SEG)
        np.testing.assert_array_equal(ref.p_enu, point)
        np.testing.assert_array_equal(ref.v_enu, 0.0)
        np.testing.assert_array_equal(ref.a_enu, 0.0)
    np.testing.assert_array_equal(traj.reference(-3.0).p_enu, SQUARE[0])
    np.testing.assert_array_equal(traj.reference(100.0).p_enu, SQUARE[-1])
    np.testing.assert_array_equal(traj.reference(100.0).j_enu, 0.0)
    mid = traj.reference(6.0)  # halfway from (1,0,1) to (1,1,1)
    np.testing.assert_allclose(mid.p_enu, (1.0, 0.5, 1.0), atol=1e-15)
    np.testing.assert_allclose(mid.v_enu, (0.0, 1.875 / T_SEG, 0.0), rtol=1e-14)
    assert mid.yaw_rad == 0.0 and mid.yaw_rate_rad_s == 0.0


def test_waypoints_step_mode_jumps_at_waypoint_times():
    traj = make_trajectory(_square("step"))
    for k in range(1, len(SQUARE)):
        np.testing.assert_array_equal(traj.reference(k * T_SEG - 1e-9).p_enu, SQUARE[k - 1])
        np.testing.assert_array_equal(traj.reference(k * T_SEG).p_enu, SQUARE[k])
    ref = traj.reference(5.0)
    for vec in (ref.v_enu, ref.a_enu, ref.j_enu):
        np.testing.assert_array_equal(vec, 0.0)


def test_single_waypoint_is_a_hold():
    cfg = WaypointsTrajectory(kind="waypoints", points_m=((1.0, 2.0, 3.0),), segment_time_s=1.0)
    traj = make_trajectory(cfg)
    assert traj.duration_s == 0.0
    np.testing.assert_array_equal(traj.reference(0.5).p_enu, (1.0, 2.0, 3.0))


def test_hover_constant():
    traj = make_trajectory(HoverTrajectory(kind="hover", position_m=(1.0, 2.0, 3.0), yaw_rad=0.3))
    for t in (-1.0, 0.0, 7.5):
        ref = traj.reference(t)
        np.testing.assert_array_equal(ref.p_enu, (1.0, 2.0, 3.0))
        np.testing.assert_array_equal(ref.j_enu, 0.0)
        assert ref.yaw_rad == 0.3


@pytest.mark.parametrize(
    ("cfg", "t0", "t1", "kinks"),
    [
        (_square(), 0.05, 15.95, tuple(k * T_SEG for k in range(5))),
        (_circle(), 0.05, 9.0, ()),
        (_eight(), 0.05, 12.0, ()),
    ],
    ids=["waypoints", "circle", "figure_eight"],
)
def test_derivatives_match_central_differences(cfg, t0, t1, kinks):
    traj = make_trajectory(cfg)
    times = np.linspace(t0, t1, 397)
    if kinks:  # the jerk of the rest-to-rest quintic jumps at each waypoint
        times = times[np.min(np.abs(times[:, None] - np.array(kinks)), axis=1) > 1e-3]
    h = 1e-4
    _, v, a, j = _stack(traj, times)
    pp, vp, ap, _ = _stack(traj, times + h)
    pm, vm, am, _ = _stack(traj, times - h)
    scale = max(1.0, float(np.abs(j).max()))
    np.testing.assert_allclose((pp - pm) / (2 * h), v, atol=1e-6 * scale)
    np.testing.assert_allclose((vp - vm) / (2 * h), a, atol=1e-6 * scale)
    np.testing.assert_allclose((ap - am) / (2 * h), j, atol=1e-6 * scale)


@pytest.mark.parametrize(
    ("cfg", "joints", "orders"),
    [
        (_square(), (4.0, 8.0, 12.0, 16.0), 3),  # p, v, a continuous at the waypoints
        (_circle(), (0.0, 2.0), 4),  # p, v, a, jerk continuous at both ramp ends
        (_eight(), (0.0, 2.0), 4),
    ],
    ids=["waypoints", "circle", "figure_eight"],
)
def test_continuity_at_joints(cfg, joints, orders):
    traj = make_trajectory(cfg)
    eps = 1e-7
    for t in joints:
        left, right = _stack(traj, [t - eps]), _stack(traj, [t + eps])
        for order in range(orders):
            jump = float(np.abs(left[order] - right[order]).max())
            assert jump < 1e-4, (t, order, jump)


def test_circle_geometry_after_ramp():
    cfg = _circle()
    traj = make_trajectory(cfg)
    start = traj.reference(0.0)
    np.testing.assert_allclose(start.p_enu, (2.2, -2.0, 1.5), atol=1e-15)
    np.testing.assert_array_equal(start.v_enu, 0.0)
    speed = 2 * math.pi * cfg.radius_m / cfg.period_s
    for t in np.linspace(2.0, 12.0, 23):
        ref = traj.reference(float(t))
        radial = ref.p_enu - np.array(cfg.center_m)
        assert np.linalg.norm(radial) == pytest.approx(cfg.radius_m, rel=1e-12)
        assert np.linalg.norm(ref.v_enu) == pytest.approx(speed, rel=1e-12)
        np.testing.assert_allclose(ref.a_enu, -radial * (speed / cfg.radius_m) ** 2, atol=1e-12)
    assert math.isinf(traj.duration_s)


def test_figure_eight_starts_at_centre_and_repeats_each_period():
    cfg = _eight()
    traj = make_trajectory(cfg)
    start = traj.reference(0.0)
    np.testing.assert_array_equal(start.p_enu, cfg.center_m)
    np.testing.assert_array_equal(start.v_enu, 0.0)
    for t in (2.5, 3.7, 9.1):
        one, two = traj.reference(t), traj.reference(t + cfg.period_s)
        np.testing.assert_allclose(two.p_enu, one.p_enu, atol=1e-12)
        np.testing.assert_allclose(two.v_enu, one.v_enu, atol=1e-12)
    xs, ys = _stack(traj, np.linspace(2.0, 10.0, 4001))[0][:, :2].T
    assert xs.max() - cfg.center_m[0] == pytest.approx(2.0, abs=1e-5)
    assert ys.max() - cfg.center_m[1] == pytest.approx(0.75, abs=1e-5)


def test_reference_arrays_are_read_only():
    ref = make_trajectory(_eight()).reference(3.0)
    with pytest.raises(ValueError):
        ref.p_enu[0] = 5.0


def test_schema_rejects_bad_trajectories():
    adapter = TypeAdapter(TrajectoryConfig)
    cfg = adapter.validate_python({"kind": "hover", "position_m": [0, 0, 1]})
    assert isinstance(cfg, HoverTrajectory)
    bad = [
        {"kind": "spiral"},
        {"kind": "waypoints", "points_m": [], "segment_time_s": 4},
        {"kind": "waypoints", "points_m": [[0, 0, 1]], "segment_time_s": 0},
        {"kind": "waypoints", "points_m": [[0, 0, 1]], "segment_time_s": 1, "mode": "jump"},
        {"kind": "circle", "center_m": [0, 0, 1], "radius_m": -1, "period_s": 4},
        {"kind": "hover", "position_m": [0, 0, 1], "speed": 3},
    ]
    for data in bad:
        with pytest.raises(ValidationError):
            adapter.validate_python(data)
    with pytest.raises(TypeError):
        make_trajectory(object())
