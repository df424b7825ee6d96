"""Motors of the motor algebra G+(3,0,1) (paper sec. 2.1-2.5 and 3) as immutable value types.

Basis and component order (the paper's, eq. 7), ``coeffs`` shape (..., 8)::

    [1, e23, e31, e12, e41, e42, e43, I_m]      I_m = e1234,  e4^2 = 0

A motor is ``M = (a0 + a) + I_m (b0 + b)`` (eq. 30) with ``a = a1 e23 + a2 e31 + a3 e12`` and
``I_m b = b1 e41 + b2 e42 + b3 e43``: coeffs ``[a0, a1, a2, a3, b1, b2, b3, b0]``.
A 6-bivector is ``(e23, e31, e12 | e41, e42, e43)``, shape (..., 6): rotation part first, dual
(translation) part second.

Conventions (details and the paper's sign slips in docs/algebra.md):

- World vectors are z-up ENU/FLU (see frames.py); ``S{}`` (sec. 3) maps e1, e2, e3 to e23, e31,
  e12, so a 3-bivector and its vector have the same three numbers.
- Points ``x`` embed as ``X = 1 + I_m S{x}``; a motor acts as ``X -> M X ~bar(M)`` (eq. 31),
  which for ``M = T R`` is the rigid map ``x -> R(q) x + t``. Lines act as ``l -> M l ~M``
  (eq. 34).
- Hamilton ``q = (w, x, y, z)`` is the rotor ``w - x e23 - y e31 - z e12`` (i, j, k = -e23,
  -e31, -e12); ``T = 1 + I_m S{t}/2`` translates by ``+t`` (eq. 17). Hence a right-handed
  rotation by ``theta`` about unit axis ``n`` is ``exp(-theta/2 S{n})`` and a twist (angular
  velocity ``w``, linear velocity ``v``) is the bivector ``(-w | v)`` (``twist_to_bivector``).
- ``A * B`` applies ``B`` first: ``(A * B).to_matrix() == A.to_matrix() @ B.to_matrix()``.
- ``log`` returns the half-angle bivector (eq. 33) and ``exp`` the plain exponential, so
  ``exp(log(M)) == M`` up to the sign of ``M`` (``log`` takes the sign with ``a0 >= 0``).

Two internal paths, chosen by shape: a single motor is a tuple of 8 Python floats (fast for
8 numbers), a batch is a read-only array of shape (8, *batch). Every formula is written once
on components that support ``+``, ``-`` and ``*`` and so serves floats and arrays alike.
Geometric methods (``apply``, ``to_matrix``, ``rotation_quaternion``, ``translation``) assume
unit motors (``M ~M = 1``); every constructor returns unit motors, ``normalized()`` makes one.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "BASIS",
    "Motor",
    "S",
    "S_inv",
    "bivector_to_twist",
    "body_velocity",
    "commutator",
    "join_bivector",
    "line_from_point_direction",
    "motor_rate",
    "space_velocity",
    "split_bivector",
    "twist_to_bivector",
]

#: Blade of each coefficient, in storage order (eq. 7).
BASIS = ("1", "e23", "e31", "e12", "e41", "e42", "e43", "I")

FloatArray = NDArray[np.float64]
#: Components of one motor (8 floats) or of a batch (8 arrays / an array of shape (8, ...)).
Comps = Any

#: Batches larger than this are multiplied in chunks that stay in the L2 cache.
_CHUNK = 8192
#: Below this half-angle [rad] exp/log use the Taylor series of sin(x)/x and k(x).
_SERIES_BELOW = 0.1

_SIGN_REVERSE = (1.0, -1.0, -1.0, -1.0, -1.0, -1.0, -1.0, 1.0)
_SIGN_BAR = (1.0, 1.0, 1.0, 1.0, -1.0, -1.0, -1.0, -1.0)
_SIGN_REVERSE_BAR = (1.0, -1.0, -1.0, -1.0, 1.0, 1.0, 1.0, -1.0)


# --------------------------------------------------------------------------------------------
# Formulas on components, written once for floats and arrays
# --------------------------------------------------------------------------------------------


def _mul(a: Comps, b: Comps) -> tuple:
    """Geometric product of two even elements, component order of the module docstring."""
    a0, a1, a2, a3, a4, a5, a6, a7 = a
    b0, b1, b2, b3, b4, b5, b6, b7 = b
    # real part: (a0 + a)(b0 + b) with e23 e31 = -e12: the cross product enters with a minus
    c0 = a0 * b0
    c0 -= a1 * b1
    c0 -= a2 * b2
    c0 -= a3 * b3
    c1 = a0 * b1
    c1 += a1 * b0
    c1 -= a2 * b3
    c1 += a3 * b2
    c2 = a0 * b2
    c2 += a2 * b0
    c2 -= a3 * b1
    c2 += a1 * b3
    c3 = a0 * b3
    c3 += a3 * b0
    c3 -= a1 * b2
    c3 += a2 * b1
    # dual part: R_a R'_b + R'_a R_b (eq. 29), R' = (b0 + b) = components (7, 4, 5, 6)
    c4 = a0 * b4
    c4 += a4 * b0
    c4 += a1 * b7
    c4 += a7 * b1
    c4 -= a2 * b6
    c4 += a3 * b5
    c4 -= a5 * b3
    c4 += a6 * b2
    c5 = a0 * b5
    c5 += a5 * b0
    c5 += a2 * b7
    c5 += a7 * b2
    c5 -= a3 * b4
    c5 += a1 * b6
    c5 -= a6 * b1
    c5 += a4 * b3
    c6 = a0 * b6
    c6 += a6 * b0
    c6 += a3 * b7
    c6 += a7 * b3
    c6 -= a1 * b5
    c6 += a2 * b4
    c6 -= a4 * b2
    c6 += a5 * b1
    c7 = a0 * b7
    c7 += a7 * b0
    c7 -= a1 * b4
    c7 -= a4 * b1
    c7 -= a2 * b5
    c7 -= a5 * b2
    c7 -= a3 * b6
    c7 -= a6 * b3
    return c0, c1, c2, c3, c4, c5, c6, c7


def _translation(c: Comps) -> tuple:
    """t = 2 (R' ~R) of M = T R (cf. eq. 22): 2 (a0 b - b0 a + b x a)."""
    a0, a1, a2, a3, b1, b2, b3, b0 = c
    return (
        2.0 * (a0 * b1 - b0 * a1 + b2 * a3 - b3 * a2),
        2.0 * (a0 * b2 - b0 * a2 + b3 * a1 - b1 * a3),
        2.0 * (a0 * b3 - b0 * a3 + b1 * a2 - b2 * a1),
    )


def _rotate(c: Comps, x: Any, y: Any, z: Any) -> tuple:
    """R x R~ on the vector (x, y, z): x - 2 a0 (a x v) + 2 a x (a x v)."""
    a0, a1, a2, a3 = c[0], c[1], c[2], c[3]
    qx = 2.0 * (a2 * z - a3 * y)
    qy = 2.0 * (a3 * x - a1 * z)
    qz = 2.0 * (a1 * y - a2 * x)
    return (
        x - a0 * qx + (a2 * qz - a3 * qy),
        y - a0 * qy + (a3 * qx - a1 * qz),
        z - a0 * qz + (a1 * qy - a2 * qx),
    )


def _matrix_rows(c: Comps) -> tuple:
    """The 9 entries of R(q), row-major, q = (a0, -a1, -a2, -a3) Hamilton."""
    w, x, y, z = c[0], -c[1], -c[2], -c[3]
    return (
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - z * w),
        2.0 * (x * z + y * w),
        2.0 * (x * y + z * w),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - x * w),
        2.0 * (x * z - y * w),
        2.0 * (y * z + x * w),
        1.0 - 2.0 * (x * x + y * y),
    )


