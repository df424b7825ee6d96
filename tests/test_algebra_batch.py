"""The chunked batch path (batches larger than one chunk) equals the plain batch path."""

from __future__ import annotations

import numpy as np
import pytest

from mcopter_offboard import algebra
from mcopter_offboard.algebra import Motor

N = 3 * algebra._CHUNK + 17  # several chunks and a ragged tail


def pieces(n: int) -> list[slice]:
    """Slices smaller than one chunk: each runs the unchunked path."""
    step = algebra._CHUNK // 2
    return [slice(s, s + step) for s in range(0, n, step)]


@pytest.fixture(scope="module")
def data() -> dict:
    rng = np.random.default_rng(5)
    return {
        "A": Motor.random(N, rng, translation_scale=4.0),
        "B": Motor.random(N, rng, translation_scale=4.0),
        "a": Motor.random(rng=rng),
        "x": rng.normal(size=(N, 3)),
        "bv": rng.normal(size=(N, 6)),
    }


def test_chunked_product_equals_unchunked(data: dict) -> None:
    A, B, a = data["A"], data["B"], data["a"]
    AB, aB, Aa = (A * B).coeffs, (a * B).coeffs, (A * a).coeffs
    for sl in pieces(N):
        Ap, Bp = Motor(A.coeffs[sl]), Motor(B.coeffs[sl])
        np.testing.assert_array_equal(AB[sl], (Ap * Bp).coeffs)
        np.testing.assert_array_equal(aB[sl], (a * Bp).coeffs)
        np.testing.assert_array_equal(Aa[sl], (Ap * a).coeffs)


def test_chunked_exp_log_apply_equal_unchunked(data: dict) -> None:
    A, x, bv = data["A"], data["x"], data["bv"]
    E, L, P = Motor.exp(bv).coeffs, A.log(), A.apply(x)
    for sl in pieces(N):
        Ap = Motor(A.coeffs[sl])
        np.testing.assert_array_equal(E[sl], Motor.exp(bv[sl]).coeffs)
        np.testing.assert_array_equal(L[sl], Ap.log())
        np.testing.assert_array_equal(P[sl], Ap.apply(x[sl]))


def test_chunked_path_keeps_multi_dimensional_shapes(data: dict) -> None:
    A, B, x = data["A"], data["B"], data["x"]
    n = (N // 2) * 2
    A2, B2 = Motor(A.coeffs[:n].reshape(2, n // 2, 8)), Motor(B.coeffs[:n].reshape(2, n // 2, 8))
    np.testing.assert_array_equal((A2 * B2).coeffs.reshape(n, 8), (A * B).coeffs[:n])
    np.testing.assert_array_equal(A2.log().reshape(n, 6), A.log()[:n])
    np.testing.assert_array_equal(
        A2.apply(x[:n].reshape(2, n // 2, 3)).reshape(n, 3), A.apply(x)[:n]
    )
    # broadcasting shapes (not equal) take the unchunked path and still agree
    C = Motor(A.coeffs[:n].reshape(2, n // 2, 8)) * Motor(B.coeffs[: n // 2])
    np.testing.assert_array_equal(
        C.coeffs[1], (Motor(A.coeffs[n // 2 : n]) * Motor(B.coeffs[: n // 2])).coeffs
    )


def test_large_batch_laws_hold(data: dict) -> None:
    A, B = data["A"], data["B"]
    np.testing.assert_allclose(
        (A * B).to_matrix(), A.to_matrix() @ B.to_matrix(), rtol=0, atol=1e-12
    )
    np.testing.assert_allclose(
        (A * A.reverse()).coeffs, np.broadcast_to(np.eye(8)[0], (N, 8)), atol=1e-13
    )
    ex = Motor.exp(A.log()).coeffs
    assert np.max(np.minimum(np.abs(ex - A.coeffs).max(-1), np.abs(ex + A.coeffs).max(-1))) < 1e-12
