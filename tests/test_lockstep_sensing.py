"""The law designed for real sensing (configs/paper_quad_sensing.yaml) flown by ``fly`` over
loopback MAVLink against ``mcopter-sim --lockstep`` on the sensing family's mild scenario
(configs/scenarios/sensing_mild.yaml: 50 Hz position, 250 Hz attitude, 5 ms latency, noise
with Gauss-Markov and bias terms, 20 ms motor lag), once with ``--output attitude`` and once
with ``--output rates`` (the simulated PX4's attitude / rate loops close the inner loop):
no divergence, with the numbers (docs/results.md, "Over MAVLink (lockstep)").

Load-proof: in lockstep the vehicle waits for each setpoint; the simulator's lockstep timeout
(4 s) and the mission's wall-clock monitors (state age 2 s, link latency 2 s) are raised above
the stalls of a loaded machine, so only the flight is judged, never the machine's speed."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from mcopter_offboard.commands import demo
from mcopter_offboard.config import load_scenario, load_vehicle_file
from mcopter_offboard.config.mission import load_mission

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs/paper_quad_sensing.yaml"
SCENARIO = ROOT / "configs/scenarios/sensing_mild.yaml"
START_S = 8.0  # vehicle time of the trajectory start (set-up and take-off take about 6 s)
SIM_ARGS = ("--seed", "0", "--lockstep-timeout", "4.0")
#: Bounds with margin over the measured lockstep flights (docs/results.md, seeds 0-2 in both
#: outputs: RMSE 10.6-11.2 mm, largest error after the +30 % mass step 27.0-30.5 mm, the
#: law's allocation never saturated): RMSE [m], largest error after the step [m], saturated
#: fraction.
RMSE_BOUND_M = 0.020
MAX_AFTER_BOUND_M = 0.050
SATURATED_BOUND = 0.02


def load_proof_mission() -> object:
    mission = demo.lockstep_mission(load_mission(demo.MISSION))
    safety = mission.safety.model_copy(
        update={"max_state_age_s": 2.0, "max_link_latency_s": 2.0, "link_timeout_s": 3.0}
    )
    return mission.model_copy(update={"safety": safety})


@pytest.mark.parametrize("output", ["attitude", "rates"])
def test_sensing_law_flies_sensing_mild_in_lockstep(output: str, tmp_path: Path) -> None:
    scenario_file = demo.write_mavlink_scenario(
        load_scenario(SCENARIO), START_S, tmp_path / "scenario.yaml"
    )
    row = demo.fly_once(
        output,
        "motor_sta",
        load_vehicle_file(CONFIG),
        load_proof_mission(),
        scenario_file,
        argparse.Namespace(personality="px4", start=START_S),
        tmp_path,
        figures=False,
        sim_args=SIM_ARGS,
    )
    assert row["exit_code"] == 0 and row["outcome"] == "landed", row.get("message")
    m = row["metrics"]
    assert not m["crashed"]
    assert m["rmse_position_m"] < RMSE_BOUND_M, m
    assert m["max_error_after_perturbation_m"] < MAX_AFTER_BOUND_M, m
    assert m["saturation_fraction"] <= SATURATED_BOUND, m
    assert row["sim_s"] > 28.0  # 8 s + the 20 s square + landing, on the vehicle clock
