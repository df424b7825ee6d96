"""Annotated scalar and vector types shared by every config section.

Every number has physical bounds: ``gt=0`` alone admits 1e-300 and nothing admits less than
1e308, values no multicopter flies with (and which overflow the physics). The limits below
are generous envelopes, stated with their reason in each field's description:

- :data:`MAX_DISTANCE_M` (10 km): positions, geofence corners and lengths in the local
  frame; a multicopter mission beyond 10 km of its origin is out of radio range and sight.
- :data:`MAX_SPEED_M_S` (100 m/s): above the speed record of any multicopter (~ 90 m/s).
- :data:`MAX_ACCELERATION_M_S2` (100 m/s^2, ~ 10 g): above what any airframe survives.
- :data:`MAX_DURATION_S` (1 day): above the endurance of any multicopter (an hour or two).
- :data:`MIN_TIME_S` (1 ms): the period of the fastest control loop (1 kHz); a shorter time
  constant or segment is not resolved by any loop.
- :data:`MAX_HEADING_RAD` (2 pi): a heading or phase is defined modulo one turn; a larger
  value is most likely in degrees.
- gains: a closed-loop pole beyond :data:`MAX_POLE_RAD_S` (1e5 rad/s, a hundred times the
  fastest control rate) has no discrete-time realisation, so a gain of unit 1/s^n is bounded
  by (1e5)^n (:data:`Gain1`, :data:`Gain2`, :data:`Gain3`).
"""

from __future__ import annotations

import math
from typing import Annotated

from pydantic import AfterValidator, BaseModel, ConfigDict, Field

#: Largest position, geofence corner or length in the local frame [m].
MAX_DISTANCE_M = 10_000.0
#: Largest speed (vehicle, wind, climb, descent) [m/s].
MAX_SPEED_M_S = 100.0
#: Largest acceleration (disturbance, integral limit) [m/s^2].
MAX_ACCELERATION_M_S2 = 100.0
#: Longest duration, time of an event or timeout [s].
MAX_DURATION_S = 86_400.0
#: Shortest time constant, period or segment that a loop can resolve [s].
MIN_TIME_S = 1e-3
#: Largest heading or phase magnitude [rad].
MAX_HEADING_RAD = 2.0 * math.pi
#: Fastest closed-loop pole a gain may place [rad/s].
MAX_POLE_RAD_S = 1e5
#: Fastest physics or sensor rate [Hz].
MAX_RATE_HZ = 100_000.0
#: Fastest control rate [Hz].
MAX_CONTROL_RATE_HZ = 10_000.0
#: Largest body rate [rad/s] (racing multicopters reach ~ 35 rad/s).
MAX_BODY_RATE_RAD_S = 100.0


def at_least(minimum: float, why: str) -> AfterValidator:
    """A lower floor on a value already checked ``> 0``: ``must be >= minimum (why)``.

    Kept apart from ``gt=0`` so that a sign error still reads ``greater than 0``.
    """

    def check(value: float) -> float:
        if value < minimum:
            raise ValueError(f"must be >= {minimum:g}: {why}")
        return value

    return AfterValidator(check)


#: A finite real number (YAML ints accepted, strings and booleans rejected).
Real = Annotated[float, Field(strict=True, allow_inf_nan=False)]
#: A finite real number > 0.
Positive = Annotated[float, Field(strict=True, allow_inf_nan=False, gt=0)]
#: A finite real number >= 0.
NonNegative = Annotated[float, Field(strict=True, allow_inf_nan=False, ge=0)]
#: Three finite reals, e.g. a position in metres (unbounded: for computed values).
Vec3 = tuple[Real, Real, Real]
#: Three finite reals > 0 (unbounded: for computed values).
PositiveVec3 = tuple[Positive, Positive, Positive]
#: Three finite reals >= 0 (unbounded: for computed values).
NonNegativeVec3 = tuple[NonNegative, NonNegative, NonNegative]

