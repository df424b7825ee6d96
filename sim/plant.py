"""The plant: one vehicle stepped by fixed-step RK4 on plain floats.

:class:`Plant` is a thin face over :class:`Engine`, which is shared with
:class:`mcopter_sim.batch.BatchPlant` (the same engine on ``(N,)`` arrays). One physics
step of size dt, at step index k (t = k dt):

1. parameter events due at t (mass and inertia scales) take effect;
2. the rotor command is clipped to [omega_min, omega_max] and held over the step (with
   ideal motors the rotor speeds jump to it);
3. wind (mean + turbulence) is held over the step; the aerodynamic acceleration profile is
   evaluated at the RK4 stage times t, t + dt/2, t + dt;
4. one RK4 step of :func:`mcopter_sim.dynamics.derivative`, then the quaternion is
   renormalised and the ground rules of :mod:`mcopter_sim.ground` applied.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from mcopter_offboard.config import ScenarioConfig, VehicleConfig
from mcopter_offboard.config.scenario import TIME_TOLERANCE_S, ParameterEvent

from .disturbances import AeroAcceleration
from .dynamics import Params, PlantFloatOps, PlantOps, Scalar, State, derivative, renormalized, rk4
from .ground import Ground
from .rotors import RotorSet
from .state import N_RIGID, RigidBodyState, rotation_matrix, yaw_quaternion
from .wind import WindField

DEFAULT_PHYSICS_RATE_HZ = 1000.0


class Engine:
    """Time, state, parameters and disturbances of one vehicle (floats) or N (arrays)."""

    def __init__(
        self,
        *,
        ops: PlantOps,
        make_params: Callable[[float, float], Params],
        events: Sequence[ParameterEvent],
        omega_limits: tuple[Scalar, Scalar],
        dt_s: float,
        y0: State,
        landed: Scalar,
        crashed: Scalar,
        aero: AeroAcceleration,
        wind: WindField,
        ground: Ground,
    ) -> None:
        self.ops = ops
        self.dt_s = float(dt_s)
        self.k = 0
        self.y = y0
        self.landed = landed
        self.crashed = crashed
        self.mass_scale = 1.0
        self.inertia_scale = 1.0
        self._make_params = make_params
        self.params = make_params(1.0, 1.0)
        self.ideal = self.params.ideal_motors
        self._events = list(events)
        self.omega_min, self.omega_max = omega_limits
        self._aero = aero
        self._sin_next = aero.sinusoids_at(0.0)
        self.wind = wind
        self.last_wind: tuple[Scalar, Scalar, Scalar] = wind.mean  # type: ignore[assignment]
        self._ground = ground
        self.last_cmd: Sequence[Scalar] = y0[N_RIGID:]

    @property
    def t_s(self) -> float:
        """Simulated time [s], ``k * dt_s``."""
        return self.k * self.dt_s

    def _apply_events(self, t: float) -> None:
        while self._events and t >= self._events[0].t_s - TIME_TOLERANCE_S:
            event = self._events.pop(0)
            self.mass_scale, self.inertia_scale = event.mass_scale, event.inertia_scale
            self.params = self._make_params(event.mass_scale, event.inertia_scale)

    def step(self, cmd: Sequence[Scalar]) -> None:
        """One RK4 step holding the (already clipped) rotor command ``cmd``."""
        ops, h, k = self.ops, self.dt_s, self.k
        if self._events:
            self._apply_events(k * h)
        y = self.y
        if self.ideal:
            y = ops.replace(y, N_RIGID, cmd)
        wind = self.wind.next()
        sx, sy, sz = self._aero.steps_at(k * h)
        sin_at = self._aero.sinusoids_at
        a1, a2 = sin_at((k + 0.5) * h), sin_at((k + 1) * h)
        accel = (
            (self._sin_next[0] + sx, self._sin_next[1] + sy, self._sin_next[2] + sz),
            (a1[0] + sx, a1[1] + sy, a1[2] + sz),
            (a2[0] + sx, a2[1] + sy, a2[2] + sz),
        )
        params, sqrt = self.params, ops.sqrt

        def f(stage: int, yy: State) -> tuple[Scalar, ...]:
            return derivative(yy, cmd, wind, accel[stage], params, sqrt)

        y_new = renormalized(rk4(f, y, h, ops), ops)
        self.y, self.landed, self.crashed = self._ground.contact(
            y, y_new, self.landed, self.crashed, ops
        )
        self._sin_next = a2
        self.last_wind = wind
        self.last_cmd = cmd
        self.k = k + 1

    def acceleration(self) -> tuple[Scalar, ...]:
        """dv/dt at the current state with the last command and wind, world ENU [m/s^2]."""
        accel = self._aero.at(self.t_s)
        d = derivative(self.y, self.last_cmd, self.last_wind, accel, self.params, self.ops.sqrt)
        return d[3:6]


def scenario_vehicle(vehicle: VehicleConfig, scenario: ScenarioConfig | None) -> VehicleConfig:
    """``vehicle`` with the scenario's motor time constant override applied."""
    if scenario is None or scenario.motor_time_constant_s is None:
        return vehicle
    return vehicle.model_copy(update={"motor_time_constant_s": scenario.motor_time_constant_s})


