"""Control allocation: collective thrust + body torques -> rotor forces and speeds.

Any rotor layout (body FLU, SI units). Rotor i at ``r_i`` [m] with unit axis ``a_i`` and
spin ``s_i`` (+1: rotor angular velocity along +a_i) producing ``F_i = b w_i^2`` [N] gives

- collective thrust along body +z:  ``T = sum_i a_iz F_i``;
- body torque: ``tau = sum_i (r_i x a_i - s_i (c / b) a_i) F_i`` (the drag torque of a rotor
  is ``c w_i^2 = (c / b) F_i`` against its spin).

This is the paper's sec. 5 allocation matrix written for a general layout; for the paper's
"+" quad it is exactly the matrix of sec. 5 with the typo of its row 2 corrected and with
c acting on w_i^2 (see ``docs/derivation.md``). The wrench matrix ``A`` (4, n) maps the
rotor forces to ``(T, tau_x, tau_y, tau_z)``; the allocation is its pseudo-inverse.

Saturation keeps attitude first: when the unconstrained forces leave
``[b w_min^2, b w_max^2]`` the collective thrust is moved (down or up) first, then the yaw
torque is scaled down, then roll and pitch; ``Allocation.saturated`` reports any of it.
The allocation is written once on components (:mod:`.ops`): one vehicle's floats
(n is small) or a batch's (N,) arrays, each member its own layout (:class:`BatchAllocator`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np

from mcopter_offboard.config import VehicleConfig

from .ops import ARRAYS, FLOATS, Ops, Scalar, stack

__all__ = ["Allocation", "Allocator", "BatchAllocator", "Layout", "wrench_matrix"]

_EPS = 1e-12


def wrench_matrix(vehicle: VehicleConfig) -> np.ndarray:
    """(4, n) map from rotor forces F_i [N] to (T [N], tau_flu [N m]) of the layout."""
    kappa = vehicle.drag_coefficient / vehicle.thrust_coefficient
    cols = []
    for rotor in vehicle.rotors:
        r = np.asarray(rotor.position_m, dtype=float)
        a = np.asarray(rotor.axis, dtype=float)
        tau = np.cross(r, a) - rotor.spin * kappa * a
        cols.append([a[2], tau[0], tau[1], tau[2]])
    return np.array(cols, dtype=float).T


@dataclass(frozen=True, slots=True)
class Allocation:
    """Result of one allocation.

    ``forces_n`` (n,) rotor thrusts [N], ``rotor_speeds_rad_s`` (n,) [rad/s],
    ``thrust_n`` and ``torque_flu_nm`` (3,) the wrench the forces actually produce (body
    FLU), ``saturated`` True when the request was changed to fit the rotor limits.
    """

    forces_n: np.ndarray
    rotor_speeds_rad_s: np.ndarray
    thrust_n: float
    torque_flu_nm: np.ndarray
    saturated: bool


@dataclass(frozen=True, slots=True)
class Layout:
    """What the allocation needs of a layout, as components (floats, or (N,) arrays).

    ``u_t``, ``u_x``, ``u_y``, ``u_z`` the columns of the pseudo-inverse (thrust share,
    roll, pitch, yaw per rotor), ``rows`` the 4 rows of the wrench matrix, rotor limits
    ``f_min``/``f_max`` [N] and ``omega_min``/``omega_max`` [rad/s], ``b`` [N s^2].
    """

    u_t: tuple[Scalar, ...]
    u_x: tuple[Scalar, ...]
    u_y: tuple[Scalar, ...]
    u_z: tuple[Scalar, ...]
    rows: tuple[tuple[Scalar, ...], ...]
    f_min: Scalar
    f_max: Scalar
    b: Scalar
    omega_min: Scalar
    omega_max: Scalar

    @property
    def n(self) -> int:
        return len(self.u_t)


def _layout(vehicle: VehicleConfig) -> tuple[Layout, np.ndarray]:
    """The layout of one vehicle (floats) and its wrench matrix; ValueError if degenerate."""
    a = wrench_matrix(vehicle)
    if np.linalg.matrix_rank(a, tol=1e-9) < 4:
        raise ValueError(
            "rotor layout cannot produce independent thrust, roll, pitch and yaw "
            f"(wrench matrix rank {np.linalg.matrix_rank(a, tol=1e-9)} < 4)"
        )
    pinv = np.linalg.pinv(a)
    if np.any(pinv[:, 0] <= _EPS):
        raise ValueError("rotor layout: some rotor gets no share of the collective thrust")
    b = float(vehicle.thrust_coefficient)
    cols = [tuple(float(x) for x in pinv[:, k]) for k in range(4)]
    layout = Layout(
        *cols,
        rows=tuple(tuple(float(x) for x in row) for row in a),
        f_min=b * vehicle.omega_min_rad_s**2,
        f_max=b * vehicle.omega_max_rad_s**2,
        b=b,
        omega_min=float(vehicle.omega_min_rad_s),
        omega_max=float(vehicle.omega_max_rad_s),
    )
    return layout, a


#: ``allocate_parts``' result: forces [N] and speeds [rad/s] per rotor, the produced
#: thrust [N] and body torque (3,) [N m], whether the request was changed.
Parts = tuple[list[Scalar], list[Scalar], Scalar, tuple[Scalar, Scalar, Scalar], Scalar]


def allocate_parts(
    lay: Layout, thrust: Scalar, torque: Sequence[Scalar], ops: Ops = FLOATS
) -> Parts:
    """Rotor forces and speeds for ``thrust`` [N] and body torque [N m] (components)."""
    tx, ty, tz = torque
    ut, ux, uy, uz = lay.u_t, lay.u_x, lay.u_y, lay.u_z
    rng = range(lay.n)
    forces = [ut[i] * thrust + ux[i] * tx + uy[i] * ty + uz[i] * tz for i in rng]
    lo, hi = forces[0], forces[0]
    for f in forces[1:]:
        lo, hi = ops.minimum(lo, f), ops.maximum(hi, f)
    inside = (lo >= lay.f_min - 1e-9) & (hi <= lay.f_max + 1e-9)
    # inside the limits: the forces give exactly the request (A A^+ = I, rank 4)
    b = lay.b
    w = [ops.sqrt(ops.maximum(f, 0.0) / b) for f in forces]
    if ops.all(inside):
        return forces, w, thrust, (tx, ty, tz), inside & False
    if not ops.batched:
        return _saturated(lay, thrust, tx, ty, tz, ops)
    # a batch: only the members outside the limits are saturated, the others keep the solve
    n = inside.shape[0]
    out = [np.array(np.broadcast_to(x, (n,))) for x in (*forces, *w, thrust, tx, ty, tz)]
    idx = np.flatnonzero(~inside)
    f_s, w_s, t_s, tq_s, _ = _saturated(
        _take(lay, idx), out[2 * lay.n][idx], *(c[idx] for c in out[2 * lay.n + 1 :]), ops
    )
    for dst, src in zip(out, (*f_s, *w_s, t_s, *tq_s), strict=True):
        dst[idx] = src
    k = lay.n
    return out[:k], out[k : 2 * k], out[2 * k], tuple(out[2 * k + 1 :]), ~inside  # type: ignore[return-value]


def _saturated(lay: Layout, thrust: Scalar, tx: Scalar, ty: Scalar, tz: Scalar, ops: Ops) -> Parts:
    """The attitude-first solve of a request outside the rotor limits."""
    ux, uy, uz = lay.u_x, lay.u_y, lay.u_z
    rng = range(lay.n)
    rp = [ux[i] * tx + uy[i] * ty for i in rng]
    yw = [uz[i] * tz for i in rng]
    f_sat = [
        ops.minimum(ops.maximum(x, lay.f_min), lay.f_max)
        for x in _saturate(lay, thrust, rp, yw, ops)
    ]
    w_sat = [
        ops.minimum(ops.maximum(ops.sqrt(x / lay.b), lay.omega_min), lay.omega_max) for x in f_sat
    ]
    wrench = [_dot(row, f_sat) for row in lay.rows]
    return f_sat, w_sat, wrench[0], (wrench[1], wrench[2], wrench[3]), True


def _take(tree: object, idx: np.ndarray) -> object:
    """The members ``idx`` of a layout (or of a nested tuple of its leaves)."""
    if isinstance(tree, Layout):
        return Layout(*(_take(getattr(tree, f.name), idx) for f in fields(Layout)))
    if isinstance(tree, tuple):
        return tuple(_take(x, idx) for x in tree)
    return tree[..., idx] if isinstance(tree, np.ndarray) else tree


def _dot(row: Sequence[Scalar], f: Sequence[Scalar]) -> Scalar:
    total = row[0] * f[0]
    for r, x in zip(row[1:], f[1:], strict=True):
        total = total + r * x
    return total


def _thrust_window(lay: Layout, torque_part: list[Scalar], ops: Ops) -> tuple[Scalar, Scalar]:
    """Interval of collective thrust for which ``u_t T + torque_part`` fits the limits."""
    t_lo, t_hi = -math.inf, math.inf
    for u, r in zip(lay.u_t, torque_part, strict=True):
        t_lo = ops.maximum(t_lo, (lay.f_min - r) / u)
        t_hi = ops.minimum(t_hi, (lay.f_max - r) / u)
    return t_lo, t_hi


def _max_scale(lay: Layout, fixed: list[Scalar], scaled: list[Scalar], ops: Ops) -> Scalar:
    """Largest s in [0, 1] such that some thrust fits ``fixed + s scaled``.

    Feasible iff for every pair (i, j): (f_min - fixed_i - s scaled_i) / u_i <=
    (f_max - fixed_j - s scaled_j) / u_j, each linear in s.
    """
    s_max = 1.0
    never = False  # some pair fails at every s
    u = lay.u_t
    for i in range(lay.n):
        for j in range(lay.n):
            # c0 + c1 s <= 0
            c0 = (lay.f_min - fixed[i]) / u[i] - (lay.f_max - fixed[j]) / u[j]
            c1 = -scaled[i] / u[i] + scaled[j] / u[j]
            never = never | ((c0 > 0.0) & (c1 >= 0.0))
            rising = c1 > _EPS
            s_max = ops.where(rising, ops.minimum(s_max, -c0 / ops.where(rising, c1, 1.0)), s_max)
    return ops.where(never, 0.0, ops.maximum(0.0, s_max))


def _saturate(
    lay: Layout, thrust: Scalar, rp: list[Scalar], yw: list[Scalar], ops: Ops
) -> list[Scalar]:
    n = range(lay.n)
    torque_part = [rp[i] + yw[i] for i in n]
    t_lo, t_hi = _thrust_window(lay, torque_part, ops)
    short = t_lo > t_hi  # full torques do not fit: scale yaw, then roll/pitch
    if ops.any(short):
        s_yaw = _max_scale(lay, rp, yw, ops)
        s_rp = _max_scale(lay, [0.0] * lay.n, rp, ops)
        yaw_left = s_yaw > 0.0
        scaled = [ops.where(yaw_left, rp[i] + s_yaw * yw[i], s_rp * rp[i]) for i in n]
        torque_part = [ops.where(short, scaled[i], torque_part[i]) for i in n]
        t_lo, t_hi = _thrust_window(lay, torque_part, ops)
        corner = t_lo > t_hi  # numerical corner: meet in the middle
        mid = 0.5 * (t_lo + t_hi)
        t_lo, t_hi = ops.where(corner, mid, t_lo), ops.where(corner, mid, t_hi)
    t_new = ops.minimum(ops.maximum(thrust, t_lo), t_hi)
    return [lay.u_t[i] * t_new + torque_part[i] for i in n]


class Allocator:
    """Pseudo-inverse allocation with attitude-first saturation for one vehicle layout."""

    def __init__(self, vehicle: VehicleConfig) -> None:
        self.layout, self._a = _layout(vehicle)
        self.n = self.layout.n
        self.b = self.layout.b
        self.f_min, self.f_max = self.layout.f_min, self.layout.f_max
        self.omega_min, self.omega_max = self.layout.omega_min, self.layout.omega_max

    @property
    def matrix(self) -> np.ndarray:
        """The (4, n) wrench matrix (a copy)."""
        return self._a.copy()

    @property
    def max_thrust_n(self) -> float:
        """Collective thrust with every rotor at its maximum [N]."""
        return self.f_max * sum(self.layout.rows[0])

    def parts(self, thrust_n: float, torque_flu_nm: Sequence[float]) -> Parts:
        """:func:`allocate_parts` on floats; ValueError if the request is not finite."""
        tx, ty, tz = (float(torque_flu_nm[0]), float(torque_flu_nm[1]), float(torque_flu_nm[2]))
        thrust = float(thrust_n)
        if not math.isfinite(thrust + tx + ty + tz):
            raise ValueError(
                f"allocation: non-finite request thrust={thrust!r}, torque={(tx, ty, tz)!r}"
            )
        return allocate_parts(self.layout, thrust, (tx, ty, tz))

    def allocate(self, thrust_n: float, torque_flu_nm: Sequence[float]) -> Allocation:
        """Rotor forces and speeds for ``thrust_n`` [N] and body torque [N m].

        Raises ValueError if the request is not finite.
        """
        forces, w, thrust, torque, saturated = self.parts(thrust_n, torque_flu_nm)
        return Allocation(np.array(forces), np.array(w), thrust, np.array(torque), saturated)


class BatchAllocator:
    """:class:`Allocator` for N members at once, each its own vehicle layout (same rotor
    count); requests and results are (N,) components (a non-finite request gives a
    non-finite member, never an error)."""

    def __init__(self, vehicles: Sequence[VehicleConfig]) -> None:
        layouts = [_layout(v)[0] for v in vehicles]
        if len({lay.n for lay in layouts}) != 1:
            raise ValueError("batch allocation: members have different rotor counts")
        self.layout = Layout(*stack([_fields(lay) for lay in layouts]))
        self.n = layouts[0].n

    def parts(self, thrust_n: np.ndarray, torque_flu_nm: Sequence[np.ndarray]) -> Parts:
        """:func:`allocate_parts` on (N,) arrays."""
        return allocate_parts(self.layout, thrust_n, torque_flu_nm, ARRAYS)


def _fields(lay: Layout) -> tuple:
    return (lay.u_t, lay.u_x, lay.u_y, lay.u_z, lay.rows, lay.f_min, lay.f_max, lay.b,
            lay.omega_min, lay.omega_max)  # fmt: skip
