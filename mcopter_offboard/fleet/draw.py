"""One run's draw and what it does to the plant, the sensors and the start.

The controller always gets the nominal vehicle (its model); the draw perturbs only what it
flies: the plant's mass, inertia, thrust and drag-torque coefficients and motor lag, the
scenario's sensor latencies and error sigmas, and the initial position.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from ..config import ScenarioConfig, VehicleConfig


@dataclass(frozen=True, slots=True)
class Draw:
    """Run ``index``: its seed (sensor noise, turbulence) and its scale factors (1 =
    nominal); ``initial_offset_m`` is added to the initial position, world ENU [m]."""

    index: int
    seed: int
    mass_scale: float = 1.0
    inertia_scale: float = 1.0
    thrust_coefficient_scale: float = 1.0
    drag_coefficient_scale: float = 1.0
    motor_time_constant_scale: float = 1.0
    sensor_latency_scale: float = 1.0
    sensor_noise_scale: float = 1.0
    initial_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @staticmethod
    def nominal_draws(runs: int, seed: int = 0) -> list[Draw]:
        """``runs`` unperturbed draws flying seeds ``seed`` .. ``seed + runs - 1``."""
        return [Draw(index=i, seed=seed + i) for i in range(runs)]

    def row(self) -> dict[str, float | int]:
        """The draw as flat columns (``draw_`` prefix; the offset per ENU axis)."""
        out: dict[str, float | int] = {}
        for key, value in asdict(self).items():
            if key == "initial_offset_m":
                for axis, v in zip("xyz", value, strict=True):
                    out[f"draw_initial_offset_{axis}_m"] = v
            else:
                out[f"draw_{key}"] = value
        return out

    def plant_vehicle(self, vehicle: VehicleConfig, scenario: ScenarioConfig) -> VehicleConfig:
        """The vehicle the plant flies: ``vehicle`` (nominal) scaled by the draw, with the
        scenario's motor lag override (if any) applied before scaling."""
        tau = scenario.motor_time_constant_s
        tau = vehicle.motor_time_constant_s if tau is None else tau
        inertia = tuple(tuple(self.inertia_scale * x for x in row) for row in vehicle.inertia_kg_m2)
        return VehicleConfig.model_validate(
            {
                **vehicle.model_dump(),
                "mass_kg": vehicle.mass_kg * self.mass_scale,
                "inertia_kg_m2": inertia,
                "thrust_coefficient": vehicle.thrust_coefficient * self.thrust_coefficient_scale,
                "drag_coefficient": vehicle.drag_coefficient * self.drag_coefficient_scale,
                "motor_time_constant_s": tau * self.motor_time_constant_scale,
            }
        )

    def plant_scenario(self, scenario: ScenarioConfig) -> ScenarioConfig:
        """The scenario the plant flies: sensors scaled, start offset, and no motor lag
        override (the lag is the plant vehicle's, :meth:`plant_vehicle`)."""
        init = scenario.initial
        pos = tuple(p + d for p, d in zip(init.position_m, self.initial_offset_m, strict=True))
        sensors = scenario.sensors.scaled(self.sensor_noise_scale, self.sensor_latency_scale)
        return ScenarioConfig.model_validate(
            {
                **scenario.model_dump(),
                "initial": {**init.model_dump(), "position_m": pos},
                "sensors": sensors.model_dump(),
                "motor_time_constant_s": None,
            }
        )
