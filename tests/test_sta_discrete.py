"""The implicit / semi-implicit super-twisting steps and the Moreno-Osorio gain condition."""

from __future__ import annotations

import math
from functools import partial

import numpy as np
import pytest

from mcopter_offboard.config import load_scenario, load_vehicle_file
from mcopter_offboard.control.ops import ARRAYS
from mcopter_offboard.control.sta import super_twisting
from mcopter_offboard.control.sta_condition import (
    disturbance_rate_bound,
    max_disturbance_rate,
    moreno_osorio_margin,
    translational_margins,
)
from mcopter_offboard.control.sta_discrete import discrete_super_twisting

implicit_super_twisting = partial(discrete_super_twisting, kind="implicit")
semi_implicit_super_twisting = partial(discrete_super_twisting, kind="semi_implicit")

K2 = (3.0, 3.0, 3.0)
ALPHA = (4.0, 4.0, 4.0)
H = 0.2  # a large step: h^2 alpha = 0.16, the explicit chattering scale


def _fly(step, s0, n, d=0.0, **kw):
    """The scalar plant s' = -u + d sampled exactly (u held over h); (s, nu) per step."""
    s, nu = (s0, 0.0, 0.0), (0.0, 0.0, 0.0)
    out = []
    for _ in range(n):
        u, nu = step(s, nu, K2, ALPHA, H, 100.0, **kw)
        s = tuple(si + H * (d - ui) for si, ui in zip(s, u, strict=True))
        out.append((s[0], nu[0]))
    return out


def test_implicit_step_inside_the_zone_is_the_known_two_step_solution():
    # |s0| <= h^2 alpha: (s0, 0) -> (0, s0 / h) -> (0, 0) (to round-off), then exactly 0
    s0 = 0.1
    assert s0 <= H * H * ALPHA[0]
    traj = _fly(implicit_super_twisting, s0, 4, horizon_s=(H, H, H))
    assert traj[0] == pytest.approx((0.0, s0 / H), abs=1e-15)
    assert traj[1] == pytest.approx((0.0, 0.0), abs=1e-15)
    assert traj[3] == (0.0, 0.0)


def test_implicit_step_solves_its_implicit_equation_outside_the_zone():
    s0 = 2.0
    (u, *_), (n1, *_) = implicit_super_twisting(
        (s0, 0, 0), (0, 0, 0), K2, ALPHA, H, 100.0, (H, H, H)
    )
    s1 = s0 - H * u
    assert n1 == pytest.approx(H * ALPHA[0])
    # s1 = s0 - h k2 |s1|^1/2 sign(s1) - h^2 alpha sign(s1), s1 of the sign of s0
    assert s1 > 0.0
    assert s1 + H * K2[0] * math.sqrt(s1) + H * H * ALPHA[0] == pytest.approx(s0, abs=1e-14)


def test_implicit_reaches_exactly_zero_in_finite_time_where_explicit_chatters():
    implicit = _fly(implicit_super_twisting, 2.0, 40, horizon_s=(H, H, H))
    first = next(k for k, (s, nu) in enumerate(implicit) if s == 0.0 and nu == 0.0)
    assert first < 15
    assert all(s == 0.0 and nu == 0.0 for s, nu in implicit[first:])
    semi = _fly(semi_implicit_super_twisting, 2.0, 40, horizon_s=(H, H, H))
    assert max(abs(s) for s, _ in semi[15:]) < 1e-12
    # the explicit Euler step of the same gains keeps a limit cycle of order h^2 alpha
    s, nu = (2.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    tail = []
    for k in range(200):
        u, nu = super_twisting(s, nu, K2, ALPHA, H, 100.0)
        s = tuple(si - H * ui for si, ui in zip(s, u, strict=True))
        if k >= 150:
            tail.append(s[0])
    assert max(abs(x) for x in tail) > 0.05
    assert min(tail) < 0.0 < max(tail)  # it keeps crossing zero


def test_implicit_constant_disturbance_fixed_point_is_nu_d_and_s_tau_d():
    d = 1.0  # |d| < alpha
    traj = _fly(implicit_super_twisting, 0.5, 200, d=d, horizon_s=(H, H, H))
    s, nu = traj[-1]
    assert nu == pytest.approx(d, abs=1e-12)
    assert s == pytest.approx(H * d, abs=1e-12)


@pytest.mark.parametrize("step", [implicit_super_twisting, semi_implicit_super_twisting])
def test_batched_member_equals_single(step):
    rng = np.random.default_rng(3)
    s = rng.normal(size=(3, 5))
    nu = rng.normal(size=(3, 5))
    ub, nb = step(tuple(s), tuple(nu), K2, ALPHA, 0.004, 0.5, (0.012,) * 3, ops=ARRAYS)
    for k in range(5):
        us, ns = step(tuple(s[:, k]), tuple(nu[:, k]), K2, ALPHA, 0.004, 0.5, (0.012,) * 3)
        assert np.array_equal([b[k] for b in ub], us)
        assert np.array_equal([b[k] for b in nb], ns)
        assert all(abs(x) <= 0.5 for x in ns)  # the integral bound


def test_moreno_osorio_condition_numbers():
    # alpha > 3 L + 2 L^2 / k2^2: k2 = 2, L = 1 needs alpha > 3.5
    assert moreno_osorio_margin(2.0, 7.0, 1.0) == pytest.approx(2.0)
    assert moreno_osorio_margin(2.0, 7.0, 0.0) == math.inf
    top = max_disturbance_rate(2.0, 3.5)
    assert top == pytest.approx(1.0)
    assert moreno_osorio_margin(2.0, 3.5, top) == pytest.approx(1.0)


def test_paper_square_translational_margins_from_the_yaml():
    gains = load_vehicle_file("configs/paper_quad.yaml").controller.motor_sta
    profile = load_scenario("configs/scenarios/paper_square.yaml").disturbances.acceleration_enu
    bound = disturbance_rate_bound(profile)
    # sinusoids 0.5 m/s^2 at 0.25 Hz (x), 0.5 at 0.2 Hz (y), 0.3 at 0.5 Hz (z)
    assert bound == pytest.approx((0.5 * math.pi / 2, 0.5 * 0.4 * math.pi, 0.3 * math.pi))
    m = translational_margins(gains, profile)
    # k2_T = (2, 2, 14), alpha_T = (2, 2, 20): x and y fail the sufficient condition
    assert m.margin == pytest.approx((0.7506, 0.9605, 7.051), abs=1e-3)
    assert not m.holds
    assert m.max_rate[0] == pytest.approx(0.6056, abs=1e-4)
