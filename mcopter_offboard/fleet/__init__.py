"""Fleets of seeded flights: what each run draws, the batched closed loop, its metrics and
summaries (``montecarlo``, and ``tune`` on top of :func:`fly_fleet`)."""

from .draw import Draw
from .runner import RunResult, fly_fleet
from .spread import Spread, load_spread

__all__ = ["Draw", "RunResult", "Spread", "fly_fleet", "load_spread"]
