"""mcopter_sim: quadrotor plant simulator and MAVLink vehicle endpoint.

Independent of the controller: it uses plain rotation matrices / quaternions and numpy,
and depends only on ``mcopter_offboard.config`` (schema) and ``mcopter_offboard.frames``.

Plant (world ENU, body FLU, SI): :class:`~mcopter_sim.plant.Plant` (one vehicle, RK4 on
floats), :class:`~mcopter_sim.batch.BatchPlant` (N vehicles, the same RK4 on arrays),
:class:`~mcopter_sim.sensors.SensorModel`, :func:`~mcopter_sim.simulate.simulate`.
See docs/simulator.md.
"""

from .batch import BatchPlant, BatchState
from .plant import Plant
from .rotors import RotorSet
from .sensors import Measurement, SensorModel
from .simulate import SimLog, simulate
from .state import RigidBodyState

__all__ = [
    "BatchPlant",
    "BatchState",
    "Measurement",
    "Plant",
    "RigidBodyState",
    "RotorSet",
    "SensorModel",
    "SimLog",
    "simulate",
]
