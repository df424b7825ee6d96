"""Fixtures shared by the test modules."""

from __future__ import annotations

from pathlib import Path

import pytest

from mcopter_offboard.config import VehicleConfig, load_vehicle_file

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def quad() -> VehicleConfig:
    """The paper's quadrotor (Table 1), from configs/paper_quad.yaml."""
    return load_vehicle_file(ROOT / "configs/paper_quad.yaml").vehicle
