"""Closed loop in one process: a controller flies the simulated plant through a scenario.

The simulator's one small simulate loop (:func:`mcopter_sim.simulate.simulate`, as
RotorPy's) with the controller as its policy. At each controller instant t_k = k / f_c:

1. the measurements the scenario's sensor model delivered since t_(k-1) (it is polled at
   every physics step, so sample times and latencies are exact to the physics step); the
   latest of each kind (position + velocity, attitude + body rates) makes the
   :class:`VehicleState` (stamped t_k);
2. the trajectory gives the :class:`Reference` at t_k; the controller returns a
   :class:`Setpoint` (before both kinds have arrived, the initial rotor speeds are held);
3. the plant integrates ``physics_rate / controller_rate`` RK4 steps holding the setpoint's
   rotor speeds (zero-order hold).

``through=Through(output, autopilot)`` (``simulate --output attitude|rates --autopilot
px4|ardupilot``) flies the law as a vehicle would: step 3 holds instead what the attitude
or rates output sends (the controller package's
:meth:`~.offboard.output.outputs.AttitudeOutput.command`, as ``fly --output`` builds its
SET_ATTITUDE_TARGET) and the simulator's autopilot cascade
(:class:`mcopter_sim.autopilot.stage.CascadeStage`, no MAVLink, no commander) turns it into
rotor speeds at every physics step, from the true state.

Everything is recorded at the controller instants in a :class:`FlightLog` (columns in
:data:`COLUMNS`, with units and frames). The harness joins ``control`` and ``mcopter_sim``;
``control`` itself never imports the simulator.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .config import ScenarioConfig, VehicleFile, load_scenario, load_vehicle_file
from .control.interface import Controller, Reference, Setpoint, VehicleState
from .logschema import (
    DIAG_PREFIX,
    REFERENCE_COLUMNS,
    SETPOINT_COLUMNS,
    diagnostic_leaves,
    reference_columns,
    setpoint_columns,
)
from .trajectory import make_trajectory

#: ``simulate --output``: the outputs a law can be flown through in-process
THROUGH_OUTPUTS = ("attitude", "rates")
#: ``simulate --autopilot``: whose cascade follows them (mcopter_sim's personalities)
THROUGH_AUTOPILOTS = ("px4", "ardupilot")


@dataclass(frozen=True, slots=True)
class Through:
    """Fly the law through an autopilot's ``output`` (attitude | rates) in-process, with
    the ``autopilot``'s (px4 | ardupilot) simulated cascade; ValueError on other values."""

    output: str
    autopilot: str = "px4"

    def __post_init__(self) -> None:
        for flag, value, allowed in (
            ("--output", self.output, THROUGH_OUTPUTS),
            ("--autopilot", self.autopilot, THROUGH_AUTOPILOTS),
        ):
            if value not in allowed:
                raise ValueError(f"{flag}: {value!r} is not one of {', '.join(allowed)}")

    @property
    def label(self) -> str:
        return f"{self.autopilot} {self.output}"


#: Recorded columns: name -> (shape per sample, unit, meaning and frame); the reference and
#: setpoint columns are the shared ones of :mod:`.logschema` (``fly`` writes them too).
COLUMNS: dict[str, tuple[str, str, str]] = {
    "t_s": ("()", "s", "controller instant t_k"),
    "true_p_enu": ("(3,)", "m", "true position, world ENU"),
    "true_v_enu": ("(3,)", "m/s", "true velocity, world ENU"),
    "true_q_enu_flu": ("(4,)", "-", "true attitude quaternion (w, x, y, z), body FLU -> ENU"),
    "true_w_flu": ("(3,)", "rad/s", "true body rates, body FLU"),
    "true_omega_rad_s": ("(n,)", "rad/s", "true rotor speeds"),
    "meas_p_enu": ("(3,)", "m", "measured position given to the controller (NaN: none yet)"),
    "meas_v_enu": ("(3,)", "m/s", "measured velocity, world ENU"),
    "meas_q_enu_flu": ("(4,)", "-", "measured attitude quaternion (w, x, y, z)"),
    "meas_w_flu": ("(3,)", "rad/s", "measured body rates, body FLU"),
    "meas_age_position_s": ("()", "s", "t_k minus the sample time of the position used"),
    "meas_age_attitude_s": ("()", "s", "t_k minus the sample time of the attitude used"),
    **REFERENCE_COLUMNS,
    **SETPOINT_COLUMNS,
    "active": ("()", "bool", "the controller ran (False: waiting for the first state)"),
    "dist_accel_enu_m_s2": ("(3,)", "m/s^2", "scenario's aerodynamic acceleration, world ENU"),
    "wind_enu_m_s": ("(3,)", "m/s", "wind over the last physics step, world ENU"),
    "mass_scale": ("()", "-", "plant mass / nominal mass (parameter events)"),
}


