"""The motor form of sec. 4 (control/motor_form.py): log M_e and the two moment points."""

from __future__ import annotations

import numpy as np
import pytest

from mcopter_offboard.algebra import Motor, commutator
from mcopter_offboard.control.motor_form import (
    error_motor,
    from_origin,
    transport,
    twisting_term,
)
from mcopter_offboard.control.ops import ARRAYS, FLOATS

RNG = np.random.default_rng(7)


def tracking_error_log(*args):
    """The six components of log M_e."""
    return tuple(args[-1].bivector(error_motor(*args).log()))


def _quat(rng: np.random.Generator, spread: float = 0.3) -> tuple[float, ...]:
    q = np.r_[1.0, spread * rng.normal(size=3)]
    return tuple((q / np.linalg.norm(q)).tolist())


def _pose(rng: np.random.Generator) -> tuple[tuple[float, ...], tuple[float, ...]]:
    return _quat(rng), tuple((3.0 * rng.normal(size=3)).tolist())


@pytest.mark.parametrize("point", ["centre_of_mass", "world_origin"])
def test_rotation_part_is_log_rd_rs_reverse(point):
    for _ in range(20):
        (qd, tr), (q, t) = _pose(RNG), _pose(RNG)
        z1 = tracking_error_log(qd, tr, q, t, point, FLOATS)
        rd = Motor.from_rotation_translation(qd, (0, 0, 0))
        rs = Motor.from_rotation_translation(q, (0, 0, 0))
        assert np.allclose(z1[:3], (rd * rs.reverse()).log()[:3], atol=1e-12)


def test_the_two_moment_points_agree_at_the_origin_and_without_rotation_error():
    for _ in range(20):
        (qd, tr), (q, t) = _pose(RNG), _pose(RNG)
        # the vehicle at the world origin: identical for any attitudes and reference
        a = tracking_error_log(qd, tr, q, (0.0, 0.0, 0.0), "world_origin", FLOATS)
        b = tracking_error_log(qd, tr, q, (0.0, 0.0, 0.0), "centre_of_mass", FLOATS)
        assert np.allclose(a, b, atol=1e-12)
        # R_d = R_s anywhere: both are the pure translation error, dual part (t_r - t) / 2
        for point in ("world_origin", "centre_of_mass"):
            z = tracking_error_log(q, tr, q, t, point, FLOATS)
            assert np.allclose(z[:3], 0.0, atol=1e-12)
            assert np.allclose(z[3:], 0.5 * (np.array(tr) - np.array(t)), atol=1e-12)


def test_only_the_centre_of_mass_form_is_independent_of_where_the_origin_is():
    qd, q = _quat(RNG, 0.05), _quat(RNG, 0.05)
    tr, t = np.array([1.0, 0.2, 1.0]), np.array([1.01, 0.19, 0.98])
    far = np.array([100.0, -50.0, 0.0])  # the same flight with the origin moved 112 m
    near_c = tracking_error_log(qd, tuple(tr), q, tuple(t), "centre_of_mass", FLOATS)
    far_c = tracking_error_log(qd, tuple(tr + far), q, tuple(t + far), "centre_of_mass", FLOATS)
    assert np.allclose(near_c, far_c, atol=1e-9)
    near_o = tracking_error_log(qd, tuple(tr), q, tuple(t), "world_origin", FLOATS)
    far_o = tracking_error_log(qd, tuple(tr + far), q, tuple(t + far), "world_origin", FLOATS)
    # the printed error moves by (rotation error) x (distance): here metres, not centimetres
    assert np.linalg.norm(np.subtract(far_o[3:], near_o[3:])) > 1.0
    assert np.linalg.norm(near_c[3:]) < 0.03


def test_transport_is_the_moment_of_a_twist_about_the_origin():
    w, v, t = np.array([0.1, -0.3, 0.2]), np.array([1.0, 2.0, 3.0]), (3.0, -1.0, 2.0)
    b = transport((*(-w), *v), t)  # (-omega | v) about the centre of mass at t
    assert np.allclose(b[:3], -w)
    assert np.allclose(b[3:], v - np.cross(w, t))  # u = v - omega x t (docs/derivation.md)
    assert np.allclose(transport(b, t, -1.0), (*(-w), *v))
    # the closed forms are the algebra's motor product and commutator
    for _ in range(10):
        x, tt, vv = RNG.normal(size=6), RNG.normal(size=3), RNG.normal(size=3)
        assert np.allclose(transport(x, tt), Motor.translator(tt).apply_lines(x), atol=1e-12)
        assert np.allclose(transport(x, tt, -1.0), Motor.translator(-tt).apply_lines(x))
        rate = np.subtract(from_origin(np.zeros(6), x, (0.0, 0.0, 0.0), vv), 0.0)
        assert np.allclose(rate, commutator(np.r_[0.0, 0.0, 0.0, vv], x), atol=1e-12)


def test_twisting_term_closed_form_for_a_linear_sta():
    a, b = 3.0, 0.5  # rotation and translation gains of a linear "STA"

    def sta(z):
        return (a * z[0], a * z[1], a * z[2], b * z[3], b * z[4], b * z[5])

    r, d = np.array([0.1, 0.2, -0.1]), np.array([0.5, 0.3, 0.2])
    t, v = np.array([1.0, 2.0, 3.0]), np.array([0.5, 0.1, 0.0])
    z = (*r, *d)
    com = twisting_term(z, tuple(t), tuple(v), sta, "centre_of_mass")
    assert np.allclose(com, sta(z))
    org = twisting_term(z, tuple(t), tuple(v), sta, "world_origin")
    assert np.allclose(org[:3], a * r)
    # dual: b d + (b - a) r x t - v x r (transport there, STA, back, plus the transport rate)
    assert np.allclose(org[3:], b * d + (b - a) * np.cross(r, t) - np.cross(v, r))
    at_rest = twisting_term(z, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), sta, "world_origin")
    assert np.allclose(at_rest, com)


def test_batched_equals_single():
    n = 4
    poses = [(_pose(RNG), _pose(RNG)) for _ in range(n)]
    comps = [np.array([p[i][j] for p in poses]).T for i in range(2) for j in range(2)]
    qd, tr, q, t = (tuple(c) for c in comps)
    for point in ("world_origin", "centre_of_mass"):
        batch = tracking_error_log(qd, tr, q, t, point, ARRAYS)
        for k, ((qdk, trk), (qk, tk)) in enumerate(poses):
            single = tracking_error_log(qdk, trk, qk, tk, point, FLOATS)
            assert np.allclose([c[k] for c in batch], single, atol=1e-14)
