"""One law, one vehicle or N: the components a law steps on, and the batched controller.

A law of this package (:class:`Law`) is written once on components (:mod:`.ops`) and
steps an immutable law state: ``advance(law_state, inputs, ref) -> (outputs, next state,
diagnostics)``. The single controllers feed it one vehicle's floats (and raise on a
non-finite state, as the :class:`~.interface.Controller` protocol says);
:class:`BatchLawController` feeds it N vehicles' (N,) arrays, each member with its own
gains, nominal vehicle and law state (the law is built from N members), and latches a
member whose state or outputs go non-finite as diverged, without raising and without
touching the others (every operation is per member). A batch of one runs the float form:
numpy's per-call overhead would make it several times slower than the single step.

A diverged member is commanded its minimum rotor speeds, zero thrust and torque, the level
attitude and zero rates, flagged ``saturated`` (the fleet's plant stays finite).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import fields, is_dataclass
from typing import Any, NamedTuple, Protocol

import numpy as np

from ..algebra import Motor
from .interface import (
    BatchSetpoint,
    BatchVehicleState,
    Reference,
    Setpoint,
    VehicleState,
)
from .ops import ARRAYS, FLOATS, Ops, Scalar

__all__ = [
    "BatchLawController",
    "Inputs",
    "Law",
    "Outputs",
    "SingleLaw",
    "check_state",
    "inputs_of",
    "setpoint_of",
]

Vec = tuple[Scalar, Scalar, Scalar]


class Inputs(NamedTuple):
    """A measured state as components: time ``t_s`` [s] (common to a batch), ``p`` [m],
    ``v`` [m/s] (world ENU), ``q`` (w, x, y, z) body FLU -> world ENU, ``w`` body rates
    [rad/s] (FLU). A named tuple: built on every step, a frozen dataclass costs ~1 us."""

    t_s: float
    p: Vec
    v: Vec
    q: tuple[Scalar, Scalar, Scalar, Scalar]
    w: Vec


class Outputs(NamedTuple):
    """A law's setpoint as components (fields as :class:`~.interface.Setpoint`): rotor
    speeds [rad/s] (n), thrust [N] and torque (3) [N m] the allocation produces, desired
    attitude (4), body-rate feed-forward (3) [rad/s], saturated, the law's collective thrust
    before allocation [N] (a named tuple, as :class:`Inputs`)."""

    rotor_speeds: Sequence[Scalar]
    thrust: Scalar
    torque: Vec
    q_d: Sequence[Scalar]
    w_d: Vec
    saturated: Scalar
    collective_thrust: Scalar


class Law(Protocol):
    """A law on components: its constants fixed at construction (per member), its memory
    an immutable state."""

    name: str
    n_rotors: int

    def initial(self) -> Any:
        """The law state before the first step."""

    def advance(self, law: Any, x: Inputs, ref: Reference) -> tuple[Outputs, Any, Any]:
        """One step: outputs, the next law state, diagnostics."""

    def idle_speeds(self) -> Scalar:
        """The minimum rotor speed [rad/s] of each member (a diverged member's command)."""


def inputs_of(state: VehicleState) -> Inputs:
    """One vehicle's state as floats (``tolist`` is the fast way out of numpy)."""
    return Inputs(
        float(state.t_s),
        tuple(state.p_enu.tolist()),
        tuple(state.v_enu.tolist()),
        tuple(state.q_enu_flu.tolist()),
        tuple(state.w_flu.tolist()),
    )


def setpoint_of(out: Outputs) -> Setpoint:
    """The :class:`~.interface.Setpoint` of one vehicle's outputs."""
    return Setpoint(
        rotor_speeds_rad_s=np.array(out.rotor_speeds),
        thrust_n=float(out.thrust),
        torque_flu_nm=np.array(out.torque),
        q_enu_flu_d=np.array(out.q_d),
        w_flu_d=np.array(out.w_d),
        saturated=bool(out.saturated),
        collective_thrust_n=float(out.collective_thrust),
    )


def check_state(state: VehicleState) -> None:
    """Raise ValueError naming the field if the state holds a NaN or an infinity."""
    total = state.t_s + state.p_enu.sum() + state.v_enu.sum()
    total += state.q_enu_flu.sum() + state.w_flu.sum()
    if not math.isfinite(float(total)):
        for name in ("t_s", "p_enu", "v_enu", "q_enu_flu", "w_flu"):
            if not np.all(np.isfinite(getattr(state, name))):
                raise ValueError(f"non-finite state.{name}: {getattr(state, name)!r}")
        raise ValueError("non-finite state")


class SingleLaw:
    """Mixin: a :class:`Law` (the other base) on one vehicle's floats behind the
    :class:`~.interface.Controller` protocol; ``check(state, ref)`` raises ValueError on an
    input the law refuses (by default :func:`check_state`)."""

    def reset(self) -> None:
        """Forget every internal state."""
        self.state = self.initial()  # type: ignore[attr-defined]
        self._diag: Any = None

    def diagnostics(self) -> Any:
        """Internals of the last :meth:`update` (None before the first)."""
        return self._diag

    def check(self, state: VehicleState, ref: Reference) -> None:
        """Raise ValueError on a state or reference the law cannot step."""
        check_state(state)

    def update(self, state: VehicleState, ref: Reference) -> Setpoint:
        """One control step: measured state + reference -> setpoint."""
        self.check(state, ref)
        out, self.state, self._diag = self.advance(self.state, inputs_of(state), ref)  # type: ignore[attr-defined]
        return setpoint_of(out)


def _batch_inputs(state: BatchVehicleState) -> Inputs:
    """N states as (N,) components (contiguous rows of (k, N) arrays)."""
    rows = [
        tuple(np.ascontiguousarray(np.asarray(a, dtype=float).T))
        for a in (state.p_enu, state.v_enu, state.q_enu_flu, state.w_flu)
    ]
    return Inputs(float(state.t_s), *rows)


def _columns(comps: Sequence[Scalar], n: int) -> np.ndarray:
    """Components (floats or (N,) arrays) -> an (N, k) array."""
    out = np.empty((n, len(comps)))
    for i, c in enumerate(comps):
        out[:, i] = c
    return out


def _finite(*groups: Sequence[Scalar]) -> np.ndarray | bool:
    """Per member: every component of every group finite (one pass, a sum per member)."""
    total: Any = 0.0
    for g in groups:
        for c in g:
            total = total + c * 0.0  # 0 for a finite component, nan otherwise
    return np.isfinite(total) if isinstance(total, np.ndarray) else math.isfinite(total)


class BatchLawController:
    """N members of one law stepped at once (the :class:`~.interface.BatchController`
    protocol). ``make_law(ops)`` builds the law for all N members on ``ops`` (called with
    :data:`~.ops.FLOATS` when N = 1)."""

    def __init__(self, name: str, n: int, make_law: Callable[[Ops], Law]) -> None:
        if n < 1:
            raise ValueError(f"a batch needs at least one member, got {n}")
        self.name = name
        self.n = n
        self._ops = FLOATS if n == 1 else ARRAYS
        self.law = make_law(self._ops)
        idle = np.asarray(self.law.idle_speeds(), dtype=float)
        self._idle_speeds = np.broadcast_to(idle, (n,)).copy()
        self.reset()

    def reset(self) -> None:
        """Every member back to its initial state; the divergence latch cleared."""
        self.state = self.law.initial()
        self._diverged = np.zeros(self.n, dtype=bool)
        self._started = np.zeros(self.n, dtype=bool)
        self._diagnostics: Any = None

    def diverged(self) -> np.ndarray:
        """(N,) bool: members whose state or law went non-finite (latched until reset)."""
        return self._diverged.copy()

    def diagnostics(self) -> Any:
        """The law's diagnostics of the last step (components; None before the first)."""
        return self._diagnostics

    def update(
        self, state: BatchVehicleState, ref: Reference, active: np.ndarray | None = None
    ) -> BatchSetpoint:
        """One step of all members; non-finite members latched, never raised; ``active``
        as :meth:`~.interface.BatchController.update` (a member's first active step is the
        law's first step: where others run already it is stepped from the initial state)."""
        if len(state) != self.n:
            raise ValueError(f"batch of {self.n} members stepped with {len(state)} states")
        act = _active(active, self._started)
        if self._ops is FLOATS:
            return self._update_one(state, ref, bool(act[0]))
        if not act.any():
            return _idle_setpoint(self._idle_speeds, self.law.n_rotors)
        x = _batch_inputs(state)
        with np.errstate(all="ignore"):
            out, nxt, diag = self._advance(self.state, x, ref)
            fresh = act & ~self._started
            if fresh.any() and self._started.any():
                # members starting now take the first step of the law, the others go on
                first = self._advance(self.law.initial(), x, ref)
                out, nxt, diag = _merge(fresh, first, (out, nxt, diag))
        self._started |= act
        self.state, self._diagnostics = nxt, diag
        return self._setpoint(out, x, act)

    def _update_one(self, state: BatchVehicleState, ref: Reference, act: bool) -> BatchSetpoint:
        """A batch of one: the float law, its outputs as (1, ...) arrays (few numpy calls:
        this is the single law's cost plus a few microseconds)."""
        if not act or self._diverged[0]:
            return _idle_setpoint(self._idle_speeds, self.law.n_rotors)
        self._started[0] = True
        x = inputs_of(state[0])
        out = None
        if _finite(x.p, x.v, x.q, x.w):
            out, nxt, diag = self._advance(self.state, x, ref)
        if out is not None:
            q = x.q
            norm2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]
            scalars = (out.thrust, out.collective_thrust)
            if 0.25 < norm2 < 4.0 and _finite(
                out.rotor_speeds, out.torque, out.q_d, out.w_d, scalars
            ):
                self.state, self._diagnostics = nxt, diag
                return BatchSetpoint(
                    np.array([out.rotor_speeds], dtype=float),
                    np.array([float(out.thrust)]),
                    np.array([out.torque], dtype=float),
                    np.array([out.q_d], dtype=float),
                    np.array([out.w_d], dtype=float),
                    np.array([bool(out.saturated)]),
                    np.array([float(out.collective_thrust)]),
                )
        self._diverged[0] = True
        return _idle_setpoint(self._idle_speeds, self.law.n_rotors)

    def _advance(self, law: Any, x: Inputs, ref: Reference) -> tuple[Outputs | None, Any, Any]:
        if self._ops is not FLOATS:  # arrays carry nan and inf per member
            return self.law.advance(law, x, ref)
        try:
            return self.law.advance(law, x, ref)
        except (ValueError, ZeroDivisionError, OverflowError):  # a non-finite float step
            return None, law, None

    def _setpoint(self, out: Outputs, x: Inputs, act: np.ndarray) -> BatchSetpoint:
        n, idle = self.n, self._idle_speeds
        q = x.q
        norm2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]
        ok = _finite(x.p, x.v, x.w, out.rotor_speeds, out.torque, out.q_d, out.w_d)
        ok = ok & _finite((out.thrust, out.collective_thrust)) & (norm2 > 0.25) & (norm2 < 4.0)
        self._diverged |= act & np.logical_not(ok)
        sp = BatchSetpoint(
            _columns(out.rotor_speeds, n),
            _columns((out.thrust,), n)[:, 0],
            _columns(out.torque, n),
            _columns(out.q_d, n),
            _columns(out.w_d, n),
            _columns((out.saturated,), n)[:, 0].astype(bool),
            _columns((out.collective_thrust,), n)[:, 0],
        )
        bad = self._diverged | ~act
        if bad.any():
            idle_sp = _idle_setpoint(idle[bad], self.law.n_rotors)
            for f in fields(BatchSetpoint):
                getattr(sp, f.name)[bad] = getattr(idle_sp, f.name)
        return sp


