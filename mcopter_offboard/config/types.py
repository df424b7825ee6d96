"""Annotated scalar and vector types shared by every config section."""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

#: A finite real number (YAML ints accepted, strings and booleans rejected).
Real = Annotated[float, Field(strict=True, allow_inf_nan=False)]
#: A finite real number > 0.
Positive = Annotated[float, Field(strict=True, allow_inf_nan=False, gt=0)]
#: A finite real number >= 0.
NonNegative = Annotated[float, Field(strict=True, allow_inf_nan=False, ge=0)]
#: Three finite reals, e.g. a position in metres.
Vec3 = tuple[Real, Real, Real]
#: Three finite reals > 0, e.g. per-axis gains that must not vanish or change sign.
PositiveVec3 = tuple[Positive, Positive, Positive]
#: Three finite reals >= 0, e.g. per-axis gains where 0 switches a term off.
NonNegativeVec3 = tuple[NonNegative, NonNegative, NonNegative]


class Frozen(BaseModel):
    """Base of every config object: immutable, unknown keys rejected."""

    model_config = ConfigDict(frozen=True, extra="forbid")
