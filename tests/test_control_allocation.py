"""Allocation: the paper's corrected sec. 5 matrix, exact inversion, attitude-first saturation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mcopter_offboard.config import load_vehicle_file
from mcopter_offboard.config.vehicle import VehicleConfig
from mcopter_offboard.control.allocation import Allocator, wrench_matrix

ROOT = Path(__file__).resolve().parents[1]
QUAD = load_vehicle_file(ROOT / "configs" / "paper_quad.yaml").vehicle
D, B, C = 0.45, 2.98e-5, 1.14e-7


def _hexa() -> VehicleConfig:
    rotors = []
    for k in range(6):
        ang = k * np.pi / 3.0
        rotors.append(
            {"position_m": [0.3 * np.cos(ang), 0.3 * np.sin(ang), 0.0], "spin": 1 - 2 * (k % 2)}
        )
    data = QUAD.model_dump()
    data.update(name="hexa", rotors=rotors)
    return VehicleConfig.model_validate(data)


def test_quad_matrix_is_the_corrected_paper_matrix():
    # Paper sec. 5 (acting on w^2, rows roll, pitch, yaw, thrust), row 2 corrected from
    # [-db, 0, db, -db] to [-db, 0, db, 0]; our matrix acts on F = b w^2, so divide by b.
    paper = np.array(
        [
            [0.0, -D * B, 0.0, D * B],
            [-D * B, 0.0, D * B, 0.0],
            [-C, C, -C, C],
            [B, B, B, B],
        ]
    )
    ours = wrench_matrix(QUAD)  # rows T, tau_x, tau_y, tau_z
    np.testing.assert_allclose(ours[[1, 2, 3, 0]] * B, paper, rtol=1e-14, atol=1e-20)


def test_hover_is_equal_speeds():
    alloc = Allocator(QUAD)
    weight = QUAD.mass_kg * QUAD.gravity_m_s2
    out = alloc.allocate(weight, (0.0, 0.0, 0.0))
    np.testing.assert_allclose(out.rotor_speeds_rad_s, QUAD.omega_hover_rad_s, rtol=1e-12)
    assert not out.saturated


def test_hand_computed_roll_torque():
    # tau_x = d (F4 - F2): 1 N m at T = 40 N -> F2 = 10 - 1/(2 d), F4 = 10 + 1/(2 d).
    out = Allocator(QUAD).allocate(40.0, (1.0, 0.0, 0.0))
    expect = [10.0, 10.0 - 1.0 / (2 * D), 10.0, 10.0 + 1.0 / (2 * D)]
    np.testing.assert_allclose(out.forces_n, expect, rtol=1e-12)
    np.testing.assert_allclose(out.torque_flu_nm, [1.0, 0.0, 0.0], atol=1e-12)


def test_hand_computed_yaw_torque():
    # tau_z = (c/b) (-F1 + F2 - F3 + F4): 0.01 N m -> each F changes by 0.01 b / (4 c).
    out = Allocator(QUAD).allocate(40.0, (0.0, 0.0, 0.01))
    delta = 0.01 * B / (4 * C)
    np.testing.assert_allclose(out.forces_n, [10 - delta, 10 + delta, 10 - delta, 10 + delta])


@pytest.mark.parametrize("vehicle", [QUAD, _hexa()], ids=["quad+", "hexa"])
def test_unsaturated_wrench_is_exact(vehicle):
    alloc = Allocator(vehicle)
    rng = np.random.default_rng(3)
    for _ in range(50):
        t = rng.uniform(20.0, 60.0)
        tau = rng.normal(0.0, [0.5, 0.5, 0.02])
        out = alloc.allocate(t, tau)
        if out.saturated:
            continue
        assert out.thrust_n == pytest.approx(t, rel=1e-12)
        np.testing.assert_allclose(out.torque_flu_nm, tau, atol=1e-10)
        np.testing.assert_allclose(B * out.rotor_speeds_rad_s**2, out.forces_n, rtol=1e-12)


def test_saturation_moves_thrust_first_keeps_torque():
    alloc = Allocator(QUAD)
    # Near full thrust a roll torque cannot fit: thrust drops, torque stays exact.
    # F4 = F2 + 2/d, F1 = F3 + 1/d around a mean a: F4 = a + 1/d reaches f_max first.
    out = alloc.allocate(alloc.max_thrust_n, (2.0, -1.0, 0.0))
    assert out.saturated
    np.testing.assert_allclose(out.torque_flu_nm, [2.0, -1.0, 0.0], atol=1e-9)
    a = alloc.f_max - 1.0 / D
    expect = [a + 0.5 / D, a - 1.0 / D, a - 0.5 / D, a + 1.0 / D]
    np.testing.assert_allclose(out.forces_n, expect, rtol=1e-12)
    assert out.thrust_n == pytest.approx(4.0 * a, rel=1e-12)
    # At zero thrust demand the thrust rises to give the torque.
    out = alloc.allocate(0.0, (1.0, 0.0, 0.0))
    assert out.saturated
    np.testing.assert_allclose(out.torque_flu_nm, [1.0, 0.0, 0.0], atol=1e-9)
    assert out.thrust_n == pytest.approx(2.0 / D, rel=1e-9)  # F4 = 1/d, F2 = 0 ... + F1, F3


def test_saturation_scales_yaw_before_roll_pitch():
    alloc = Allocator(QUAD)
    # Roll torque alone fits (F range 24.1 N, d * range = 10.9 N m); a huge yaw does not.
    # Roll +-r = 5 / (2 d) on F4, F2 and yaw -+delta on F1, F3 / F2, F4 about a mean base:
    # F1 = F3 = base - delta sit at f_min, F4 = base + r + delta at f_max, so the largest
    # delta is (f_max - f_min - r) / 2 and the yaw torque 4 (c / b) delta.
    out = alloc.allocate(50.0, (5.0, 0.0, 10.0))
    assert out.saturated
    assert out.torque_flu_nm[0] == pytest.approx(5.0, rel=1e-9)
    r = 5.0 / (2.0 * D)
    delta = 0.5 * (alloc.f_max - alloc.f_min - r)
    assert out.torque_flu_nm[2] == pytest.approx(4.0 * C / B * delta, rel=1e-9)
    base = alloc.f_min + delta
    expect = [alloc.f_min, base - r + delta, alloc.f_min, alloc.f_max]
    np.testing.assert_allclose(out.forces_n, expect, atol=1e-9)
    # Roll beyond what the arms can give: yaw goes to zero, roll scaled to the maximum.
    out = alloc.allocate(50.0, (100.0, 0.0, 1.0))
    assert out.torque_flu_nm[2] == pytest.approx(0.0, abs=1e-9)
    assert out.torque_flu_nm[0] == pytest.approx(D * alloc.f_max, rel=1e-9)
    assert alloc.f_min == 0.0
    f = alloc.f_max  # F2 = f_min = 0, F4 = f_max, F1 = F3 = f_max / 2 (yaw 0)
    np.testing.assert_allclose(out.forces_n, [f / 2, 0.0, f / 2, f], atol=1e-9)


def test_non_finite_request_raises():
    with pytest.raises(ValueError, match="non-finite"):
        Allocator(QUAD).allocate(float("nan"), (0.0, 0.0, 0.0))