def _scale_dual(c: Comps, alpha: Any, beta: Any) -> tuple:
    """M (alpha + I_m beta): real part alpha a, dual part alpha R' + beta a."""
    a0, a1, a2, a3, b1, b2, b3, b0 = c
    return (
        alpha * a0,
        alpha * a1,
        alpha * a2,
        alpha * a3,
        alpha * b1 + beta * a1,
        alpha * b2 + beta * a2,
        alpha * b3 + beta * a3,
        alpha * b0 + beta * a0,
    )


def _norm2(c: Comps) -> tuple:
    """M ~M = s + I_m p (eqs. 25-26): s = |a|^2, p = 2 (a0 b0 + a.b)."""
    a0, a1, a2, a3, b1, b2, b3, b0 = c
    s = a0 * a0 + a1 * a1 + a2 * a2 + a3 * a3
    p = 2.0 * (a0 * b0 + a1 * b1 + a2 * b2 + a3 * b3)
    return s, p


class _Floats:
    """The few functions exp/log need, for Python floats (``numpy`` serves arrays)."""

    sqrt = staticmethod(math.sqrt)
    sin = staticmethod(math.sin)
    cos = staticmethod(math.cos)
    arctan2 = staticmethod(math.atan2)

    @staticmethod
    def where(cond: bool, a: float, b: float) -> float:
        return a if cond else b