@dataclass(frozen=True)
class FlightLog:
    """One closed-loop flight, sampled at the controller instants (N samples).

    Array attributes are the :data:`COLUMNS` (read-only, first axis N); ``diagnostics``
    maps a controller's internal names to (N, ...) arrays. ``crashed`` / ``landed`` are the
    plant's flags at the end.
    """

    controller: str
    scenario: str
    vehicle: str
    seed: int
    controller_rate_hz: float
    physics_rate_hz: float
    crashed: bool
    landed: bool
    t_s: np.ndarray
    true_p_enu: np.ndarray
    true_v_enu: np.ndarray
    true_q_enu_flu: np.ndarray
    true_w_flu: np.ndarray
    true_omega_rad_s: np.ndarray
    meas_p_enu: np.ndarray
    meas_v_enu: np.ndarray
    meas_q_enu_flu: np.ndarray
    meas_w_flu: np.ndarray
    meas_age_position_s: np.ndarray
    meas_age_attitude_s: np.ndarray
    ref_p_enu: np.ndarray
    ref_v_enu: np.ndarray
    ref_a_enu: np.ndarray
    ref_j_enu: np.ndarray
    ref_yaw_rad: np.ndarray
    ref_yaw_rate_rad_s: np.ndarray
    cmd_rotor_speeds_rad_s: np.ndarray
    cmd_thrust_n: np.ndarray
    cmd_torque_flu_nm: np.ndarray
    cmd_q_enu_flu_d: np.ndarray
    cmd_w_flu_d: np.ndarray
    saturated: np.ndarray
    active: np.ndarray
    dist_accel_enu_m_s2: np.ndarray
    wind_enu_m_s: np.ndarray
    mass_scale: np.ndarray
    diagnostics: Mapping[str, np.ndarray] = field(default_factory=dict)
    #: the autopilot output flown through in-process ("px4 rates" ...; "": the rotors)
    through: str = ""

    @property
    def n_samples(self) -> int:
        return int(self.t_s.shape[0])

    def columns(self) -> dict[str, np.ndarray]:
        """Every column by name (``diag_*`` included), for ``np.savez``."""
        out = {name: getattr(self, name) for name in COLUMNS}
        out.update({DIAG_PREFIX + k: v for k, v in self.diagnostics.items()})
        return out

    def meta(self) -> dict[str, Any]:
        """The scalar facts of the flight (JSON-ready)."""
        return {
            "controller": self.controller,
            "scenario": self.scenario,
            "vehicle": self.vehicle,
            "seed": self.seed,
            "controller_rate_hz": self.controller_rate_hz,
            "physics_rate_hz": self.physics_rate_hz,
            "crashed": self.crashed,
            "landed": self.landed,
            "n_samples": self.n_samples,
            **({"through": self.through} if self.through else {}),
        }

    def save_npz(self, path: str | Path) -> Path:
        """Write every column (plus ``meta_*`` scalars) to a compressed ``.npz``."""
        path = Path(path)
        meta = {f"meta_{k}": np.asarray(v) for k, v in self.meta().items()}
        np.savez_compressed(path, **self.columns(), **meta)
        return path


class _Recorder:
    """Preallocated (N, ...) buffers filled one controller instant at a time."""

    def __init__(self, n: int, n_rotors: int) -> None:
        width = {"()": (), "(3,)": (3,), "(4,)": (4,), "(n,)": (n_rotors,)}
        self.buf: dict[str, np.ndarray] = {}
        for name, (shape, unit, _) in COLUMNS.items():
            dtype = bool if unit == "bool" else float
            fill = False if dtype is bool else math.nan
            self.buf[name] = np.full((n, *width[shape]), fill, dtype=dtype)
        self.diag: dict[str, list[Any]] = {}

    def diagnostics(self, k: int, value: object) -> None:
        """Record the numeric leaves of a controller's ``diagnostics()`` value at sample k."""
        for name, leaf in diagnostic_leaves(value):
            samples = self.diag.setdefault(name, [])
            if not samples or samples[0][1].shape == leaf.shape:
                samples.append((k, leaf))

    def finish(self, n: int) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
        diag = {}
        for name, samples in self.diag.items():
            arr = np.full((n, *samples[0][1].shape), math.nan)
            for k, v in samples:
                arr[k] = v
            diag[name] = arr
        for arr in (*self.buf.values(), *diag.values()):
            arr.flags.writeable = False
        return self.buf, diag


class _StateFeed:
    """The latest delivered measurement of each kind, assembled into a VehicleState."""

    def __init__(self) -> None:
        self.position: Any = None
        self.attitude: Any = None

    def take(self, measurements: Sequence[Any]) -> None:
        for m in measurements:
            if m.kind == "position":
                self.position = m
            elif m.kind == "attitude":
                self.attitude = m

    def state(self, t_s: float) -> VehicleState | None:
        pos, att = self.position, self.attitude
        if pos is None or att is None:
            return None
        return VehicleState(t_s, pos.p_enu, pos.v_enu, att.q_enu_flu, att.w_flu)