def scaled_vehicle(
    vehicle: VehicleConfig, mass_scale: float, inertia_scale: float
) -> VehicleConfig:
    """``vehicle`` with mass and inertia multiplied by the scales."""
    if mass_scale == 1.0 and inertia_scale == 1.0:
        return vehicle
    inertia = tuple(tuple(inertia_scale * x for x in row) for row in vehicle.inertia_kg_m2)
    return vehicle.model_copy(
        update={"mass_kg": vehicle.mass_kg * mass_scale, "inertia_kg_m2": inertia}
    )


def initial_state(vehicle: VehicleConfig, scenario: ScenarioConfig | None) -> RigidBodyState:
    """The scenario's initial state; with no scenario, at rest on the ground at the origin."""
    if scenario is None:
        return RigidBodyState.at_rest(vehicle, (0.0, 0.0, 0.0))
    init = scenario.initial
    if init.starts_on_ground:
        return RigidBodyState.at_rest(vehicle, init.position_m, init.yaw_rad)
    return RigidBodyState(
        p_enu=np.array(init.position_m, dtype=float),
        v_enu=np.array(init.velocity_m_s, dtype=float),
        q_enu_flu=yaw_quaternion(init.yaw_rad),
        w_flu=np.zeros(3),
        omega_rad_s=np.full(vehicle.n_rotors, vehicle.omega_hover_rad_s),
    )


def resolve_rate(scenario: ScenarioConfig | None, physics_rate_hz: float | None) -> float:
    """Physics rate: the argument, else the scenario's, else 1 kHz."""
    if physics_rate_hz is not None:
        if not (physics_rate_hz > 0 and math.isfinite(physics_rate_hz)):
            raise ValueError(f"physics_rate_hz must be a positive number, got {physics_rate_hz}")
        return float(physics_rate_hz)
    return scenario.physics_rate_hz if scenario is not None else DEFAULT_PHYSICS_RATE_HZ


def whole_steps(duration_s: float, dt_s: float) -> int:
    """Number of steps in ``duration_s``; it must be a whole multiple of ``dt_s``."""
    n = round(duration_s / dt_s)
    if n < 0 or abs(n * dt_s - duration_s) > 1e-6 * dt_s + 1e-12:
        raise ValueError(f"duration {duration_s} s is not a whole number of {dt_s} s steps")
    return n


