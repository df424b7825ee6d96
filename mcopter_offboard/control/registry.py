"""Controllers by name: ``name -> factory(vehicle_file) -> Controller``.

Every factory builds a fresh controller (its own state, reset) from a loaded vehicle YAML
(:class:`~mcopter_offboard.config.VehicleFile`): the vehicle parameters and the gains of
its ``controller`` section. Used by the harness, the ``simulate`` and ``fly`` commands and
the benches. :func:`make_batch_controller` builds N members of one at once, one per vehicle
file (the fleets of ``montecarlo`` and ``tune``).

- ``motor_sta``: the paper's law; ``motor_sta_<ablation>`` for each of
  :data:`~mcopter_offboard.config.gains.ABLATIONS` one switch changed
  (``motor_sta_no_estimator``: ``estimator.enabled: false``, ``motor_sta_linear``:
  ``twisting: linear``, ``motor_sta_world_origin``, ``motor_sta_no_predictor``,
  ``motor_sta_explicit``, ``motor_sta_no_command_filter``);
- ``se3``, ``pid``: the baselines with the YAML gains, on the law's linearised poles;
- ``se3_realistic``, ``pid_realistic``: the baselines at the bandwidth that suits the
  realistic twin best (:data:`~mcopter_offboard.config.baseline_gains.REALISTIC_SE3_BANDWIDTH`;
  at the law's bandwidth they are unstable there, docs/results.md).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from ..config import VehicleFile
from ..config.baseline_gains import (
    REALISTIC_PID_BANDWIDTH,
    REALISTIC_SE3_BANDWIDTH,
    pid_gains_for_bandwidth,
    se3_gains_for_bandwidth,
)
from ..config.gains import ABLATIONS
from .allocation import Allocator
from .interface import BatchController, Controller
from .motor_sta import MotorSTAController, batch_motor_sta
from .pid import PIDController, batch_pid
from .se3 import SE3Controller, batch_se3

Factory = Callable[[VehicleFile], Controller]
BatchFactory = Callable[[Sequence[VehicleFile]], BatchController]


def _motor_sta(vf: VehicleFile) -> Controller:
    return MotorSTAController.from_config(vf.vehicle, vf.controller)


def _ablation(kind: str) -> Factory:
    def make(vf: VehicleFile) -> Controller:
        gains = vf.controller.motor_sta.ablation(kind)  # type: ignore[arg-type]
        law = MotorSTAController(vf.vehicle, gains, vf.controller.rate_hz)
        law.name = f"motor_sta_{kind}"
        return law

    return make


def _batch_motor_sta(kind: str | None) -> BatchFactory:
    def make(vfs: Sequence[VehicleFile]) -> BatchController:
        gains = [vf.controller.motor_sta for vf in vfs]
        if kind is not None:
            gains = [g.ablation(kind) for g in gains]  # type: ignore[arg-type]
        return batch_motor_sta(
            "motor_sta" if kind is None else f"motor_sta_{kind}",
            [vf.vehicle for vf in vfs],
            gains,
            [vf.controller.rate_hz for vf in vfs],
        )

    return make


def _se3(vf: VehicleFile) -> Controller:
    return SE3Controller(vf.vehicle, vf.controller.se3, Allocator(vf.vehicle))


def _pid(vf: VehicleFile) -> Controller:
    return PIDController(vf.vehicle, vf.controller.pid, Allocator(vf.vehicle))


def _se3_realistic(vf: VehicleFile) -> Controller:
    gains = se3_gains_for_bandwidth(*REALISTIC_SE3_BANDWIDTH)
    ctrl = SE3Controller(vf.vehicle, gains, Allocator(vf.vehicle))
    ctrl.name = "se3_realistic"
    return ctrl


def _pid_realistic(vf: VehicleFile) -> Controller:
    gains = pid_gains_for_bandwidth(*REALISTIC_PID_BANDWIDTH)
    ctrl = PIDController(vf.vehicle, gains, Allocator(vf.vehicle))
    ctrl.name = "pid_realistic"
    return ctrl


#: The ablations registered right after motor_sta (the others follow the baselines).
_FIRST = ("no_estimator", "linear")

CONTROLLERS: dict[str, Factory] = {
    "motor_sta": _motor_sta,
    "motor_sta_no_estimator": _ablation("no_estimator"),
    "motor_sta_linear": _ablation("linear"),
    "se3": _se3,
    "pid": _pid,
    "se3_realistic": _se3_realistic,
    "pid_realistic": _pid_realistic,
    **{f"motor_sta_{kind}": _ablation(kind) for kind in ABLATIONS if kind not in _FIRST},
}


def _batch_baseline(name: str) -> BatchFactory:
    """se3 / pid with each file's gains, or ``*_realistic`` with the realistic bandwidth."""
    pid = name.startswith("pid")
    make = batch_pid if pid else batch_se3
    realistic: object = None
    if name.endswith("_realistic"):
        realistic = (
            pid_gains_for_bandwidth(*REALISTIC_PID_BANDWIDTH)
            if pid
            else se3_gains_for_bandwidth(*REALISTIC_SE3_BANDWIDTH)
        )

    def build(vfs: Sequence[VehicleFile]) -> BatchController:
        gains = [realistic or (vf.controller.pid if pid else vf.controller.se3) for vf in vfs]
        return make(name, [vf.vehicle for vf in vfs], gains)

    return build