def _sinc_k(phi: Any, xp: Any) -> tuple:
    """sin(phi)/phi and k = (phi cos phi - sin phi)/phi^3, series below 0.1 rad, phi >= 0."""
    small = phi < _SERIES_BELOW
    p2 = phi * phi
    if xp is _Floats and not small:  # one motor: only the side taken (the same floats)
        sin, cos = math.sin(phi), math.cos(phi)
        return sin / phi, (phi * cos - sin) / (phi * phi * phi)
    s_series = 1.0 - p2 / 6.0 * (1.0 - p2 / 20.0 * (1.0 - p2 / 42.0 * (1.0 - p2 / 72.0)))
    k_series = -1.0 / 3.0 + p2 * (1.0 / 30.0 - p2 * (1.0 / 840.0 - p2 * (1 / 45360 - p2 / 3991680)))
    if xp is _Floats:
        return s_series, k_series
    safe = xp.where(small, 1.0, phi)
    sin, cos = xp.sin(safe), xp.cos(safe)
    sinc = xp.where(small, s_series, sin / safe)
    k = xp.where(small, k_series, (safe * cos - sin) / (safe * safe * safe))
    return sinc, k


def _exp(bv: Comps, xp: Any) -> tuple:
    """exp(u + I_m v) of a 6-bivector (eq. 17), phi = |u|, w = u.v.

    exp = cos phi + s u + I_m (s v + w k u - w s) with s = sin(phi)/phi and
    k = (phi cos phi - sin phi)/phi^3 (the dual-angle expansion of eqs. 12-16).
    """
    u1, u2, u3, v1, v2, v3 = bv
    phi = xp.sqrt(u1 * u1 + u2 * u2 + u3 * u3)
    w = u1 * v1 + u2 * v2 + u3 * v3
    s, k = _sinc_k(phi, xp)
    wk = w * k
    return (
        xp.cos(phi),
        s * u1,
        s * u2,
        s * u3,
        s * v1 + wk * u1,
        s * v2 + wk * u2,
        s * v3 + wk * u3,
        -(w * s),
    )


def _log(c: Comps, xp: Any) -> tuple:
    """Inverse of ``_exp`` on unit motors, taking the sign of M with a0 >= 0 (eq. 33)."""
    if xp is _Floats and c[0] >= 0.0:  # one motor, the sign kept: 1.0 * x is x
        a0, a1, a2, a3, b1, b2, b3, b0 = c
    else:
        sign = xp.where(c[0] < 0.0, -1.0, 1.0)
        a0, a1, a2, a3, b1, b2, b3, b0 = (sign * x for x in c)
    n = xp.sqrt(a1 * a1 + a2 * a2 + a3 * a3)
    phi = xp.arctan2(n, a0)  # half angle in [0, pi/2], accurate near 0 and pi/2
    has_axis = n > 0.0
    # phi/|a| (= 1/sinc phi); for a = 0 the limit 1/a0 (nan for the zero motor)
    r = xp.where(has_axis, phi / xp.where(has_axis, n, 1.0), 1.0 / xp.where(a0 > 0.0, a0, np.nan))
    _, k = _sinc_k(phi, xp)
    u1, u2, u3 = r * a1, r * a2, r * a3
    w = -(r * b0)
    wk = w * k
    return u1, u2, u3, r * (b1 - wk * u1), r * (b2 - wk * u2), r * (b3 - wk * u3)


# --------------------------------------------------------------------------------------------
# Batch plumbing
# --------------------------------------------------------------------------------------------


def _batch_shape(c: Comps) -> tuple[int, ...]:
    return () if type(c) is tuple else c.shape[1:]


def _stack(comps: Sequence[Any], shape: tuple[int, ...]) -> FloatArray:
    """Components (arrays or floats) -> one array of shape (len(comps), *shape)."""
    out = np.empty((len(comps), *shape))
    for i, x in enumerate(comps):
        out[i] = x
    return out


def _batched(f: Callable[..., Sequence[Any]], n_out: int, *operands: Comps) -> FloatArray:
    """``f(*operands)`` -> array (n_out, *shape) for batches, in chunks of ``_CHUNK``.

    ``operands`` are component sequences (tuples of floats or arrays, or (k, ...) arrays)
    that broadcast together. Large equal-shape batches run in chunks so that the
    temporaries stay in cache (and below malloc's mmap threshold: fresh pages cost a fault
    each on this VM).
    """
    comps = [x for op in operands for x in op]
    shape = np.broadcast_shapes(*(np.shape(x) for x in comps))
    n = math.prod(shape)
    out = np.empty((n_out, *shape))
    if n <= _CHUNK or any(np.shape(x) not in ((), shape) for x in comps):
        for i, x in enumerate(f(*operands)):
            out[i] = x
        return out
    flat = [tuple(x if np.ndim(x) == 0 else np.reshape(x, n) for x in op) for op in operands]
    of = out.reshape(n_out, n)
    for s in range(0, n, _CHUNK):
        sl = slice(s, s + _CHUNK)
        part = [tuple(x if np.ndim(x) == 0 else x[sl] for x in op) for op in flat]
        for i, x in enumerate(f(*part)):
            of[i, sl] = x
    return out


def _product(a: Comps, b: Comps) -> Comps:
    """``_mul`` for any mix of single and batch (chunked for large batches)."""
    if type(a) is tuple and type(b) is tuple:
        return _mul(a, b)
    return _batched(_mul, 8, a, b)


