"""The simulated vehicle's MAVLink 2 endpoint (PX4 or ArduPilot personality).

:class:`VehicleCore` is the step-driven vehicle (bytes in, frames out, no sockets);
:class:`SimServer` runs it behind a pymavlink connection in real time or lockstep.
See docs/mavlink_sim.md for the messages, frames, parameters and the lockstep rule.
"""

from .core import Counters, VehicleCore
from .server import SimServer
from .telemetry import GeoOrigin

__all__ = ["Counters", "GeoOrigin", "SimServer", "VehicleCore"]
