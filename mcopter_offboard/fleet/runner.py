"""The batched closed loop: N members fly one scenario at once, each its own draw.

Member i is the flight :func:`mcopter_offboard.harness.run_closed_loop` makes of the
controller built from ``vehicle_files[i]`` on the plant ``draws[i]`` perturbs
(:meth:`Draw.plant_vehicle`, :meth:`Draw.plant_scenario`) with seed ``draws[i].seed``, in
one process on arrays: :class:`~mcopter_sim.batch.BatchPlant`,
:class:`~mcopter_sim.sensors.BatchSensorModel` and the registry's batched controller. The
loop is the harness's: at each controller instant t_k the latest delivered position and
attitude of each member make its state; a member's controller starts at the first instant
both have arrived (before that its initial rotor speeds are held; the batched controller's
``active`` mask keeps its law state initial); the rotor speeds are held
over the instant's physics steps, the sensors polled after each.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..config import ScenarioConfig, VehicleConfig, VehicleFile
from ..control.interface import BatchVehicleState, Reference
from ..control.registry import make_batch_controller
from ..metrics import Metrics
from ..trajectory import make_trajectory
from .draw import Draw
from .metrics import FleetMetrics

#: ``progress(flight_seconds)``: called with the flight time flown since the last call,
#: summed over the members [s].
Progress = Callable[[float], None]


@dataclass(frozen=True, slots=True)
class RunResult:
    """One member's flight: its draw, its metrics, ``diverged`` (the law went non-finite or
    the position error exceeded :data:`~.metrics.DIVERGED_M`), ``failed`` (crashed or
    diverged)."""

    controller: str
    draw: Draw
    metrics: Metrics
    diverged: bool

    @property
    def failed(self) -> bool:
        return self.metrics.crashed or self.diverged


#: glibc mallopt parameters: M_TRIM_THRESHOLD, M_MMAP_THRESHOLD.
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3


def keep_freed_memory() -> None:
    """Ask glibc to keep freed blocks up to 16 MiB in the heap instead of returning them to
    the kernel (mallopt): a batch's (17, N) temporaries of ~136 kB are otherwise fresh
    mmaps, re-faulted page by page at every RK4 stage; the plant steps 15-25 % faster at
    N = 1000. Process-wide and harmless (memory is reused, not leaked); a no-op off glibc."""
    import ctypes
    import ctypes.util

    name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(name or "libc.so.6")
        libc.mallopt(_M_MMAP_THRESHOLD, 1 << 24)
        libc.mallopt(_M_TRIM_THRESHOLD, 1 << 26)
    except (OSError, AttributeError):
        return


class _Feed:
    """The latest delivered sample of each kind per member (N rows)."""

    def __init__(self, n: int) -> None:
        self.p = np.zeros((n, 3))
        self.v = np.zeros((n, 3))
        self.q = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
        self.w = np.zeros((n, 3))
        self.has = {"position": np.zeros(n, bool), "attitude": np.zeros(n, bool)}

    def take(self, deliveries: Sequence) -> None:
        for m in deliveries:
            rows = m.members
            a, b = (self.p, self.v) if m.kind == "position" else (self.q, self.w)
            a[rows] = m.a[rows]
            b[rows] = m.b[rows]
            self.has[m.kind] |= rows

    @property
    def ready(self) -> np.ndarray:
        return self.has["position"] & self.has["attitude"]


def _plant(
    vehicle_files: Sequence[VehicleFile], scenario: ScenarioConfig, draws: Sequence[Draw]
) -> tuple[Any, Any]:
    from mcopter_sim.batch import BatchPlant
    from mcopter_sim.plant import initial_state
    from mcopter_sim.sensors import BatchSensorModel

    # members with equal draws share one object (the plant builds its parameters once each)
    vehicle_of: dict[tuple, VehicleConfig] = {}
    scenario_of: dict[tuple, ScenarioConfig] = {}
    vehicles, scenarios = [], []
    for vf, d in zip(vehicle_files, draws, strict=True):
        key = (id(vf.vehicle), d.mass_scale, d.inertia_scale, d.thrust_coefficient_scale)
        key += (d.drag_coefficient_scale, d.motor_time_constant_scale)
        if key not in vehicle_of:
            vehicle_of[key] = d.plant_vehicle(vf.vehicle, scenario)
        vehicles.append(vehicle_of[key])
        key = (d.sensor_noise_scale, d.sensor_latency_scale, d.initial_offset_m)
        if key not in scenario_of:
            scenario_of[key] = d.plant_scenario(scenario)
        scenarios.append(scenario_of[key])
    seeds = [d.seed for d in draws]
    start_of: dict[tuple[int, int], Any] = {}
    for v, sc in zip(vehicles, scenarios, strict=True):
        start_of.setdefault((id(v), id(sc)), initial_state(v, sc))
    starts = [start_of[id(v), id(sc)] for v, sc in zip(vehicles, scenarios, strict=True)]
    plant = BatchPlant(vehicles, scenarios[0], seeds=seeds, initial=starts)
    sensors = BatchSensorModel(
        [s.sensors for s in scenarios], seeds, kinds=("position", "attitude")
    )
    return plant, sensors


class _Group:
    """The members flown by one controller name, one batched controller. A member's
    controller starts at the first instant both its kinds have arrived (as the harness's);
    until then it holds its initial rotor speeds and its law state stays initial."""

    def __init__(
        self,
        name: str,
        idx: np.ndarray,
        vehicle_files: Sequence[VehicleFile],
        rate_hz: float | None,
    ) -> None:
        self.idx = idx
        self.ctrl = make_batch_controller(name, [vehicle_files[i] for i in idx], rate_hz)
        self.ctrl.reset()
        self._started = np.zeros(idx.size, bool)
        self._all = False

    def step(
        self, t_s: float, feed: _Feed, ref: Reference, cmd: np.ndarray, sat: np.ndarray
    ) -> None:
        """Step the group's controller (its started members); write their rows."""
        i = self.idx
        if not self._all:
            self._started |= feed.ready[i]
            self._all = bool(self._started.all())
            if not self._started.any():
                return
        active = None if self._all else self._started
        state = BatchVehicleState(t_s, feed.p[i], feed.v[i], feed.q[i], feed.w[i])
        sp = self.ctrl.update(state, ref, active)
        if active is None:
            cmd[i] = sp.rotor_speeds_rad_s
            sat[i] = sp.saturated
        else:
            cmd[i[active]] = sp.rotor_speeds_rad_s[active]
            sat[i[active]] = sp.saturated[active]


def _groups(
    names: Sequence[str], vehicle_files: Sequence[VehicleFile], rate_hz: float | None
) -> list[_Group]:
    """One batched controller per controller name; where its members cannot share one
    (the law's structure differs between their files: ValueError), one per vehicle file."""
    out = []
    for name in dict.fromkeys(names):
        idx = np.flatnonzero([m == name for m in names])
        try:
            out.append(_Group(name, idx, vehicle_files, rate_hz))
        except ValueError:
            files = [id(vehicle_files[i]) for i in idx]
            for key in dict.fromkeys(files):
                sub = idx[[f == key for f in files]]
                out.append(_Group(name, sub, vehicle_files, rate_hz))
    return out


def fly_fleet(
    controller: str | Sequence[str],
    vehicle_files: Sequence[VehicleFile],
    scenario: ScenarioConfig,
    draws: Sequence[Draw],
    *,
    progress: Progress | None = None,
    rate_hz: float | None = None,
) -> list[RunResult]:
    """Fly member i = (``controller[i]``, ``vehicle_files[i]``, ``draws[i]``) for every i in
    one batch (one plant for all; one batched controller per distinct name, or per name and
    vehicle file where the files' laws differ in structure).

    ``controller`` a registry name for every member, or one name per member; the members'
    controllers are built for ``rate_hz`` (None: their files' ``controller.rate_hz``, as
    ``run_closed_loop`` does; ``simulate`` passes the scenario's) and stepped at the
    scenario's ``controller_rate_hz``. A member's fault (crash, divergence) is a result,
    never an exception.
    """
    n = len(draws)
    names = [controller] * n if isinstance(controller, str) else list(controller)
    if len(vehicle_files) != n or len(names) != n or n == 0:
        raise ValueError(
            f"{len(names)} controllers, {len(vehicle_files)} vehicle files, {n} draws: "
            "need one each per member (>= 1)"
        )
    keep_freed_memory()
    plant, sensors = _plant(vehicle_files, scenario, draws)
    groups = _groups(names, vehicle_files, rate_hz)
    trajectory = make_trajectory(scenario.trajectory)
    substeps = scenario.steps_per_control
    n_ticks = round(scenario.duration_s * scenario.controller_rate_hz)
    y = plant.y

    def truth(kind: str) -> tuple[np.ndarray, np.ndarray]:
        if kind == "position":
            return y[0:3].T, y[3:6].T
        return y[6:10].T, y[10:13].T

    feed = _Feed(n)
    metrics = FleetMetrics(n)
    cmd = plant.state.omega_rad_s
    feed.take(sensors.poll(plant.t_s, truth))
    per_second = round(scenario.controller_rate_hz)
    for k in range(n_ticks):
        t = plant.t_s
        ref = trajectory.reference(t)
        sat = np.zeros(n, bool)
        for g in groups:
            g.step(t, feed, ref, cmd, sat)
        metrics.add(t, y[0:3].T, y[6:10].T, ref.p_enu, ref.yaw_rad, cmd, sat)
        for _ in range(substeps):
            plant.step(cmd)
            y = plant.y
            feed.take(sensors.poll(plant.t_s, truth))
        if progress is not None and (k + 1) % per_second == 0:
            progress(n * per_second / scenario.controller_rate_hz)
    diverged = metrics.diverged()
    ctrl_names = list(names)
    for g in groups:
        diverged[g.idx] |= g.ctrl.diverged()
        for i in g.idx:
            ctrl_names[i] = g.ctrl.name
    results = metrics.finish(plant.crashed)
    return [RunResult(ctrl_names[i], draws[i], results[i], bool(diverged[i])) for i in range(n)]