BATCH_CONTROLLERS: dict[str, BatchFactory] = {
    "motor_sta": _batch_motor_sta(None),
    "motor_sta_no_estimator": _batch_motor_sta("no_estimator"),
    "motor_sta_linear": _batch_motor_sta("linear"),
    **{name: _batch_baseline(name) for name in ("se3", "pid", "se3_realistic", "pid_realistic")},
    **{f"motor_sta_{kind}": _batch_motor_sta(kind) for kind in ABLATIONS if kind not in _FIRST},
}


def controller_names() -> tuple[str, ...]:
    """The registered names, in registration order."""
    return tuple(CONTROLLERS)


def unknown_controller(name: str) -> str | None:
    """Why ``name`` is not a controller, listing the known ones (None: it is one)."""
    if name in CONTROLLERS:
        return None
    return f"unknown controller {name!r} (known: {', '.join(CONTROLLERS)})"


def make_controller(
    name: str, vehicle_file: VehicleFile, rate_hz: float | None = None
) -> Controller:
    """A new controller ``name`` for ``vehicle_file``; KeyError lists the known names.

    ``rate_hz`` [Hz] replaces the file's ``controller.rate_hz`` (a loop run at another rate,
    ``fly --rate`` or a scenario's ``controller_rate_hz``)."""
    if (unknown := unknown_controller(name)) is not None:
        raise KeyError(unknown)
    return CONTROLLERS[name](_at_rate(vehicle_file, rate_hz))


def make_batch_controller(
    name: str, vehicle_files: Sequence[VehicleFile], rate_hz: float | None = None
) -> BatchController:
    """N members of controller ``name``, one per vehicle file (each its own gains and
    nominal vehicle); member k equals ``make_controller(name, vehicle_files[k], rate_hz)``
    to round-off. KeyError lists the known names; ValueError if the members cannot share
    one batch (different rotor counts, or law structure: twisting kind, estimator)."""
    if (unknown := unknown_controller(name)) is not None:
        raise KeyError(unknown)
    vfs = [_at_rate(vf, rate_hz) for vf in vehicle_files]
    if not vfs:
        raise ValueError("a batch needs at least one vehicle file")
    return BATCH_CONTROLLERS[name](vfs)


def _at_rate(vehicle_file: VehicleFile, rate_hz: float | None) -> VehicleFile:
    """``vehicle_file`` with ``controller.rate_hz`` replaced (None: as it is)."""
    if rate_hz is None:
        return vehicle_file
    controller = vehicle_file.controller.model_copy(update={"rate_hz": float(rate_hz)})
    return vehicle_file.model_copy(update={"controller": controller})