def _exp_np(bv: Comps) -> tuple:
    return _exp(bv, np)


def _log_np(c: Comps) -> tuple:
    return _log(c, np)


def _apply_point(c: Comps, p: Comps) -> tuple:
    """R x + t of the point components ``p = (x, y, z)``."""
    rx, ry, rz = _rotate(c, *p)
    tx, ty, tz = _translation(c)
    return rx + tx, ry + ty, rz + tz


def _as_float_array(x: ArrayLike, last: int | None, name: str) -> FloatArray:
    arr = np.asarray(x, dtype=float)
    if last is not None and (arr.ndim == 0 or arr.shape[-1] != last):
        raise ValueError(f"{name} must have shape (..., {last}), got {arr.shape}")
    return arr


def _comps_of(arr: FloatArray) -> Comps:
    """(..., k) array -> k floats (shape (k,)) or k component arrays."""
    if arr.ndim == 1:
        return tuple(arr.tolist())
    return tuple(np.moveaxis(arr, -1, 0))


def _shape_tuple(shape: int | tuple[int, ...]) -> tuple[int, ...]:
    return (int(shape),) if np.ndim(shape) == 0 else tuple(int(n) for n in shape)


def _to_last_axis(comps: Sequence[Any]) -> FloatArray:
    """k floats or k arrays -> array (..., k)."""
    if isinstance(comps[0], float):
        return np.array(comps)
    shape = np.broadcast_shapes(*(np.shape(x) for x in comps))
    return np.moveaxis(_stack(comps, shape), 0, -1)


# --------------------------------------------------------------------------------------------
# The value type
# --------------------------------------------------------------------------------------------


