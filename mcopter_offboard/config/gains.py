"""Controller gains (paper sec. 4) and loop settings, from the vehicle YAML."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from .baseline_gains import PIDGains, SE3Gains, default_pid_gains, default_se3_gains
from .types import Frozen, NonNegative, NonNegativeVec3, Positive, PositiveVec3


class EstimatorGains(Frozen):
    """Adaptive estimator of d/dt log(R_d), eqs. (49)-(52) (see docs/derivation.md)."""

    enabled: bool = Field(default=True, description="False: the no-estimator ablation")
    order: int = Field(default=1, ge=0, le=3, description="N, truncation of the Kronecker series")
    gamma1: NonNegative = Field(description="adaptation gain of D_l, eq. (52) [1/s^2]")
    gamma2: NonNegative = Field(description="adaptation gain of C_l, eq. (52) [1/rad^2]")
    alpha1: NonNegative = Field(description="linear robust term of eq. (50) [1/s]")
    alpha2: NonNegative = Field(description="sign robust term of eq. (50) [rad/s]")
    b2_bound: NonNegative = Field(
        default=0.25,
        lt=0.5,
        description="projection bound on |B2_hat|_F (through the C_l), below 1/2 so that "
        "(1/2 I - B2_hat) of the pseudo-control stays invertible",
    )


class LinearGains(Frozen):
    """The ablation where the super-twisting term of eq. (56) is a linear PI term."""

    k_rotation: PositiveVec3 = Field(description="proportional gain on z_2, rotation [1/s] (> 0)")
    k_translation: PositiveVec3 = Field(
        description="proportional gain on z_2', translation [1/s] (> 0)"
    )
    ki_rotation: NonNegativeVec3 = Field(
        description="integral gain on z_2, rotation [1/s^2]; 0 = no integral term"
    )
    ki_translation: NonNegativeVec3 = Field(
        description="integral gain on z_2', translation [1/s^2]; 0 = no integral term"
    )


class MotorSTAGains(Frozen):
    """Block control + super-twisting gains: the pseudo-control V_d and eq. (56).

    Rotation gains act on the world-frame axes of the attitude error (x, y, z ENU), the
    translation gains on the ENU axes. Super-twisting per axis:
    ``k2 |z|^(1/2) sign(z) + nu``, ``nu' = alpha sign(z)``.
    """

    k1_rotation: PositiveVec3 = Field(description="k_1R, attitude error gain [1/s] (> 0)")
    k1_translation: PositiveVec3 = Field(description="k_1T, position error gain [1/s] (> 0)")
    k2_rotation: PositiveVec3 = Field(
        description="k_2R, super-twisting sqrt term [rad^1/2 s^-3/2] (> 0)"
    )
    k2_translation: PositiveVec3 = Field(
        description="k_2T, super-twisting sqrt term [m^1/2 s^-3/2] (> 0)"
    )
    alpha_rotation: NonNegativeVec3 = Field(
        description="alpha_R, super-twisting integral [rad/s^3]; 0 = no integral term"
    )
    alpha_translation: NonNegativeVec3 = Field(
        description="alpha_T, super-twisting integral [m/s^3]; 0 = no integral term"
    )
    boundary_layer_rotation: NonNegativeVec3 = Field(
        default=(0.0, 0.0, 0.0),
        description="phi_R: below |z_2| < phi the super-twisting is its secant (linear) "
        "[rad/s]; 0 = the exact algorithm",
    )
    boundary_layer_translation: NonNegativeVec3 = Field(
        default=(0.0, 0.0, 0.0),
        description="phi_T: the same for z_2' [m/s]; 0 = the exact algorithm",
    )
    integral_limit_rotation: Positive = Field(
        default=100.0, description="bound on each super-twisting integral, rotation [rad/s^2]"
    )
    integral_limit_translation: Positive = Field(
        default=6.0, description="bound on each super-twisting integral, translation [m/s^2]"
    )
    max_tilt_deg: Positive = Field(
        default=45.0, lt=90.0, description="bound on the tilt of the desired attitude R_d [deg]"
    )
    position_filter_rad_s: NonNegative = Field(
        default=0.0,
        description="L of the velocity-aided position filter p_hat' = v + L (p - p_hat) "
        "[rad/s]; 0 = use the measured position as it is",
    )
    twisting: Literal["super", "linear"] = Field(
        default="super", description="linear: the ablation with a linear PI term in eq. (56)"
    )
    linear: LinearGains | None = Field(
        default=None, description="gains of twisting: linear (required then)"
    )
    estimator: EstimatorGains = Field(description="adaptive estimator settings")

    @model_validator(mode="after")
    def _linear_needs_gains(self) -> MotorSTAGains:
        if self.twisting == "linear" and self.linear is None:
            raise ValueError("twisting: linear needs the linear: gains")
        return self

    def ablation(self, name: Literal["no_estimator", "linear"]) -> MotorSTAGains:
        """The gains of an ablation of the law: ``no_estimator`` or ``linear`` twisting."""
        data = self.model_dump()
        if name == "no_estimator":
            data["estimator"]["enabled"] = False
        elif name == "linear":
            data["twisting"] = "linear"
        else:
            raise ValueError(f"unknown ablation {name!r} (no_estimator, linear)")
        return MotorSTAGains.model_validate(data)


class ControllerConfig(Frozen):
    """Which law runs, at what rate, with which gains."""

    rate_hz: Positive = Field(default=250.0, description="control loop rate [Hz]")
    motor_sta: MotorSTAGains = Field(description="gains of the paper's law")
    se3: SE3Gains = Field(default_factory=default_se3_gains, description="SE(3) baseline")
    pid: PIDGains = Field(default_factory=default_pid_gains, description="PX4-style cascade")
