"""N vehicles stepped at once: the engine of :class:`~mcopter_sim.plant.Plant` on arrays.

The state is a ``(13 + n, N)`` array (structure of arrays: one row per component), the
derivative and RK4 are the very functions the single plant runs on floats, so vehicle i of
a batch equals a :class:`Plant` built with the same vehicle, scenario, ``seeds[i]`` and
initial state, to round-off. For Monte Carlo sweeps over seeds, initial states or
parameters (per-vehicle :class:`VehicleConfig`, same rotor count and motor model).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mcopter_offboard.config import ScenarioConfig, VehicleConfig

from .dynamics import PlantArrayOps
from .plant import (
    build_engine,
    initial_state,
    per_object,
    resolve_rate,
    scenario_vehicle,
    whole_steps,
)
from .state import N_RIGID, POSITION, QUATERNION, RATES, ROTORS, VELOCITY, RigidBodyState


@dataclass(frozen=True, slots=True)
class BatchState:
    """States of N vehicles: ``p_enu``, ``v_enu`` (N, 3), ``q_enu_flu`` (N, 4),
    ``w_flu`` (N, 3), ``omega_rad_s`` (N, n); frames and units as RigidBodyState."""

    p_enu: np.ndarray
    v_enu: np.ndarray
    q_enu_flu: np.ndarray
    w_flu: np.ndarray
    omega_rad_s: np.ndarray

    def __getitem__(self, i: int) -> RigidBodyState:
        return RigidBodyState(
            self.p_enu[i], self.v_enu[i], self.q_enu_flu[i], self.w_flu[i], self.omega_rad_s[i]
        )


class BatchPlant:
    """N multicopters in one scenario, stepped together by RK4 in numpy.

    ``vehicles``: one config for all, or a sequence of N; ``n``: batch size when one
    config is given; ``seeds``: per-vehicle turbulence seeds (default ``seed + i``);
    ``initial``: one state for all or N states (default the scenario's).
    """

    def __init__(
        self,
        vehicles: VehicleConfig | Sequence[VehicleConfig],
        scenario: ScenarioConfig | None = None,
        *,
        n: int | None = None,
        seed: int = 0,
        seeds: Sequence[int] | None = None,
        physics_rate_hz: float | None = None,
        initial: RigidBodyState | Sequence[RigidBodyState] | None = None,
    ) -> None:
        if isinstance(vehicles, VehicleConfig):
            if n is None or n < 1:
                raise ValueError("give n >= 1 with a single vehicle config")
            vehicles = [vehicles] * n
        vehicles = per_object(lambda v: scenario_vehicle(v, scenario), vehicles)
        self.n = len(vehicles)
        self.seeds = tuple(seeds) if seeds is not None else tuple(seed + i for i in range(self.n))
        if len(self.seeds) != self.n:
            raise ValueError(f"{len(self.seeds)} seeds for {self.n} vehicles")
        if initial is None:
            starts = per_object(lambda v: initial_state(v, scenario), vehicles)
        elif isinstance(initial, RigidBodyState):
            starts = [initial] * self.n
        else:
            starts = list(initial)
        if len(starts) != self.n:
            raise ValueError(f"{len(starts)} initial states for {self.n} vehicles")
        self.n_rotors = vehicles[0].n_rotors
        self.dt_s = 1.0 / resolve_rate(scenario, physics_rate_hz)
        self._engine = build_engine(
            vehicles, scenario, self.seeds, self.dt_s, starts, PlantArrayOps
        )

    @property
    def t_s(self) -> float:
        """Simulated time [s], common to all vehicles."""
        return self._engine.t_s

    @property
    def y(self) -> np.ndarray:
        """The raw ``(13 + n, N)`` state array (a read-only view)."""
        view = self._engine.y.view()
        view.flags.writeable = False
        return view

    @property
    def state(self) -> BatchState:
        """The current states of all vehicles (fresh arrays)."""
        y = np.asarray(self._engine.y).T
        return BatchState(
            y[:, POSITION].copy(),
            y[:, VELOCITY].copy(),
            y[:, QUATERNION].copy(),
            y[:, RATES].copy(),
            y[:, ROTORS].copy(),
        )

    @property
    def landed(self) -> np.ndarray:
        """(N,) bool: resting on the ground (before take-off, after landing or a crash)."""
        return np.array(self._engine.landed, dtype=bool)

    @property
    def crashed(self) -> np.ndarray:
        """(N,) bool: a touch-down was harder than the crash limits (latched)."""
        return np.array(self._engine.crashed, dtype=bool)

    def clip(self, omega_cmd_rad_s: np.ndarray) -> np.ndarray:
        """(n, N) rows of the command (N, n) or (n,) clipped to the vehicles' limits."""
        cmd = np.asarray(omega_cmd_rad_s, dtype=float)
        cmd = np.broadcast_to(cmd, (self.n, self.n_rotors))
        if not np.all(np.isfinite(cmd)):
            raise ValueError("rotor commands must be finite")
        lo, hi = self._engine.omega_min, self._engine.omega_max
        return np.ascontiguousarray(np.clip(cmd.T, lo, hi))

    def step(self, omega_cmd_rad_s: np.ndarray) -> None:
        """One RK4 step; command (N, n) or (n,) for all, rad/s (clipped, through the lag)."""
        self._engine.step(self.clip(omega_cmd_rad_s))

    def advance(self, duration_s: float, omega_cmd_rad_s: np.ndarray) -> None:
        """Whole steps covering ``duration_s`` holding the command."""
        cmd = self.clip(omega_cmd_rad_s)
        for _ in range(whole_steps(duration_s, self.dt_s)):
            self._engine.step(cmd)


__all__ = ["N_RIGID", "BatchPlant", "BatchState"]
