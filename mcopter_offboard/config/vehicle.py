"""Vehicle description: rigid body, rotors and limits (paper Table 1)."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from .types import Frozen, NonNegative, Positive, Vec3

GRAVITY_M_S2 = 9.81


class RotorConfig(Frozen):
    """One rotor, in the body frame FLU (x forward, y left, z up), metres."""

    position_m: Vec3 = Field(description="rotor hub position in body FLU [m]")
    axis: Vec3 = Field(
        default=(0.0, 0.0, 1.0), description="thrust direction, unit vector in body FLU"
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
    """Physical parameters of the multicopter, SI units, body frame FLU."""

    name: str = Field(description="label used in logs and figures")
    mass_kg: Positive = Field(description="mass m [kg]")
    inertia_kg_m2: tuple[Vec3, Vec3, Vec3] = Field(
        description="inertia tensor J about the centre of mass, body FLU [kg m^2]"
    )
    rotor_inertia_kg_m2: NonNegative = Field(description="rotor inertia J_R [kg m^2]")
    thrust_coefficient: Positive = Field(description="b in F_i = b w_i^2 [N s^2/rad^2]")
    drag_coefficient: NonNegative = Field(
        description="c in Q_i = c w_i^2, rotor drag torque [N m s^2/rad^2]"
    )
    arm_length_m: Positive = Field(description="d, centre of mass to rotor axis [m]")
    rotors: tuple[RotorConfig, ...] = Field(min_length=1, description="rotor layout")
    omega_min_rad_s: NonNegative = Field(default=0.0, description="lowest rotor speed [rad/s]")
    omega_max_rad_s: Positive = Field(description="highest rotor speed [rad/s]")
    motor_time_constant_s: NonNegative = Field(
        default=0.0, description="first-order motor lag tau [s]; 0 = ideal motors"
    )
    gravity_m_s2: Positive = Field(default=GRAVITY_M_S2, description="g [m/s^2]")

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
