"""Vehicle description: rigid body, rotors and limits (paper Table 1)."""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from .types import Frozen, NonNegative, Positive, Vec3, at_least

GRAVITY_M_S2 = 9.81
#: Largest inertia tensor entry: 1000 kg at 10 m [kg m^2].
MAX_INERTIA_KG_M2 = 1e5
#: Smallest principal inertia: 1 g at 1 mm [kg m^2].
MIN_INERTIA_KG_M2 = 1e-9
#: Fastest rotor [rad/s] (~ 95 000 rpm).
MAX_ROTOR_SPEED_RAD_S = 1e4
#: Slowest motor response [s].
MAX_MOTOR_TIME_CONSTANT_S = 2.0

#: A rotor hub coordinate in the body frame, within 10 m of the centre of mass [m].
HubCoordinate = Annotated[float, Field(strict=True, allow_inf_nan=False, ge=-10.0, le=10.0)]
#: An inertia tensor entry [kg m^2].
InertiaEntry = Annotated[
    float,
    Field(strict=True, allow_inf_nan=False, ge=-MAX_INERTIA_KG_M2, le=MAX_INERTIA_KG_M2),
]
InertiaRow = tuple[InertiaEntry, InertiaEntry, InertiaEntry]


class RotorConfig(Frozen):
    """One rotor, in the body frame FLU (x forward, y left, z up), metres."""

    position_m: tuple[HubCoordinate, HubCoordinate, HubCoordinate] = Field(
        description="rotor hub position in body FLU [m], each coordinate within 10 m of the "
        "centre of mass (the largest multicopters span a few metres)"
    )
    axis: Vec3 = Field(
        default=(0.0, 0.0, 1.0),
        description="thrust direction, unit vector in body FLU (its norm 1 +- 1e-6 bounds "
        "each component)",
    )
    spin: Literal[1, -1] = Field(
        description="+1: rotor angular velocity along +axis (counter-clockwise seen from "
        "above for an up axis), whose drag torque on the body is along -axis; -1: opposite"
    )

    @model_validator(mode="after")
    def _unit_axis(self) -> RotorConfig:
        n = float(np.linalg.norm(self.axis))
        if abs(n - 1.0) > 1e-6:
            raise ValueError(f"axis must be a unit vector (norm {n:.6g})")
        return self