class _AutopilotLink:
    """The law's setpoint as the in-process autopilot receives it: the attitude or rates
    output's target (ENU / FLU, normalised thrust) as the simulator's AttitudeSetpoint.

    The output is configured by the function ``fly`` uses (``configured_attitude_output``):
    the vehicle file's ``autopilot:`` section (hover thrust, ``attitude_gain``,
    ``attitude_lead``), else what fly reads from the vehicle (its hover thrust parameter,
    its attitude P gains, ArduPilot's ATC_ACC_*_MAX for the rates form's deceleration),
    and the mission schema's default tilt and rate limits. Not
    applied in-process: the online hover-thrust correction and ``attitude_time_constant_s``
    (the simulator's thrust is exact; the law sees the reference at the sample time)."""

    def __init__(self, through: Through, vehicle_file: VehicleFile, stage: Any) -> None:
        from mcopter_sim.autopilot.setpoints import AttitudeSetpoint

        from .config.mission import SafetyConfig
        from .offboard.output.outputs import configured_attitude_output
        from .offboard.output.thrust import ThrustModel
        from .offboard.vehicle.autopilot import ARDUPILOT, PX4

        self._setpoint = AttitudeSetpoint
        vehicle, cfg = vehicle_file.vehicle, vehicle_file.autopilot
        personality = PX4 if through.autopilot == "px4" else ARDUPILOT
        params = stage.params  # what fly reads from the vehicle
        self.hover_norm = cfg.hover_thrust or params.get(personality.hover_thrust_param)
        limits = SafetyConfig.model_fields  # the mission defaults fly clips with
        self.output = configured_attitude_output(
            through.output,
            None,
            (0, 0),
            ThrustModel(vehicle.mass_kg * vehicle.gravity_m_s2 / self.hover_norm),
            interface=cfg,
            personality=personality,
            read_param=params.value,
            max_tilt_rad=math.radians(limits["max_tilt_deg"].default),
            max_rate_rad_s=limits["max_rate_rad_s"].default,
        )

    def target(self, sp: Setpoint, state: VehicleState) -> Any:
        """The autopilot's target for the law's setpoint at the measured ``state``."""
        return self._as_setpoint(self.output.command(sp, sp.demanded_thrust_n, state.q_enu_flu))

    def level_hold(self, yaw_enu_rad: float) -> Any:
        """Before the first state: level at ``yaw_enu_rad``, hover thrust (as fly holds)."""
        from .offboard.vehicle.state import level_attitude

        q = level_attitude(yaw_enu_rad)
        return self._as_setpoint(self.output.target(q, np.zeros(3), self.hover_norm, None))

    def _as_setpoint(self, sent: Any) -> Any:
        if self.output.mode == "attitude":
            return self._setpoint(tuple(sent.q_enu_flu.tolist()), thrust_norm=sent.thrust_norm)
        w = tuple(sent.w_flu.tolist())
        return self._setpoint(None, w_flu_rad_s=w, thrust_norm=sent.thrust_norm)


class _ControllerPolicy:
    """The simulate loop's policy: measurements -> state, reference, setpoint; records.
    It holds the setpoint's rotor speeds, or with ``link`` what the output sends."""

    def __init__(
        self,
        ctrl: Controller,
        sc: ScenarioConfig,
        plant: Any,
        rec: _Recorder,
        link: _AutopilotLink | None = None,
    ) -> None:
        self.ctrl, self.plant, self.rec, self.link = ctrl, plant, rec, link
        self.trajectory = make_trajectory(sc.trajectory)
        self.accel = sc.disturbances.acceleration_enu
        self.feed = _StateFeed()
        if link is None:
            self.hold: Any = np.array(plant.state.omega_rad_s)
        else:
            self.hold = link.level_hold(sc.initial.yaw_rad)
        self.k = 0

    def __call__(self, t_s: float, true_state: Any, inbox: Sequence[Any]) -> np.ndarray:
        self.feed.take(inbox)
        state = self.feed.state(t_s)
        ref = self.trajectory.reference(t_s)
        setpoint = self.ctrl.update(state, ref) if state is not None else None
        if setpoint is not None:
            if self.link is None:
                self.hold = setpoint.rotor_speeds_rad_s
            else:
                self.hold = self.link.target(setpoint, state)
            self.rec.diagnostics(self.k, self.ctrl.diagnostics())
        _record(self.rec.buf, self.k, t_s, self.plant, self.feed, state, ref, setpoint)
        self.rec.buf["dist_accel_enu_m_s2"][self.k] = self.accel.at(t_s)
        self.k += 1
        return self.hold