def _active(active: np.ndarray | None, started: np.ndarray) -> np.ndarray:
    """The (N,) active mask; ValueError if it stops a member that has started."""
    if active is None:
        return np.ones(started.shape, dtype=bool)
    act = np.asarray(active, dtype=bool)
    if act.shape != started.shape:
        raise ValueError(f"active has shape {act.shape}, the batch {started.shape}")
    if (started & ~act).any():
        raise ValueError("a started member steps at every call (active False after its start)")
    return act


def _merge(mask: np.ndarray, a: Any, b: Any) -> Any:
    """Per member: ``a`` where ``mask``, else ``b``, through nested law states, outputs and
    diagnostics (dataclasses, named and plain tuples, (..., N) arrays, batched motors)."""
    if a is None or b is None or isinstance(a, bool | int | str):
        return a
    if isinstance(a, float) and isinstance(b, float) and a == b:  # shared (the time stamp)
        return a
    if isinstance(a, Motor):
        return Motor(np.where(mask[:, None], a.coeffs, b.coeffs))
    if is_dataclass(a):
        return type(a)(*(_merge(mask, getattr(a, f.name), getattr(b, f.name)) for f in fields(a)))
    if hasattr(a, "_fields"):  # a named tuple
        return type(a)(*(_merge(mask, x, y) for x, y in zip(a, b, strict=True)))
    if isinstance(a, tuple | list):
        return type(a)(_merge(mask, x, y) for x, y in zip(a, b, strict=True))
    return np.where(mask, a, b)


def _idle_setpoint(idle: np.ndarray, n_rotors: int) -> BatchSetpoint:
    """Every member idle: minimum rotor speeds ``idle`` (N,), zero wrench and rates, level."""
    n = idle.shape[0]
    q_d = np.zeros((n, 4))
    q_d[:, 0] = 1.0
    return BatchSetpoint(
        np.repeat(idle[:, None], n_rotors, axis=1),
        np.zeros(n),
        np.zeros((n, 3)),
        q_d,
        np.zeros((n, 3)),
        np.ones(n, dtype=bool),
        np.zeros(n),
    )
