"""mcopter-offboard identify: the attitude lag of an autopilot from a fly log."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from mcopter_offboard.cli import main
from mcopter_offboard.commands.identify import set_attitude_lag
from mcopter_offboard.config import load_vehicle_file
from mcopter_offboard.offboard.log.identify import fit_flight_log, fit_lag, simulate_lag, tilt_xy
from mcopter_offboard.offboard.phase import Phase

ROOT = Path(__file__).resolve().parents[1]


def _tilt_quat(roll: np.ndarray, pitch: np.ndarray) -> np.ndarray:
    """q_enu_flu of small roll (about x) then pitch (about y) rotations, (N, 4)."""
    cr, sr, cp, sp = np.cos(roll / 2), np.sin(roll / 2), np.cos(pitch / 2), np.sin(pitch / 2)
    return np.stack([cr * cp, sr * cp, cr * sp, -sr * sp], axis=1)


def _log(tau: float, delay: float, noise: float = 0.0005, dt: float = 0.008) -> dict:
    """A fly log whose measured tilt is the commanded tilt through tau, delay."""
    t = np.arange(0.0, 16.0, dt)
    u = 0.15 * np.stack([np.sign(np.sin(0.8 * t)), np.sin(1.7 * t)], axis=1)
    y = simulate_lag(u, u[0], tau, delay, dt) + np.random.default_rng(1).normal(0, noise, u.shape)
    # tilt_xy of a small (roll, pitch) is (pitch, -roll) to first order: invert that
    q_cmd = _tilt_quat(-u[:, 1], u[:, 0])
    q_meas = _tilt_quat(-y[:, 1], y[:, 0])
    n = len(t)
    return {
        "t_vehicle_s": t,
        "phase": np.full(n, int(Phase.TRAJECTORY)),
        "trigger": np.zeros(n, dtype=int),
        "out_q_enu_flu": q_cmd,
        "sp_q_enu_flu_d": q_cmd,
        "q_enu_flu": q_meas,
    }


def test_tilt_xy_is_the_body_z_axis_in_the_world() -> None:
    q = _tilt_quat(np.array([0.0, 0.3]), np.array([0.2, 0.0]))
    xy = tilt_xy(q)
    assert xy[0] == pytest.approx([math.sin(0.2), 0.0], abs=1e-12)  # pitch tips z to +x
    assert xy[1] == pytest.approx([0.0, -math.sin(0.3)], abs=1e-12)  # roll tips z to -y


@pytest.mark.parametrize(("tau", "delay"), [(0.05, 0.0), (0.15, 0.1), (0.3, 0.04)])
def test_fit_recovers_the_lag_and_dead_time(tau: float, delay: float) -> None:
    fit = fit_flight_log(_log(tau, delay))
    assert fit.tau_s == pytest.approx(tau, abs=0.011)
    assert fit.delay_s == pytest.approx(delay, abs=0.009)
    assert fit.r2 > 0.99


def test_fit_refuses_a_still_or_short_log() -> None:
    t = np.arange(0.0, 10.0, 0.01)
    still = np.zeros((len(t), 2))
    with pytest.raises(ValueError, match="does not move"):
        fit_lag(t, still, still)
    with pytest.raises(ValueError, match="too short"):
        fit_lag(t[:100], still[:100], still[:100])


def test_set_attitude_lag_edits_only_that_key() -> None:
    text = (
        "vehicle: {}\nautopilot:\n  hover_thrust: 0.4  # a note\n"
        "  attitude_time_constant_s: 0.1  # was\nx: 1\n"
    )
    out = set_attitude_lag(text, 0.254)
    assert (
        "  attitude_time_constant_s: 0.254  # was\n" in out and "hover_thrust: 0.4  # a note" in out
    )
    added = set_attitude_lag("vehicle: {}\nautopilot:\n  hover_thrust: 0.4\n", 0.3)
    assert (
        added == "vehicle: {}\nautopilot:\n  attitude_time_constant_s: 0.300\n  hover_thrust: 0.4\n"
    )
    appended = set_attitude_lag("vehicle: {}\n", 0.3)
    assert appended.endswith("autopilot:\n  attitude_time_constant_s: 0.300\n")


def test_identify_command_writes_the_vehicle_file(tmp_path: Path, capsys) -> None:
    log = tmp_path / "log"
    log.mkdir()
    np.savez(log / "flight.npz", **_log(0.15, 0.1))
    vehicle = tmp_path / "quad.yaml"
    vehicle.write_text((ROOT / "configs/px4_sih_quadx.yaml").read_text())
    assert main(["identify", str(log), "--write", str(vehicle)]) == 0
    out = capsys.readouterr().out
    said = float(re.search(r"= (\d\.\d+) s \(R\^2", out).group(1))
    assert said == pytest.approx(0.25, abs=0.012)  # 0.15 s lag + 0.1 s delay (12.5 samples)
    lag = load_vehicle_file(vehicle).autopilot.attitude_time_constant_s
    assert lag == pytest.approx(0.25, abs=0.012)
    assert main(["identify", str(tmp_path / "nothing")]) == 2