def _resolve_inputs(
    vehicle_file: VehicleFile | str | Path,
    scenario: ScenarioConfig | str | Path,
    controller: Controller | str,
) -> tuple[VehicleFile, ScenarioConfig, Controller]:
    vf = vehicle_file if isinstance(vehicle_file, VehicleFile) else load_vehicle_file(vehicle_file)
    sc = scenario if isinstance(scenario, ScenarioConfig) else load_scenario(scenario)
    if isinstance(controller, str):
        from .control.registry import make_controller

        controller = make_controller(controller, vf)
    return vf, sc, controller


def run_closed_loop(
    vehicle_file: VehicleFile | str | Path,
    scenario: ScenarioConfig | str | Path,
    controller: Controller | str,
    *,
    seed: int = 0,
    through: Through | None = None,
) -> FlightLog:
    """Fly ``scenario`` with ``controller`` (an object or a registry name) on the plant.

    ``vehicle_file`` and ``scenario`` are loaded objects or YAML paths; ``seed`` drives the
    turbulence and the sensor noise; ``through``: fly through an autopilot output (see the
    module docstring; None: the law's rotor speeds). The controller is reset first.
    Returns the log of ``round(duration * controller_rate)`` controller instants from t = 0.
    """
    from mcopter_sim.plant import Plant
    from mcopter_sim.sensors import SensorModel
    from mcopter_sim.simulate import simulate

    vf, sc, ctrl = _resolve_inputs(vehicle_file, scenario, controller)
    plant = Plant(vf.vehicle, sc, seed=seed)
    sensors = SensorModel(sc.sensors, seed=seed, kinds=("position", "attitude"))
    ctrl.reset()
    n = round(sc.duration_s * sc.controller_rate_hz)
    rec = _Recorder(n, vf.vehicle.n_rotors)
    stage = link = None
    if through is not None:
        from mcopter_sim.autopilot.stage import CascadeStage

        q0 = tuple(plant.state.q_enu_flu.tolist())
        stage = CascadeStage(vf.vehicle, through.autopilot, plant.dt_s, q_enu_flu=q0)
        link = _AutopilotLink(through, vf, stage)
    policy = _ControllerPolicy(ctrl, sc, plant, rec, link)
    sim = simulate(
        plant,
        policy,
        sc.duration_s,
        control_rate_hz=sc.controller_rate_hz,
        sensors=sensors,
        stage=stage,
    )
    if sim.t_s.shape[0] != n:
        raise RuntimeError(f"simulate returned {sim.t_s.shape[0]} instants, expected {n}")
    rec.buf["true_p_enu"][:] = sim.p_enu
    rec.buf["true_v_enu"][:] = sim.v_enu
    rec.buf["true_q_enu_flu"][:] = sim.q_enu_flu
    rec.buf["true_w_flu"][:] = sim.w_flu
    rec.buf["true_omega_rad_s"][:] = sim.omega_rad_s
    rec.buf["cmd_rotor_speeds_rad_s"][:] = sim.cmd_rad_s
    buf, diag = rec.finish(n)
    return FlightLog(
        controller=getattr(ctrl, "name", type(ctrl).__name__),
        scenario=sc.name,
        vehicle=vf.vehicle.name,
        seed=int(seed),
        controller_rate_hz=float(sc.controller_rate_hz),
        physics_rate_hz=float(sc.physics_rate_hz),
        crashed=plant.crashed,
        landed=plant.landed,
        diagnostics=diag,
        through="" if through is None else through.label,
        **buf,
    )


def _record(
    buf: dict[str, np.ndarray],
    k: int,
    t: float,
    plant: Any,
    feed: _StateFeed,
    state: VehicleState | None,
    ref: Reference,
    sp: Setpoint | None,
) -> None:
    """Write the controller side of sample k (the true state comes from the simulate log)."""
    buf["t_s"][k] = t
    for name, value in reference_columns(ref).items():
        buf[name][k] = value
    buf["wind_enu_m_s"][k] = plant.wind_enu
    buf["mass_scale"][k] = plant.vehicle.mass_kg / plant.nominal_vehicle.mass_kg
    if state is not None:
        buf["meas_p_enu"][k] = state.p_enu
        buf["meas_v_enu"][k] = state.v_enu
        buf["meas_q_enu_flu"][k] = state.q_enu_flu
        buf["meas_w_flu"][k] = state.w_flu
        buf["meas_age_position_s"][k] = t - feed.position.t_s
        buf["meas_age_attitude_s"][k] = t - feed.attitude.t_s
    if sp is not None:  # its rotor speeds come from the simulate log (what the plant held)
        for name, value in setpoint_columns(sp).items():
            buf[name][k] = value
        buf["active"][k] = True