class VehicleConfig(Frozen):
    """Physical parameters of the multicopter, SI units, body frame FLU.

    Bounds: 1 g .. 1000 kg (the smallest flying multicopters weigh grams, the heaviest
    crewed ones ~ 600 kg); lengths 1 mm .. 10 m; inertias up to m r^2 = 1000 kg x (10 m)^2.
    """

    name: str = Field(max_length=200, description="label used in logs and figures")
    mass_kg: Annotated[Positive, at_least(1e-3, "lighter than 1 g is no multicopter")] = Field(
        le=1000.0,
        description="mass m [kg], 1 g .. 1000 kg (the heaviest crewed multicopters weigh ~ 600 kg)",
    )
    inertia_kg_m2: tuple[InertiaRow, InertiaRow, InertiaRow] = Field(
        description="inertia tensor J about the centre of mass, body FLU [kg m^2]; entries "
        f"within {MAX_INERTIA_KG_M2:g} (1000 kg at 10 m), eigenvalues >= "
        f"{MIN_INERTIA_KG_M2:g} (1 g at 1 mm)"
    )
    rotor_inertia_kg_m2: NonNegative = Field(
        le=10.0,
        description="rotor inertia J_R [kg m^2], <= 10 (a 10 kg blade of 1.7 m radius: "
        "larger than any multicopter's rotor)",
    )
    thrust_coefficient: Annotated[
        Positive, at_least(1e-12, "1e-12 N s^2 lifts 1 g only beyond 10^5 rad/s")
    ] = Field(
        le=10.0,
        description="b in F_i = b w_i^2 [N s^2/rad^2], 1e-12 .. 10 (10 lifts 1000 kg at "
        "31 rad/s, slower than any rotor)",
    )
    drag_coefficient: NonNegative = Field(
        le=1.0,
        description="c in Q_i = c w_i^2, rotor drag torque [N m s^2/rad^2], <= 1 (c / b is a "
        "fraction of the rotor radius: 0.1 x the largest b times 1 m)",
    )
    arm_length_m: Annotated[Positive, at_least(1e-3, "below 1 mm is no airframe")] = Field(
        le=10.0,
        description="d, centre of mass to rotor axis [m], 1 mm .. 10 m (the largest "
        "multicopters span a few metres)",
    )
    rotors: tuple[RotorConfig, ...] = Field(
        min_length=1,
        max_length=64,
        description="rotor layout, 1 .. 64 rotors (the largest multicopters have 18)",
    )
    omega_min_rad_s: NonNegative = Field(
        default=0.0,
        le=MAX_ROTOR_SPEED_RAD_S,
        description="lowest rotor speed [rad/s], below omega_max_rad_s",
    )
    omega_max_rad_s: Positive = Field(
        le=MAX_ROTOR_SPEED_RAD_S,
        description=f"highest rotor speed [rad/s], <= {MAX_ROTOR_SPEED_RAD_S:g} (~ 95 000 rpm: "
        "the fastest small brushless motors reach ~ 50 000 rpm)",
    )
    motor_time_constant_s: NonNegative = Field(
        default=0.0,
        le=MAX_MOTOR_TIME_CONSTANT_S,
        description="first-order motor lag tau [s]; 0 = ideal motors; <= 2 s (large rotors "
        "spin up in ~ 0.2 s; a slower 'motor' cannot stabilise a multicopter)",
    )
    gravity_m_s2: Annotated[Positive, at_least(0.1, "below the gravity of Ceres (0.28)")] = Field(
        default=GRAVITY_M_S2,
        le=30.0,
        description="g [m/s^2], 0.1 .. 30 (Ceres 0.28 .. Jupiter 24.8)",
    )

    @model_validator(mode="after")
    def _physical(self) -> VehicleConfig:
        j = np.asarray(self.inertia_kg_m2, dtype=float)
        if not np.allclose(j, j.T, rtol=0, atol=1e-12):
            raise ValueError("inertia_kg_m2 must be symmetric")
        eig = np.linalg.eigvalsh(j)
        if eig.min() <= 0:
            raise ValueError(
                f"inertia_kg_m2 must be positive definite (eigenvalues {eig.round(6).tolist()})"
            )
        if eig.min() < MIN_INERTIA_KG_M2:
            raise ValueError(
                f"inertia_kg_m2: smallest eigenvalue {eig.min():g} below "
                f"{MIN_INERTIA_KG_M2:g} kg m^2 (1 g at 1 mm)"
            )
        if self.omega_min_rad_s >= self.omega_max_rad_s:
            raise ValueError("omega_min_rad_s must be below omega_max_rad_s")
        if self.vertical_thrust_share <= 0:
            raise ValueError("rotors: the rotor axes give no upward thrust")
        if self.omega_max_rad_s <= self.omega_hover_rad_s:
            raise ValueError(
                f"omega_max_rad_s = {self.omega_max_rad_s:g} cannot hover: it must exceed "
                f"omega_hover = sqrt(m g / (b sum axis_z)) = {self.omega_hover_rad_s:.1f} rad/s"
            )
        return self

    @property
    def inertia(self) -> np.ndarray:
        """Inertia tensor J, shape (3, 3), body FLU [kg m^2] (a fresh copy)."""
        return np.array(self.inertia_kg_m2, dtype=float)

    @property
    def n_rotors(self) -> int:
        return len(self.rotors)

    @property
    def vertical_thrust_share(self) -> float:
        """Sum of the rotor axes' body-z components (n for a flat multicopter)."""
        return float(sum(r.axis[2] for r in self.rotors))

    @property
    def omega_hover_rad_s(self) -> float:
        """Rotor speed at which equal rotors hold the weight [rad/s]."""
        share = self.vertical_thrust_share
        if share <= 0:
            return float("inf")
        return float(np.sqrt(self.mass_kg * self.gravity_m_s2 / (self.thrust_coefficient * share)))

    @property
    def max_thrust_n(self) -> float:
        """Collective thrust with every rotor at omega_max [N]."""
        return self.thrust_coefficient * self.omega_max_rad_s**2 * self.vertical_thrust_share

    @property
    def thrust_to_weight(self) -> float:
        return self.max_thrust_n / (self.mass_kg * self.gravity_m_s2)
