"""``simulate --output attitude|rates --autopilot px4|ardupilot``: the law flown in-process
through the simulated autopilot's attitude or rate loop (harness.Through, CascadeStage).

Measured on the paper scenario (configs/scenarios/paper_square.yaml, seed 0, motor_sta),
``mcopter-offboard simulate --config configs/paper_quad.yaml --scenario
configs/scenarios/paper_square.yaml --out DIR --output O [--autopilot A]``, position RMSE:
straight to the rotors 3.13 mm; with the vehicle file's ``autopilot:`` section (attitude
form led, rates form's own 20 / 20 / 3 1/s attitude loop) PX4 attitude 3.10 mm, PX4 rates
3.09 mm, ArduPilot rates 3.10 mm, as fly flies it over loopback MAVLink against
mcopter-sim (docs/offboard.md: attitude (lead) 3.10 mm, rates 3.09 mm). With the
autopilot's own attitude gains and no lead: 22.00 / 23.04 / 53.78 mm (ArduPilot's
ATC_ANG_*_P 4.5 against PX4's MC_*_P 6.5 / 6.5 / 2.8 in the rates form).
"""

from __future__ import annotations

import numpy as np
import pytest

from mcopter_offboard.cli import main
from mcopter_offboard.config import ScenarioConfig, load_vehicle_file
from mcopter_offboard.config.autopilot import AutopilotInterfaceConfig
from mcopter_offboard.harness import Through, run_closed_loop
from mcopter_offboard.metrics import compute_metrics

VEHICLE = "configs/paper_quad.yaml"
PAPER = "configs/scenarios/paper_square.yaml"
#: what fly measured over loopback MAVLink against mcopter-sim (docs/offboard.md) [m]
MAVLINK_RMSE_M = {"attitude": 0.00310, "rates": 0.00309}


@pytest.fixture(scope="module")
def direct_rmse_m():
    return compute_metrics(run_closed_loop(VEHICLE, PAPER, "motor_sta")).rmse_position_m


def _rmse_m(vehicle, output: str, autopilot: str) -> float:
    log = run_closed_loop(vehicle, PAPER, "motor_sta", through=Through(output, autopilot))
    assert not log.crashed
    assert log.through == f"{autopilot} {output}"
    return compute_metrics(log).rmse_position_m


@pytest.mark.parametrize(
    ("output", "autopilot"), [("attitude", "px4"), ("rates", "px4"), ("rates", "ardupilot")]
)
def test_paper_square_through_an_output_tracks_as_over_mavlink(output, autopilot, direct_rmse_m):
    """The vehicle file's autopilot section (lead, 20 1/s rates loop): the in-process RMSE
    is fly's over MAVLink to 0.2 mm, and within the MAVLink test's bound of in-process
    (tests/test_offboard_sitl.py: 1.1 x + 0.5 mm)."""
    rmse = _rmse_m(VEHICLE, output, autopilot)
    assert rmse == pytest.approx(MAVLINK_RMSE_M[output], abs=0.0002)
    assert rmse <= 1.1 * direct_rmse_m + 0.0005


@pytest.mark.parametrize(
    ("output", "autopilot", "rmse_max_m"),
    [("attitude", "px4", 0.030), ("rates", "px4", 0.030), ("rates", "ardupilot", 0.075)],
)
def test_paper_square_through_the_autopilots_own_attitude_loop_lags(
    output, autopilot, rmse_max_m, direct_rmse_m
):
    """No lead and the autopilot's own attitude P gains: the cascade's lag is in the loop,
    7-17 x the RMSE straight to the rotors (measured 22.00 / 23.04 / 53.78 mm)."""
    plain = load_vehicle_file(VEHICLE).model_copy(update={"autopilot": AutopilotInterfaceConfig()})
    rmse = _rmse_m(plain, output, autopilot)
    assert 5.0 * direct_rmse_m < rmse < rmse_max_m


def test_attitude_output_holds_hover_against_a_step_disturbance():
    """Hover at 1 m, a 0.5 m/s^2 aerodynamic step along x at t = 1 s, through PX4's attitude
    loop (the vehicle file's lead): the error peaks below 8 mm (measured 5.82 mm; 6.79 mm
    straight to the rotors) and is back under 0.05 mm after 5 s (measured 0.002 mm)."""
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
    assert err[log.t_s < 1.0].max() < 5e-4  # undisturbed: only the start's transient
    assert 0.001 < err.max() < 0.008
    assert err[log.t_s >= 5.0].max() < 5e-5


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
