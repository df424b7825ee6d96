"""Controllers by name: ``name -> factory(vehicle_file) -> Controller``.

Every factory builds a fresh controller (its own state, reset) from a loaded vehicle YAML
(:class:`~mcopter_offboard.config.VehicleFile`): the vehicle parameters and the gains of
its ``controller`` section. Used by the harness, the ``simulate`` command and the benches.
"""

from __future__ import annotations

from collections.abc import Callable

from ..config import VehicleFile
from .allocation import Allocator
from .interface import Controller
from .pid import PIDController
from .se3 import SE3Controller

Factory = Callable[[VehicleFile], Controller]


def _se3(vf: VehicleFile) -> Controller:
    return SE3Controller(vf.vehicle, vf.controller.se3, Allocator(vf.vehicle))


def _pid(vf: VehicleFile) -> Controller:
    return PIDController(vf.vehicle, vf.controller.pid, Allocator(vf.vehicle))


CONTROLLERS: dict[str, Factory] = {
    "se3": _se3,
    "pid": _pid,
}


def controller_names() -> tuple[str, ...]:
    """The registered names, in registration order."""
    return tuple(CONTROLLERS)


def make_controller(name: str, vehicle_file: VehicleFile) -> Controller:
    """A new controller ``name`` for ``vehicle_file``; KeyError lists the known names."""
    try:
        factory = CONTROLLERS[name]
    except KeyError:
        known = ", ".join(CONTROLLERS)
        raise KeyError(f"unknown controller {name!r} (known: {known})") from None
    return factory(vehicle_file)