#: A coordinate in the local frame, |x| <= 10 km [m].
Coordinate = Annotated[
    float, Field(strict=True, allow_inf_nan=False, ge=-MAX_DISTANCE_M, le=MAX_DISTANCE_M)
]
#: A position in the local frame, each coordinate within 10 km of the origin [m].
PositionVec3 = tuple[Coordinate, Coordinate, Coordinate]
#: A length in (1 mm, 10 km] [m].
Length = Annotated[
    float,
    Field(strict=True, allow_inf_nan=False, gt=0, le=MAX_DISTANCE_M),
    at_least(1e-3, "below 1 mm is no flight geometry"),
]
#: A velocity component, |v| <= 100 m/s [m/s].
SpeedComponent = Annotated[
    float, Field(strict=True, allow_inf_nan=False, ge=-MAX_SPEED_M_S, le=MAX_SPEED_M_S)
]
#: A velocity, each component within 100 m/s [m/s].
VelocityVec3 = tuple[SpeedComponent, SpeedComponent, SpeedComponent]
#: An acceleration component, |a| <= 100 m/s^2 (10 g) [m/s^2].
AccelerationComponent = Annotated[
    float,
    Field(strict=True, allow_inf_nan=False, ge=-MAX_ACCELERATION_M_S2, le=MAX_ACCELERATION_M_S2),
]
#: An acceleration, each component within 10 g [m/s^2].
AccelerationVec3 = tuple[AccelerationComponent, AccelerationComponent, AccelerationComponent]
#: A heading or phase, |x| <= 2 pi [rad].
Heading = Annotated[
    float, Field(strict=True, allow_inf_nan=False, ge=-MAX_HEADING_RAD, le=MAX_HEADING_RAD)
]
#: A duration or time of an event, 0 .. 1 day [s].
Duration = Annotated[float, Field(strict=True, allow_inf_nan=False, ge=0, le=MAX_DURATION_S)]
#: A period, segment time or timeout, 1 ms .. 1 day [s].
PositiveDuration = Annotated[
    float,
    Field(strict=True, allow_inf_nan=False, gt=0, le=MAX_DURATION_S),
    at_least(MIN_TIME_S, "shorter than the period of a 1 kHz control loop"),
]

#: A gain of unit 1/s (a pole), > 0 and <= 1e5.
Gain1 = Annotated[float, Field(strict=True, allow_inf_nan=False, gt=0, le=MAX_POLE_RAD_S)]
#: A gain of unit 1/s, >= 0 (0 switches its term off) and <= 1e5.
NonNegativeGain1 = Annotated[
    float, Field(strict=True, allow_inf_nan=False, ge=0, le=MAX_POLE_RAD_S)
]
#: A gain of unit 1/s^2 (a pole squared), > 0 and <= 1e10.
Gain2 = Annotated[float, Field(strict=True, allow_inf_nan=False, gt=0, le=MAX_POLE_RAD_S**2)]
#: A gain of unit 1/s^2, >= 0 and <= 1e10.
NonNegativeGain2 = Annotated[
    float, Field(strict=True, allow_inf_nan=False, ge=0, le=MAX_POLE_RAD_S**2)
]
#: A gain of unit 1/s^3 (a pole cubed), >= 0 and <= 1e15.
NonNegativeGain3 = Annotated[
    float, Field(strict=True, allow_inf_nan=False, ge=0, le=MAX_POLE_RAD_S**3)
]
#: Per-axis gains of unit 1/s, > 0.
Gain1Vec3 = tuple[Gain1, Gain1, Gain1]
#: Per-axis gains of unit 1/s, >= 0.
NonNegativeGain1Vec3 = tuple[NonNegativeGain1, NonNegativeGain1, NonNegativeGain1]
#: Per-axis gains of unit 1/s^2, > 0.
Gain2Vec3 = tuple[Gain2, Gain2, Gain2]
#: Per-axis gains of unit 1/s^2, >= 0.
NonNegativeGain2Vec3 = tuple[NonNegativeGain2, NonNegativeGain2, NonNegativeGain2]
#: Per-axis gains of unit 1/s^3, >= 0.
NonNegativeGain3Vec3 = tuple[NonNegativeGain3, NonNegativeGain3, NonNegativeGain3]
#: A dimensionless derivative gain, 0 .. 100 (the closed loop's s^3 coefficient 1 + d).
DerivativeGain = Annotated[float, Field(strict=True, allow_inf_nan=False, ge=0, le=100.0)]
#: Per-axis dimensionless derivative gains.
DerivativeGainVec3 = tuple[DerivativeGain, DerivativeGain, DerivativeGain]
#: A rate in [0.01 Hz, 100 kHz] (a sample per 100 s .. the fastest physics step) [Hz].
Rate = Annotated[
    float,
    Field(strict=True, allow_inf_nan=False, gt=0, le=MAX_RATE_HZ),
    at_least(0.01, "slower than one sample per 100 s"),
]
#: A control loop rate in [1 Hz, 10 kHz] [Hz].
ControlRate = Annotated[
    float,
    Field(strict=True, allow_inf_nan=False, gt=0, le=MAX_CONTROL_RATE_HZ),
    at_least(1.0, "a control loop slower than 1 Hz cannot hold a multicopter"),
]


class Frozen(BaseModel):
    """Base of every config object: immutable, unknown keys rejected."""

    model_config = ConfigDict(frozen=True, extra="forbid")
