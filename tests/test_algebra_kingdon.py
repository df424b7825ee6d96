"""An independent oracle: kingdon's Algebra(3, 0, 1) with an explicit basis map.

kingdon names blades with e0^2 = 0 and sorted indices. The map to the paper's basis
(field-facts; verified below on the full multiplication table) is::

    1 -> e,  e23 -> e23,  e31 -> -e13,  e12 -> e12,
    e41 -> e01,  e42 -> e02,  e43 -> e03,  I_m = e1 e2 e3 e4 -> -e0123.

Points of our convention ``x -> X = 1 + I_m S^-1(x)`` correspond to the PGA trivector
``e123 + x e023 + y e031 + z e012`` moved by the ordinary sandwich ``M P ~M``.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from kingdon import Algebra

from mcopter_offboard.algebra import Motor

PROPS = settings(max_examples=200, deadline=None)
ALG = Algebra(3, 0, 1)

# (kingdon blade, sign) for each of our 8 coefficients
MAP = [
    ("e", 1),
    ("e23", 1),
    ("e13", -1),
    ("e12", 1),
    ("e01", 1),
    ("e02", 1),
    ("e03", 1),
    ("e0123", -1),
]

even = arrays(np.float64, (8,), elements=st.floats(-2, 2))
quats = arrays(np.float64, (4,), elements=st.floats(-1, 1)).filter(
    lambda q: np.linalg.norm(q) > 0.1
)
vec3 = arrays(np.float64, (3,), elements=st.floats(-10, 10))
motors = st.builds(Motor.from_rotation_translation, quats, vec3)


def to_k(c: np.ndarray):
    """Our coefficients (8,) or (N, 8) -> kingdon even multivector."""
    c = np.asarray(c, dtype=float)
    return ALG.evenmv(**{name: sign * c[..., i] for i, (name, sign) in enumerate(MAP)})


def blade_values(mv) -> dict:
    return dict(zip((ALG.bin2canon[k] for k in mv.keys()), mv.values(), strict=True))  # noqa: SIM118


def from_k(mv) -> np.ndarray:
    v = blade_values(mv)
    odd = [b for b in v if b not in dict(MAP) and np.any(np.asarray(v[b]) != 0)]
    assert not odd, f"odd blades in an even product: {odd}"
    return np.stack(
        np.broadcast_arrays(*(sign * np.asarray(v.get(name, 0.0)) for name, sign in MAP)), axis=-1
    )


def test_basis_map_reproduces_the_multiplication_table() -> None:
    eye = np.eye(8)
    for i in range(8):
        for j in range(8):
            ours = (Motor(eye[i]) * Motor(eye[j])).coeffs
            np.testing.assert_array_equal(
                from_k(to_k(eye[i]) * to_k(eye[j])), ours, err_msg=f"{i},{j}"
            )


def test_basis_map_facts() -> None:
    e23, e41, im = (to_k(np.eye(8)[i]) for i in (1, 4, 7))
    np.testing.assert_array_equal(from_k(im * e23), np.eye(8)[4])  # (e23)* = I_m e23 = e41
    np.testing.assert_array_equal(from_k(im * im), np.zeros(8))  # I_m^2 = 0
    np.testing.assert_array_equal(from_k(e41 * e41), np.zeros(8))  # e4^2 = 0
    np.testing.assert_array_equal(from_k(e23 * e23), -np.eye(8)[0])
    e1, e2, e3, e0 = ALG.blades.e1, ALG.blades.e2, ALG.blades.e3, ALG.blades.e0
    np.testing.assert_array_equal(from_k(e1 * e2 * e3 * e0), np.eye(8)[7])  # I_m = e1 e2 e3 e4


@PROPS
@given(even, even)
def test_product_and_reverse_match_kingdon(a: np.ndarray, b: np.ndarray) -> None:
    np.testing.assert_allclose((Motor(a) * Motor(b)).coeffs, from_k(to_k(a) * to_k(b)), atol=1e-13)
    np.testing.assert_allclose(Motor(a).reverse().coeffs, from_k(~to_k(a)), atol=0)


def test_batched_product_matches_kingdon() -> None:
    rng = np.random.default_rng(11)
    a, b = rng.normal(size=(1000, 8)), rng.normal(size=(1000, 8))
    np.testing.assert_allclose((Motor(a) * Motor(b)).coeffs, from_k(to_k(a) * to_k(b)), atol=1e-13)


def point_k(x: np.ndarray):
    return ALG.trivector(e123=1.0, e023=x[0], e013=-x[1], e012=x[2])


@PROPS
@given(motors, vec3)
def test_point_sandwich_matches_kingdon(M: Motor, x: np.ndarray) -> None:
    K = to_k(M.coeffs)
    v = blade_values(K * point_k(x) * ~K)
    w = v["e123"]
    np.testing.assert_allclose(
        [v["e023"] / w, -v["e013"] / w, v["e012"] / w], M.apply(x), atol=1e-11
    )


@PROPS
@given(motors, arrays(np.float64, (6,), elements=st.floats(-5, 5)))
def test_line_sandwich_matches_kingdon(M: Motor, line: np.ndarray) -> None:
    L = np.r_[0.0, line, 0.0]
    K = to_k(M.coeffs)
    np.testing.assert_allclose(M.apply_lines(line), from_k(K * to_k(L) * ~K)[1:7], atol=1e-11)


@PROPS
@given(vec3, st.permutations([0, 1, 2]))
def test_exp_of_simple_bivectors_matches_kingdon(w: np.ndarray, perm: list[int]) -> None:
    # u.v = 0 exactly (u1 u2 - u2 u1 = 0 in floating point): a simple bivector
    u = np.array([w[0], w[1], 0.0])[perm] / 5.0
    v = np.array([w[1] / 5.0, -w[0] / 5.0, w[2]])[perm]
    B = np.r_[u, v]
    kb = ALG.bivector(**{name: sign * B[i] for i, (name, sign) in enumerate(MAP[1:7])})
    np.testing.assert_allclose(Motor.exp(B).coeffs, from_k(kb.exp()), atol=1e-12)