class Motor:
    """Unit (or general) motors of G+(3,0,1), batched over leading axes, immutable.

    ``Motor(coeffs)`` takes coefficients of shape (..., 8) in the order
    ``[1, e23, e31, e12, e41, e42, e43, I_m]`` (copied). ``A * B`` is the geometric product
    (apply ``B``, then ``A``); shapes broadcast like numpy.
    """

    __slots__ = ("_c",)
    __array_ufunc__ = None  # ndarray * Motor is not elementwise: leave it to Motor
    _c: Comps

    def __init__(self, coeffs: ArrayLike) -> None:
        arr = _as_float_array(coeffs, 8, "Motor coeffs")
        if arr.ndim == 1:
            self._c = tuple(arr.tolist())
        else:
            c = np.ascontiguousarray(np.moveaxis(arr, -1, 0))
            if c is arr or np.shares_memory(c, arr):
                c = c.copy()
            c.flags.writeable = False
            self._c = c

    @classmethod
    def _wrap(cls, c: Comps) -> Motor:
        """A motor around components (tuple of 8 floats, or a fresh (8, ...) array)."""
        m = object.__new__(cls)
        if type(c) is not tuple:
            if c.ndim == 1:  # a batch of shape () from indexing
                c = tuple(c.tolist())
            else:
                c.flags.writeable = False
        m._c = c
        return m

    @classmethod
    def from_floats(cls, comps: Sequence[float]) -> Motor:
        """One motor from its 8 coefficients as Python floats, taken as they are (no round
        trip through numpy: the laws' float form builds several motors per step)."""
        return cls._wrap(tuple(comps))

    @classmethod
    def _from_comps(cls, comps: Sequence[Any]) -> Motor:
        """A motor from 8 components (floats, or arrays that broadcast together)."""
        if all(type(x) is float for x in comps):
            return cls._wrap(tuple(comps))
        shape = np.broadcast_shapes(*(np.shape(x) for x in comps))
        if shape == ():
            return cls._wrap(tuple(float(x) for x in comps))
        return cls._wrap(_stack(comps, shape))

    # ---- constructors ------------------------------------------------------------------------

    @classmethod
    def identity(cls, shape: int | tuple[int, ...] = ()) -> Motor:
        """The identity motor 1, of batch shape ``shape``."""
        shape = _shape_tuple(shape)
        if shape == ():
            return cls._wrap((1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
        c = np.zeros((8, *shape))
        c[0] = 1.0
        return cls._wrap(c)

    @classmethod
    def from_rotation_translation(cls, q_wxyz: ArrayLike, t: ArrayLike) -> Motor:
        """``M = T R`` for the rigid map x -> R(q) x + t.

        ``q_wxyz`` (..., 4) Hamilton, scalar first (normalised here), ``t`` (..., 3) [m].
        """
        q = _as_float_array(q_wxyz, 4, "q_wxyz")
        q = q / np.linalg.norm(q, axis=-1, keepdims=True)
        w, x, y, z = _comps_of(q)
        tx, ty, tz = _comps_of(_as_float_array(t, 3, "t"))
        rotor = (w, -x, -y, -z, 0.0, 0.0, 0.0, 0.0)
        half_t = (1.0, 0.0, 0.0, 0.0, 0.5 * tx, 0.5 * ty, 0.5 * tz, 0.0)
        return cls._from_comps(_mul(half_t, rotor))  # eq. (17): T = 1 + I_m t/2

    @classmethod
    def rotor(cls, axis: ArrayLike, angle: ArrayLike) -> Motor:
        """Right-handed rotation by ``angle`` [rad] about ``axis`` (..., 3) through the origin.

        Eq. (8) ``R = cos(angle/2) + sin(angle/2) n`` with the bivector ``n = -S{axis/|axis|}``
        (the sign that matches Hamilton quaternions, see module docstring).
        """
        ax = _as_float_array(axis, 3, "axis")
        ax = ax / np.linalg.norm(ax, axis=-1, keepdims=True)
        half = 0.5 * np.asarray(angle, dtype=float)
        s = np.sin(half)[..., None]
        c = np.cos(half)
        shape = np.broadcast_shapes(ax.shape[:-1], c.shape)
        n1, n2, n3 = _comps_of(np.broadcast_to(-s * ax, (*shape, 3)))
        c = np.broadcast_to(c, shape)
        c = float(c) if c.ndim == 0 else c
        return cls._from_comps((c, n1, n2, n3, 0.0, 0.0, 0.0, 0.0))

    @classmethod
    def translator(cls, t: ArrayLike) -> Motor:
        """Translation by ``t`` (..., 3) [m]: ``T = 1 + I_m S{t}/2`` (eq. 17)."""
        tx, ty, tz = _comps_of(_as_float_array(t, 3, "t"))
        return cls._from_comps((1.0, 0.0, 0.0, 0.0, 0.5 * tx, 0.5 * ty, 0.5 * tz, 0.0))

    @classmethod
    def screw(
        cls, direction: ArrayLike, point: ArrayLike, angle: ArrayLike, distance: ArrayLike
    ) -> Motor:
        """Screw motion: rotate right-handed by ``angle`` [rad] about the line through ``point``
        (..., 3) [m] with ``direction`` (..., 3), and slide ``distance`` [m] along ``direction``.

        Eqs. (10)-(11) with ``n = -S{direction}``, ``l = n + I_m (n x point)`` and the paper's
        ``d = -distance`` (its ``t_S = d n``).
        """
        d = _as_float_array(direction, 3, "direction")
        n = -d / np.linalg.norm(d, axis=-1, keepdims=True)
        n1, n2, n3 = _comps_of(n)
        m1, m2, m3 = _comps_of(np.cross(n, _as_float_array(point, 3, "point")))  # eq. (10)
        half = 0.5 * np.asarray(angle, dtype=float)
        ac, as_ = np.cos(half), np.sin(half)
        dh = -0.5 * np.asarray(distance, dtype=float)  # d/2 of the paper
        acd = ac * dh
        # eq. (11): (a_c - I_m a_s d/2) + (a_s + I_m a_c d/2)(n + I_m m)
        return cls._from_comps(
            (
                ac,
                as_ * n1,
                as_ * n2,
                as_ * n3,
                as_ * m1 + acd * n1,
                as_ * m2 + acd * n2,
                as_ * m3 + acd * n3,
                -as_ * dh,
            )
        )

    @classmethod
    def from_matrix(cls, T: ArrayLike) -> Motor:
        """From homogeneous transforms (..., 4, 4) (or (..., 3, 4)) of rigid maps."""
        m = np.asarray(T, dtype=float)
        if m.ndim < 2 or m.shape[-2] not in (3, 4) or m.shape[-1] != 4:
            raise ValueError(f"T must have shape (..., 4, 4), got {m.shape}")
        return cls.from_rotation_translation(_quat_from_matrix(m[..., :3, :3]), m[..., :3, 3])

    @classmethod
    def exp(cls, bivector: ArrayLike) -> Motor:
        """``exp(B)`` of 6-bivectors (..., 6) ``(e23, e31, e12 | e41, e42, e43)`` (eqs. 16-17).

        Exact for non-simple bivectors; ``exp(-theta/2 S{n})`` rotates by ``theta`` about
        ``n``, ``exp(I_m S{t}/2)`` translates by ``t``.
        """
        b = _as_float_array(bivector, 6, "bivector")
        bv = _comps_of(b)
        if b.ndim == 1:
            return cls._wrap(_exp(bv, _Floats))
        return cls._wrap(_batched(_exp_np, 8, bv))

    @classmethod
    def exp_components(cls, bivector: Sequence[Any]) -> Motor:
        """:meth:`exp` of a 6-bivector given as 6 components: Python floats (one motor) or
        arrays that broadcast together (a batch of that shape)."""
        u1, u2, u3, v1, v2, v3 = bivector
        if type(u1) is type(u2) is type(u3) is type(v1) is type(v2) is type(v3) is float:
            return cls._wrap(_exp(bivector, _Floats))
        return cls._wrap(_batched(_exp_np, 8, bivector))

    @classmethod
    def from_bivector(cls, bivector: ArrayLike) -> Motor:
        """The even element ``0 + B + 0 I_m`` of a 6-bivector (..., 6) (not a unit motor).

        For products with lines and velocities, e.g. ``M * Motor.from_bivector(V)``.
        """
        u1, u2, u3, v1, v2, v3 = _comps_of(_as_float_array(bivector, 6, "bivector"))
        return cls._from_comps((0.0, u1, u2, u3, v1, v2, v3, 0.0))

    @classmethod
    def random(
        cls,
        shape: int | tuple[int, ...] = (),
        rng: np.random.Generator | int | None = None,
        translation_scale: float = 1.0,
    ) -> Motor:
        """Uniformly random rotations with N(0, translation_scale^2) translations [m]."""
        shape = _shape_tuple(shape)
        rng = np.random.default_rng(rng)
        q = rng.standard_normal((*shape, 4))
        t = translation_scale * rng.standard_normal((*shape, 3))
        return cls.from_rotation_translation(q, t)

    # ---- array behaviour ---------------------------------------------------------------------

    @property
    def coeffs(self) -> FloatArray:
        """Coefficients (..., 8) ``[1, e23, e31, e12, e41, e42, e43, I_m]`` (read-only)."""
        c = np.array(self._c) if type(self._c) is tuple else np.moveaxis(self._c, 0, -1)
        c.flags.writeable = False
        return c

    @property
    def shape(self) -> tuple[int, ...]:
        """Batch shape; () for a single motor."""
        return _batch_shape(self._c)

    @property
    def single(self) -> bool:
        """Whether this is one motor (shape ())."""
        return type(self._c) is tuple

    def __len__(self) -> int:
        if self.single:
            raise TypeError("a single motor has no len()")
        return self.shape[0]

    def __getitem__(self, index: Any) -> Motor:
        if self.single:
            raise TypeError("a single motor cannot be indexed")
        idx = index if isinstance(index, tuple) else (index,)
        return Motor._wrap(np.array(self._c[(slice(None), *idx)]))

    def __repr__(self) -> str:
        if self.single:
            return "Motor([" + ", ".join(f"{x:.6g}" for x in self._c) + "])"
        return f"Motor(shape={self.shape})"

    # ---- algebra -----------------------------------------------------------------------------

    def __mul__(self, other: Motor) -> Motor:
        """Geometric product ``self other`` (composition: ``other`` acts first)."""
        if not isinstance(other, Motor):
            return NotImplemented
        a, b = self._c, other._c
        if type(a) is tuple and type(b) is tuple:
            m = object.__new__(Motor)
            m._c = _mul(a, b)
            return m
        return Motor._wrap(_product(a, b))

    def _signed(self, signs: tuple[float, ...]) -> Motor:
        c = self._c
        if type(c) is tuple:
            return Motor._wrap(tuple(s * x for s, x in zip(signs, c, strict=True)))
        return Motor._wrap(c * np.array(signs).reshape((8,) + (1,) * (c.ndim - 1)))

    def reverse(self) -> Motor:
        """``~M = (a0 - a) + I_m (b0 - b)`` (eq. 31); the inverse of a unit motor."""
        c = self._c
        if type(c) is tuple:  # one motor: the signs written out (the same floats)
            return Motor._wrap((c[0], -c[1], -c[2], -c[3], -c[4], -c[5], -c[6], c[7]))
        return self._signed(_SIGN_REVERSE)

    def dual_conjugate(self) -> Motor:
        """``bar M = (a0 + a) - I_m (b0 + b)`` (eq. 31)."""
        return self._signed(_SIGN_BAR)

    def reverse_dual_conjugate(self) -> Motor:
        """``~bar M = (a0 - a) - I_m (b0 - b)`` (eq. 31); acts on points ``X -> M X ~bar M``."""
        return self._signed(_SIGN_REVERSE_BAR)

    def norm(self) -> FloatArray | float:
        """Real norm ``sqrt(<M ~M>_0) = |a|`` (eq. 25); shape (...)."""
        s, _ = _norm2(self._c)
        return math.sqrt(s) if self.single else np.sqrt(s)

    def norm_squared(self) -> FloatArray:
        """``M ~M = s + I_m p`` (eqs. 25-26) as (..., 2) ``(s, p)``; ``(1, 0)`` for unit motors."""
        return _to_last_axis(_norm2(self._c))

    def normalized(self) -> Motor:
        """``M (M ~M)^(-1/2)``: the unit motor satisfying both eqs. (27) and (28)."""
        s, p = _norm2(self._c)
        inv_sqrt = 1.0 / (math.sqrt(s) if self.single else np.sqrt(s))
        # (s + I_m p)^(-1/2) = s^(-1/2) (1 - I_m p / (2 s))
        return Motor._from_comps(_scale_dual(self._c, inv_sqrt, -0.5 * p * inv_sqrt / s))

    def inverse(self) -> Motor:
        """``M^-1 = ~M (M ~M)^-1`` (eq. 3 for motors)."""
        s, p = _norm2(self._c)
        rev = self.reverse()._c
        return Motor._from_comps(_scale_dual(rev, 1.0 / s, -p / (s * s)))

    def log(self) -> FloatArray:
        """Half-angle bivector (..., 6) with ``exp(log M) = +-M`` (eq. 33).

        For ``M = exp(B)`` with rotation half-angle ``|B_rot| < pi/2`` (rotation angle < pi)
        ``log(M) = B``. The sign of M with ``a0 >= 0`` is taken, so ``|log(M)_rot| <= pi/2``.
        """
        c = self._c
        if type(c) is tuple:
            return np.array(_log(c, _Floats))
        return np.moveaxis(_batched(_log_np, 6, c), 0, -1)

    def log_components(self) -> Comps:
        """:meth:`log` as 6 components: a tuple of floats for one motor, a (6, ...) array
        for a batch."""
        c = self._c
        if type(c) is tuple:
            return _log(c, _Floats)
        return _batched(_log_np, 6, c)

    @property
    def components(self) -> Comps:
        """The 8 coefficients as components: a tuple of floats for one motor, an (8, ...)
        read-only array for a batch (no copy)."""
        return self._c

    def bivector(self) -> FloatArray:
        """The grade-2 part (..., 6) ``(e23, e31, e12 | e41, e42, e43)``."""
        return _to_last_axis(self._c[1:7])

    # ---- geometry ----------------------------------------------------------------------------

    def rotation_quaternion(self) -> FloatArray:
        """Hamilton (w, x, y, z) of the rotation of a unit motor, shape (..., 4)."""
        c = self._c
        return _to_last_axis((c[0], -c[1], -c[2], -c[3]))

    def translation(self) -> FloatArray:
        """Translation ``t`` [m] of the rigid map x -> R x + t of a unit motor, (..., 3)."""
        return _to_last_axis(_translation(self._c))

    def translation_body(self) -> FloatArray:
        """``t_S = 2 ~R_s R'_s`` (eq. 22) of ``M = R_s T_s``: ``R^T t`` [m], (..., 3)."""
        c = self._c
        rev = (c[0], -c[1], -c[2], -c[3])
        return _to_last_axis(_rotate(rev, *_translation(c)))

    def to_matrix(self) -> FloatArray:
        """Homogeneous transform (..., 4, 4) of the rigid map of a unit motor."""
        c = self._c
        out = np.zeros((*self.shape, 4, 4))
        rows = _matrix_rows(c)
        for i in range(9):
            out[..., i // 3, i % 3] = rows[i]
        for i, ti in enumerate(_translation(c)):
            out[..., i, 3] = ti
        out[..., 3, 3] = 1.0
        return out

    def apply(self, points: ArrayLike) -> FloatArray:
        """``x -> R x + t`` on points (..., 3) [m], i.e. ``X -> M X ~bar M`` with
        ``X = 1 + I_m S{x}``; motor and point batch shapes broadcast."""
        p = _as_float_array(points, 3, "points")
        c = self._c
        if type(c) is tuple and p.ndim > 1:  # one motor, many points: BLAS
            m = self.to_matrix()
            return p @ m[:3, :3].T + m[:3, 3]
        if type(c) is tuple:
            return np.array(_apply_point(c, _comps_of(p)))
        return np.moveaxis(_batched(_apply_point, 3, c, _comps_of(p)), 0, -1)

    def apply_lines(self, lines: ArrayLike) -> FloatArray:
        """``l -> M l ~M`` (eq. 34) on line 6-bivectors (..., 6), see
        ``line_from_point_direction``."""
        ln = _as_float_array(lines, 6, "lines")
        l1, l2, l3, l4, l5, l6 = _comps_of(ln)
        c = self._c
        out = _mul(_mul(c, (0.0, l1, l2, l3, l4, l5, l6, 0.0)), self.reverse()._c)
        return _to_last_axis(out[1:7])


def _quat_from_matrix(m: FloatArray) -> FloatArray:
    """Rotation matrices (..., 3, 3) -> Hamilton (w, x, y, z), Shepperd's method."""
    m00, m01, m02 = m[..., 0, 0], m[..., 0, 1], m[..., 0, 2]
    m10, m11, m12 = m[..., 1, 0], m[..., 1, 1], m[..., 1, 2]
    m20, m21, m22 = m[..., 2, 0], m[..., 2, 1], m[..., 2, 2]
    cands = np.stack(
        [
            np.stack([1 + m00 + m11 + m22, m21 - m12, m02 - m20, m10 - m01], axis=-1),
            np.stack([m21 - m12, 1 + m00 - m11 - m22, m01 + m10, m02 + m20], axis=-1),
            np.stack([m02 - m20, m01 + m10, 1 - m00 + m11 - m22, m12 + m21], axis=-1),
            np.stack([m10 - m01, m02 + m20, m12 + m21, 1 - m00 - m11 + m22], axis=-1),
        ],
        axis=-2,
    )
    best = np.argmax(np.stack([m00 + m11 + m22, m00, m11, m22], axis=-1), axis=-1)
    q = np.take_along_axis(cands, best[..., None, None], axis=-2)[..., 0, :]
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


# --------------------------------------------------------------------------------------------
# Bivector helpers (sec. 3)
# --------------------------------------------------------------------------------------------


def S(bivector3: ArrayLike) -> FloatArray:
    """``S{}``: 3-bivector (e23, e31, e12) -> vector of R^3 (e1, e2, e3), shape (..., 3).

    The paper defines the pair by ``v I_E``, which sends e1, e2, e3 to e23, e31, e12, so in this
    component order both directions copy the three numbers.
    """
    return _as_float_array(bivector3, 3, "bivector3").copy()


def S_inv(vector: ArrayLike) -> FloatArray:
    """``S^-1{}``: vector (..., 3) -> 3-bivector (e23, e31, e12), ``v I_E``."""
    return _as_float_array(vector, 3, "vector").copy()


def split_bivector(bivector: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """(..., 6) -> rotation part (e23, e31, e12) and dual part (e41, e42, e43), each (..., 3)."""
    b = _as_float_array(bivector, 6, "bivector")
    return b[..., :3].copy(), b[..., 3:].copy()


def join_bivector(rotation: ArrayLike, dual: ArrayLike) -> FloatArray:
    """``rotation + I_m dual`` from two (..., 3) parts -> (..., 6)."""
    r = _as_float_array(rotation, 3, "rotation")
    d = _as_float_array(dual, 3, "dual")
    return np.concatenate(np.broadcast_arrays(r, d), axis=-1)


def twist_to_bivector(omega: ArrayLike, v: ArrayLike) -> FloatArray:
    """Angular velocity [rad/s] and linear velocity [m/s] (..., 3) -> bivector ``(-omega | v)``.

    With ``V = twist_to_bivector(w_body, v_body)`` the motor obeys ``M' = 1/2 M V``
    (eq. 41, body frame); with world-frame ``w`` and ``v_s = v_origin + t x w``,
    ``M' = 1/2 V M`` (eq. 39, space frame).
    """
    return join_bivector(-_as_float_array(omega, 3, "omega"), v)


def bivector_to_twist(bivector: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Inverse of ``twist_to_bivector``: (..., 6) -> (omega, v), each (..., 3)."""
    r, d = split_bivector(bivector)
    return -r, d


def commutator(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Commutator product ``a x_ b = (a b - b a)/2`` of 6-bivectors (..., 6) (sec. 3).

    ``(u + I_m u') x_ (v + I_m v') = -(u x v) - I_m (u x v' + u' x v)`` (cross products of
    the coefficient triples).
    """
    u, up = split_bivector(a)
    v, vp = split_bivector(b)
    return join_bivector(-np.cross(u, v), -(np.cross(u, vp) + np.cross(up, v)))


def line_from_point_direction(point: ArrayLike, direction: ArrayLike) -> FloatArray:
    """Line 6-bivector ``n + I_m (n x p)`` through ``point`` [m] along unit ``direction``.

    ``n = S^-1{direction}``; the moment ``n x p`` is the one of eqs. (9)-(10). A motor moves
    it with ``apply_lines`` exactly as it moves the points of the line.
    """
    d = _as_float_array(direction, 3, "direction")
    n = d / np.linalg.norm(d, axis=-1, keepdims=True)
    p = _as_float_array(point, 3, "point")
    return join_bivector(n, np.cross(n, p))


def motor_rate(M: Motor, V_body: ArrayLike) -> FloatArray:
    """``M' = 1/2 M V`` (eq. 41) as coefficients (..., 8), ``V`` the body-frame velocity.

    With the space-frame ``V_S = 2 M' ~M`` (eq. 39) the rate is ``1/2 V_S M`` instead.
    """
    return 0.5 * (M * Motor.from_bivector(V_body)).coeffs


def body_velocity(M: Motor, M_dot: ArrayLike) -> FloatArray:
    """Body-frame velocity bivector ``V = 2 ~M M'`` (..., 6) from ``M'`` (..., 8)."""
    return 2.0 * (M.reverse() * Motor(M_dot)).bivector()


def space_velocity(M: Motor, M_dot: ArrayLike) -> FloatArray:
    """Space-frame velocity bivector ``V_S = 2 M' ~M`` (..., 6) (eq. 39) from ``M'`` (..., 8)."""
    return 2.0 * (Motor(M_dot) * M.reverse()).bivector()
