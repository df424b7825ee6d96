"""``simulate --output attitude|rates --autopilot px4|ardupilot``: the law flown in-process
through the simulated autopilot's attitude or rate loop (harness.Through, CascadeStage).

Measured on the paper scenario (configs/scenarios/paper_square.yaml, seed 0, motor_sta),
``mcopter-offboard simulate --config configs/paper_quad.yaml --scenario
configs/scenarios/paper_square.yaml --out DIR --output O [--autopilot A]``: position RMSE
3.13 mm straight to the rotors; PX4 attitude 22.00 mm, PX4 rates 23.04 mm, ArduPilot rates
53.78 mm (ArduPilot's attitude P 4.5 in the rates form against PX4's 6.5 / 6.5 / 2.8).
"""

from __future__ import annotations

import numpy as np
import pytest

from mcopter_offboard.cli import main
from mcopter_offboard.config import ScenarioConfig
from mcopter_offboard.harness import Through, run_closed_loop
from mcopter_offboard.metrics import compute_metrics

VEHICLE = "configs/paper_quad.yaml"
PAPER = "configs/scenarios/paper_square.yaml"


@pytest.fixture(scope="module")
def direct_rmse_m():
    return compute_metrics(run_closed_loop(VEHICLE, PAPER, "motor_sta")).rmse_position_m


@pytest.mark.parametrize(
    ("output", "autopilot", "rmse_max_m"),
    [("attitude", "px4", 0.030), ("rates", "px4", 0.030), ("rates", "ardupilot", 0.075)],
)
def test_paper_square_through_an_autopilot_output_lands_on_its_rmse(
    output, autopilot, rmse_max_m, direct_rmse_m
):
    """The whole square flown, no crash, the RMSE within its measured value plus ~35 %;
    and worse than the law straight on the rotors (the autopilot's loops add their lag)."""
    log = run_closed_loop(VEHICLE, PAPER, "motor_sta", through=Through(output, autopilot))
    m = compute_metrics(log)
    assert not log.crashed
    assert log.through == f"{autopilot} {output}"
    assert m.rmse_position_m < rmse_max_m
    assert m.rmse_position_m > 3.0 * direct_rmse_m


def test_attitude_output_holds_hover_against_a_step_disturbance():
    """Hover at 1 m, a 0.5 m/s^2 aerodynamic step along x at t = 1 s, through PX4's attitude
    loop: the position error stays below 25 mm (measured 17.2 mm, the steady offset the
    attitude form leaves; straight to the rotors the law returns to 0.000 mm)."""
    sc = ScenarioConfig.model_validate(
        {
            "name": "hover_step",
            "duration_s": 8.0,
            "initial": {"position_m": [0.0, 0.0, 1.0]},
            "trajectory": {"kind": "hover", "position_m": [0.0, 0.0, 1.0]},
            "disturbances": {
                "acceleration_enu": {"steps": [{"t_s": 1.0, "amplitude_m_s2": [0.5, 0.0, 0.0]}]}
            },
        }
    )
    log = run_closed_loop(VEHICLE, sc, "motor_sta", through=Through("attitude"))
    err = np.linalg.norm(log.true_p_enu - log.ref_p_enu, axis=1)
    assert err[log.t_s < 1.0].max() < 5e-4  # undisturbed: the start's transient, 0.24 mm
    assert err.max() < 0.025
    assert err[log.t_s >= 5.0].max() > 0.010  # the offset is real: the law does not null it


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--output", "thrust_torque"], "--output: 'thrust_torque' is not one of attitude, rates"),
        (["--output", "rates", "--autopilot", "inav"], "--autopilot: 'inav' is not one of px4"),
        (["--autopilot", "px4"], "--autopilot: needs --output attitude | rates"),
    ],
)
def test_bad_output_or_autopilot_is_one_error_line_and_exit_2(args, message, tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["simulate", "--config", VEHICLE, "--scenario", PAPER, "--out", str(out), *args])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and message in err[0]
    assert not out.exists()  # refused before anything is flown or written
