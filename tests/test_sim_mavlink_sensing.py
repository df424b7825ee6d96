"""``mcopter-sim`` in MAVLink mode reports what the scenario's sensor model delivers
(sim/sensors.py), and its ODOMETRY, the estimator's output, is fresh in every control period
whatever the sample rates (a lockstep client steps on fresh state). In-process (no sockets),
simulated time only."""

from __future__ import annotations

import itertools
import os

import numpy as np
import pytest

os.environ["MAVLINK20"] = "1"

from test_sim_mavlink_core import Link, of  # the core tests' client

from mcopter_offboard.config import load_scenario, load_vehicle_file
from mcopter_sim.mavlink import VehicleCore
from mcopter_sim.mavlink.dialect import mavlink as M

MSG_INTERVAL = 511


@pytest.fixture(scope="module")
def mild_on_ground() -> list:
    """2 s of 4 ms ODOMETRY of the paper quad resting on the ground at the origin, the
    sensors of configs/scenarios/sensing_mild.yaml (position 50 Hz, attitude 250 Hz)."""
    sc = load_scenario("configs/scenarios/sensing_mild.yaml")
    initial = sc.initial.model_copy(update={"position_m": (0.0, 0.0, 0.0), "on_ground": True})
    sc = sc.model_copy(update={"initial": initial})
    vehicle = load_vehicle_file("configs/paper_quad.yaml").vehicle
    link = Link(VehicleCore(vehicle, sc, seed=3))
    assert link.ack(MSG_INTERVAL, M.MAVLINK_MSG_ID_ODOMETRY, 4000)[0].result == 0
    assert link.core.plant.landed
    return [m for m in of(link.run(2.0), "ODOMETRY") if m.time_usec >= 100_000]


def test_odometry_is_fresh_every_period_while_its_position_holds(mild_on_ground) -> None:
    """Stamps 4 ms apart (one fresh ODOMETRY per lockstep period) although a position sample
    arrives every 20 ms only: 1.9 s hold 95 distinct positions (+-1 for the 1 ms jitter)
    and one attitude per message (250 Hz)."""
    odo = mild_on_ground
    steps = {b.time_usec - a.time_usec for a, b in itertools.pairwise(odo)}
    assert steps == {4000}
    assert len(odo) == 476  # 0.1 s to 2.0 s, both ends
    positions = {(m.x, m.y, m.z) for m in odo}
    assert 94 <= len(positions) <= 96
    attitudes = {tuple(m.q) for m in odo}
    assert len(attitudes) >= 470


def test_odometry_carries_the_sensor_noise_not_the_truth(mild_on_ground) -> None:
    """The vehicle rests at the origin (truth 0): the reported position has the sensing_mild
    errors (white 2 mm + Gauss-Markov 3 mm per axis, 3.6 mm in all) and the reported pose
    variance is the white sigma squared."""
    p = np.array([(m.x, m.y, m.z) for m in mild_on_ground])
    err = np.sqrt(np.mean(np.sum(p**2, axis=1)))
    assert 1e-3 < err < 20e-3, err
    assert np.std(p[:, 0]) > 0.5e-3
    assert mild_on_ground[0].pose_covariance[0] == pytest.approx(0.002**2)
