"""More independent oracles: matrix exponential, scipy dual quaternions, kingdon's own points.

- ``exp(B) = expm(L_B) 1``, with ``L_B`` the 8x8 matrix of left multiplication by ``B``:
  checks the closed-form exp (non-simple bivectors too) against scipy's Pade ``expm``.
- scipy ``RigidTransform.as_dual_quat`` against our coefficients (docs/algebra.md).
- kingdon's native point ``upoint(x).dual()`` is our point ``-x`` (docs/algebra.md).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.linalg import expm
from scipy.spatial.transform import RigidTransform, Rotation

from mcopter_offboard.algebra import Motor

PROPS = settings(max_examples=200, deadline=None)
EYE = np.eye(8)


def left_matrix(B: np.ndarray) -> np.ndarray:
    """L with L c = (B * Motor(c)).coeffs, from products with the 8 basis elements."""
    Bm = Motor.from_bivector(B)
    return np.stack([(Bm * Motor(EYE[j])).coeffs for j in range(8)], axis=1)


def exp_by_expm(B: np.ndarray) -> np.ndarray:
    return expm(left_matrix(B))[:, 0]


@PROPS
@given(arrays(np.float64, (6,), elements=st.floats(-3, 3)))
def test_exp_matches_matrix_exponential(B: np.ndarray) -> None:
    np.testing.assert_allclose(Motor.exp(B).coeffs, exp_by_expm(B), rtol=0, atol=1e-12)


@pytest.mark.parametrize("theta", [0.0, 1e-15, 1e-8, 1.0, np.pi - 1e-6])
def test_exp_of_non_simple_bivectors_at_the_listed_angles(theta: float) -> None:
    rng = np.random.default_rng(2)
    for _ in range(20):
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        B = np.r_[-theta / 2 * n, rng.normal(size=3)]  # u.v != 0 and v not parallel to u
        np.testing.assert_allclose(Motor.exp(B).coeffs, exp_by_expm(B), rtol=0, atol=1e-13)
        # and back: the log recovers B (rotation angle below pi)
        np.testing.assert_allclose(Motor.exp(B).log(), B, rtol=0, atol=1e-12)


def test_left_matrix_is_the_product() -> None:
    rng = np.random.default_rng(0)
    B, c = rng.normal(size=6), rng.normal(size=8)
    np.testing.assert_allclose(left_matrix(B) @ c, (Motor.from_bivector(B) * Motor(c)).coeffs)


@PROPS
@given(
    arrays(np.float64, (4,), elements=st.floats(-1, 1)).filter(lambda q: np.linalg.norm(q) > 0.1),
    arrays(np.float64, (3,), elements=st.floats(-10, 10)),
)
def test_scipy_dual_quaternion_is_a_sign_pattern_of_ours(q: np.ndarray, t: np.ndarray) -> None:
    c = Motor.from_rotation_translation(q, t).coeffs
    tf = RigidTransform.from_components(t, Rotation.from_quat(q, scalar_first=True))
    dq = tf.as_dual_quat(scalar_first=True)
    ours = np.r_[c[0], -c[1:4], -c[7], c[4:7]]
    sign = 1.0 if np.dot(dq[:4], ours[:4]) > 0 else -1.0  # scipy may return the other sign
    np.testing.assert_allclose(dq, sign * ours, atol=1e-13)


def test_kingdon_native_point_is_our_mirrored_point() -> None:
    from kingdon import Algebra

    alg = Algebra(3, 0, 1)
    rng = np.random.default_rng(4)
    x, t = rng.normal(size=3), rng.normal(size=3)
    # our translator T = 1 + t/2 e41, with e41 -> kingdon e01 (the product isomorphism)
    T = alg.evenmv(e=1.0, e01=t[0] / 2, e02=t[1] / 2, e03=t[2] / 2)
    P = alg.vector(e0=1.0, e1=x[0], e2=x[1], e3=x[2]).dual()  # kingdon's point at x
    Q = T * P * ~T
    v = {alg.bin2canon[k]: val for k, val in zip(Q.keys(), Q.values(), strict=True)}
    moved = np.array([-v["e023"], v["e013"], -v["e012"]]) / v["e123"]
    np.testing.assert_allclose(moved, x - t, atol=1e-13)  # it moves by -t ...
    np.testing.assert_allclose(Motor.translator(t).apply(-x), -x + t, atol=1e-15)  # ... as -x
