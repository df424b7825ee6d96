"""Controller gains (paper sec. 4) and loop settings, from the vehicle YAML."""

from __future__ import annotations

from pydantic import Field

from .baseline_gains import PIDGains, SE3Gains, default_pid_gains, default_se3_gains
from .types import Frozen, NonNegative, Positive, Vec3


class EstimatorGains(Frozen):
    """Adaptive estimator of d/dt log(R_d), eqs. (49)-(52)."""

    enabled: bool = Field(default=True, description="False: the no-estimator ablation")
    order: int = Field(default=1, ge=0, le=3, description="N, truncation of the Kronecker series")
    gamma1: NonNegative = Field(description="adaptation gain of D_l, eq. (52)")
    gamma2: NonNegative = Field(description="adaptation gain of C_l, eq. (52)")
    alpha1: NonNegative = Field(description="linear robust term of eq. (50) [1/s]")
    alpha2: NonNegative = Field(description="sign robust term of eq. (50) [rad/s]")


class MotorSTAGains(Frozen):
    """Block control + super-twisting gains, eq. (56) and the pseudo-control V_d."""

    k1_rotation: Vec3 = Field(description="k_1R, diagonal, attitude error gain [1/s]")
    k1_translation: Vec3 = Field(description="k_1T, diagonal, position error gain [1/s]")
    k2_rotation: NonNegative = Field(description="k_2R, super-twisting sqrt term, rotation")
    k2_translation: NonNegative = Field(description="k_2T, super-twisting sqrt term, translation")
    alpha_rotation: NonNegative = Field(description="alpha_R, super-twisting integral, rotation")
    alpha_translation: NonNegative = Field(
        description="alpha_T, super-twisting integral, translation"
    )
    estimator: EstimatorGains = Field(description="adaptive estimator settings")


class ControllerConfig(Frozen):
    """Which law runs, at what rate, with which gains."""

    rate_hz: Positive = Field(default=250.0, description="control loop rate [Hz]")
    motor_sta: MotorSTAGains = Field(description="gains of the paper's law")
    se3: SE3Gains = Field(default_factory=default_se3_gains, description="SE(3) baseline")
    pid: PIDGains = Field(default_factory=default_pid_gains, description="PX4-style cascade")