class Plant:
    """One simulated multicopter: world ENU, body FLU, SI units.

    ``vehicle`` the nominal parameters; ``scenario`` disturbances, events, motor lag
    override, ground and initial state (None: none of them, at rest on the ground at the
    origin); ``seed`` of the turbulence; ``physics_rate_hz`` overrides the scenario's
    (default 1 kHz); ``initial`` overrides the initial state (on the ground iff z <= 0).
    """

    def __init__(
        self,
        vehicle: VehicleConfig,
        scenario: ScenarioConfig | None = None,
        *,
        seed: int = 0,
        physics_rate_hz: float | None = None,
        initial: RigidBodyState | None = None,
    ) -> None:
        self.nominal_vehicle = scenario_vehicle(vehicle, scenario)
        self.scenario = scenario
        self.seed = int(seed)
        self.dt_s = 1.0 / resolve_rate(scenario, physics_rate_hz)
        self.rotors = RotorSet.from_vehicle(self.nominal_vehicle)
        start = initial if initial is not None else initial_state(self.nominal_vehicle, scenario)
        self._engine = build_engine(
            [self.nominal_vehicle], scenario, [self.seed], self.dt_s, [start], PlantFloatOps
        )
        self._cache: dict[str, Any] = {}

    # -- time and state ---------------------------------------------------------------
    @property
    def t_s(self) -> float:
        """Simulated time [s], ``k * dt_s``."""
        return self._engine.t_s

    @property
    def step_index(self) -> int:
        """Number of physics steps taken since the start."""
        return self._engine.k

    @property
    def state(self) -> RigidBodyState:
        """The current state (a fresh immutable value, cached per step)."""
        key = ("state", self._engine.k)
        if self._cache.get("state_key") != key:
            self._cache["state"] = RigidBodyState.from_tuple(self._engine.y)
            self._cache["state_key"] = key
        return self._cache["state"]

    @property
    def vehicle(self) -> VehicleConfig:
        """The current parameters (nominal with the parameter events so far)."""
        e = self._engine
        return scaled_vehicle(self.nominal_vehicle, e.mass_scale, e.inertia_scale)

    @property
    def landed(self) -> bool:
        """Resting on the ground (before take-off, after landing or a crash)."""
        return bool(self._engine.landed)

    @property
    def crashed(self) -> bool:
        """A touch-down was harder than the ground's crash limits (latched)."""
        return bool(self._engine.crashed)

    @property
    def wind_enu(self) -> np.ndarray:
        """Wind over the last step (mean + turbulence), world ENU [m/s]."""
        return np.array(self._engine.last_wind, dtype=float)

    # -- stepping ---------------------------------------------------------------------
    def clip(self, omega_cmd_rad_s: Sequence[float] | np.ndarray) -> list[float]:
        """The command as floats within [omega_min, omega_max]; ValueError if not finite."""
        cmd = (
            omega_cmd_rad_s.tolist() if isinstance(omega_cmd_rad_s, np.ndarray) else omega_cmd_rad_s
        )
        lo, hi = self._engine.omega_min, self._engine.omega_max
        out = [lo if c < lo else hi if c > hi else float(c) for c in cmd]
        if len(out) != self.nominal_vehicle.n_rotors or not all(map(math.isfinite, out)):
            raise ValueError(
                f"rotor command must be {self.nominal_vehicle.n_rotors} finite numbers, "
                f"got {omega_cmd_rad_s!r}"
            )
        return out

    def step(self, omega_cmd_rad_s: Sequence[float] | np.ndarray) -> None:
        """One RK4 step of ``dt_s`` holding the rotor speed command (n,) [rad/s].

        The command is clipped to [omega_min, omega_max] and goes through the motor lag.
        """
        self._engine.step(self.clip(omega_cmd_rad_s))

    def advance(self, duration_s: float, omega_cmd_rad_s: Sequence[float] | np.ndarray) -> None:
        """Whole steps covering ``duration_s`` (a multiple of ``dt_s``) holding the command."""
        cmd = self.clip(omega_cmd_rad_s)
        step = self._engine.step
        for _ in range(whole_steps(duration_s, self.dt_s)):
            step(cmd)

    # -- derived quantities -------------------------------------------------------------
    def acceleration_enu(self) -> np.ndarray:
        """Linear acceleration dv/dt now, world ENU [m/s^2] (0 while landed)."""
        if self.landed:
            return np.zeros(3)
        return np.array(self._engine.acceleration(), dtype=float)

    def specific_force_flu(self) -> np.ndarray:
        """What an ideal accelerometer reads now: (a - g_vec) in body FLU [m/s^2].

        Includes rotor thrust, drag and the aerodynamic acceleration; while landed the
        ground's reaction (+g up).
        """
        g = self.vehicle.gravity_m_s2
        a = self.acceleration_enu() + np.array([0.0, 0.0, g])
        return rotation_matrix(self.state.q_enu_flu).T @ a

    def wrench_flu(self, omega_rad_s: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Rotor force (3,) [N] and torque (3,) [N m], body FLU, at ``omega_rad_s``.

        Default: the current rotor speeds; the torque includes the gyroscopic term at the
        current body rates (no drag, no motor-acceleration reaction).
        """
        s = self.state
        omega = s.omega_rad_s if omega_rad_s is None else np.asarray(omega_rad_s, dtype=float)
        return self.rotors.wrench_flu(omega, s.w_flu)


def per_object(fn: Callable[[Any], Any], items: Sequence[Any]) -> list[Any]:
    """``[fn(x) for x in items]`` computing ``fn`` once per distinct object (batches often
    repeat one vehicle or one initial state N times)."""
    memo: dict[int, Any] = {}
    out = []
    for x in items:
        if id(x) not in memo:
            memo[id(x)] = fn(x)
        out.append(memo[id(x)])
    return out


def build_engine(
    vehicles: Sequence[VehicleConfig],
    scenario: ScenarioConfig | None,
    seeds: Sequence[int],
    dt_s: float,
    starts: Sequence[RigidBodyState],
    ops: PlantOps,
) -> Engine:
    """An :class:`Engine` for one vehicle (PlantFloatOps) or a batch (PlantArrayOps)."""
    from .dynamics import PlantArrayOps, stack_params

    scalar = ops is PlantFloatOps
    drag = scenario.disturbances.drag if scenario is not None else None
    ground_cfg = scenario.ground if scenario is not None else None
    ground = Ground.from_config(ground_cfg) if ground_cfg is not None else Ground()

    def make_params(mass_scale: float, inertia_scale: float) -> Params:
        def one(v: VehicleConfig) -> Params:
            return Params.from_vehicle(v, drag, mass_scale=mass_scale, inertia_scale=inertia_scale)

        each = per_object(one, vehicles)
        return each[0] if scalar else stack_params(each)

    ys = per_object(RigidBodyState.to_tuple, starts)
    landed_each = [ground.enabled and float(s.p_enu[2]) <= 0.0 for s in starts]
    lo_each = [v.omega_min_rad_s for v in vehicles]
    hi_each = [v.omega_max_rad_s for v in vehicles]
    if scalar:
        y0: State = ys[0]
        landed: Scalar = landed_each[0]
        crashed: Scalar = False
        limits: tuple[Scalar, Scalar] = (lo_each[0], hi_each[0])
    else:
        y0 = np.array(ys, dtype=float).T.copy()
        landed = np.array(landed_each, dtype=bool)
        crashed = np.zeros(len(starts), dtype=bool)
        limits = (np.array(lo_each), np.array(hi_each))
    if scenario is not None:
        dist = scenario.disturbances
        aero = AeroAcceleration.from_config(dist.acceleration_enu)
        wind = WindField(dist.wind_enu_m_s, dist.turbulence, dt_s, seeds, scalar=scalar)
        events: Sequence[ParameterEvent] = scenario.events
    else:
        aero = AeroAcceleration()
        wind = WindField((0.0, 0.0, 0.0), None, dt_s, seeds, scalar=scalar)
        events = ()
    assert ops in (PlantFloatOps, PlantArrayOps)
    return Engine(
        ops=ops,
        make_params=make_params,
        events=events,
        omega_limits=limits,
        dt_s=dt_s,
        y0=y0,
        landed=landed,
        crashed=crashed,
        aero=aero,
        wind=wind,
        ground=ground,
    )
