"""The growable Cholesky factor (shape._model.factor): row appends against a batch factorisation."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray

from heftkit.errors import NumericalError
from heftkit.shape import ThinPlateKernel
from heftkit.shape._model.factor import IncrementalCholesky

NOISE = 1e-4


def kernel_matrix(n: int, seed: int) -> NDArray[np.float64]:
    """A thin-plate kernel matrix of n random points in a 0.6 m cube, plus noise."""
    X = np.random.default_rng(seed).uniform(-0.3, 0.3, (n, 3))
    K = ThinPlateKernel(1.5)(X, check=False)
    K[np.diag_indices_from(K)] += NOISE
    return K


def grown(K: NDArray[np.float64], n0: int, blocks: list[int]) -> IncrementalCholesky:
    f = IncrementalCholesky(1e-3, 1.5**3 / 12)
    f.reset(K[:n0, :n0], np.full(n0, NOISE))
    s = n0
    for k in blocks:
        f.append(K[:s, s : s + k], K[s : s + k, s : s + k], np.full(k, NOISE))
        s += k
    return f


@settings(max_examples=25, deadline=None)
@given(
    n0=st.integers(1, 40),
    blocks=st.lists(st.integers(1, 13), min_size=1, max_size=8),
    seed=st.integers(0, 10_000),
)
def test_appends_match_batch_factor_and_inverse(n0: int, blocks: list[int], seed: int) -> None:
    n = n0 + sum(blocks)
    K = kernel_matrix(n, seed)
    f = grown(K, n0, blocks)
    L = np.linalg.cholesky(K)
    assert f.n == n
    np.testing.assert_allclose(f.L, L, rtol=0, atol=1e-9 * np.abs(L).max())
    np.testing.assert_allclose(f.inverse() @ L, np.eye(n), rtol=0, atol=1e-7)
    assert np.all(np.triu(f.inverse(), 1) == 0.0)


def test_growth_past_capacity_keeps_factor_and_inverse() -> None:
    K = kernel_matrix(300, 3)
    f = grown(K, 250, [6] * 8 + [2])  # crosses the 256-row initial buffer
    L = np.linalg.cholesky(K)
    np.testing.assert_allclose(f.L, L, rtol=0, atol=1e-9)
    np.testing.assert_allclose(f.inverse() @ L, np.eye(300), rtol=0, atol=1e-7)


def test_new_rows_solve_extends_a_forward_substitution() -> None:
    K = kernel_matrix(60, 4)
    b = np.random.default_rng(5).standard_normal(60)
    f = grown(K, 54, [])
    z = f.solve(b[:54])
    f.append(K[:54, 54:], K[54:, 54:], np.full(6, NOISE))
    expect = np.linalg.solve(np.linalg.cholesky(K), b)
    np.testing.assert_allclose(np.concatenate([z, f.new_rows_solve(z, b[54:])]), expect, atol=1e-8)


def test_indefinite_block_raises_and_keeps_the_factor() -> None:
    K = kernel_matrix(20, 6)
    f = grown(K, 14, [])
    K22 = K[14:, 14:].copy()
    K22[2, 2] = -1.0
    with pytest.raises(NumericalError, match="row 16"):
        f.append(K[:14, 14:], K22, np.full(6, NOISE))
    assert f.n == 14
    f.append(K[:14, 14:], K[14:, 14:], np.full(6, NOISE))  # still usable
    np.testing.assert_allclose(f.L, np.linalg.cholesky(K), atol=1e-9)


def test_near_duplicate_point_trips_the_pivot_floor() -> None:
    X = np.random.default_rng(7).uniform(-0.3, 0.3, (10, 3))
    X = np.vstack([X, X[3] + 1e-12])  # a repeated point without noise: pivot ~ rounding
    K = ThinPlateKernel(1.5)(X, check=False)
    K[np.diag_indices(11)] += 1e-14
    f = IncrementalCholesky(1e-3, 1.5**3 / 12)
    f.reset(K[:10, :10], np.full(10, 1e-14))
    with pytest.raises(NumericalError, match="row 10"):
        f.append(K[:10, 10:], K[10:, 10:], np.full(1, 1e-14))
    assert f.n == 10


def test_delete_then_append_matches_batch() -> None:
    K = kernel_matrix(40, 8)
    f = grown(K, 30, [6, 4])
    f.delete(np.array([5, 31, 32]))
    keep = np.setdiff1d(np.arange(40), [5, 31, 32])
    Kk = K[np.ix_(keep, keep)]
    L = np.linalg.cholesky(Kk)
    np.testing.assert_allclose(f.L, L, atol=1e-9)
    np.testing.assert_allclose(f.inverse() @ L, np.eye(37), atol=1e-7)


@pytest.mark.skipif(sys.platform != "linux", reason="counts minor page faults (getrusage)")
def test_appends_after_a_growth_fault_in_no_pages() -> None:
    """The buffers are written when they are allocated, so appending rows into the room
    they leave touches no fresh page: without that, each 6-row append at n ≈ 500 faulted
    in 12-14 pages (two buffers, rows of ~4.6 KiB), inside the add."""
    import resource

    n0, k, steps = 500, 6, 12
    K = kernel_matrix(n0 + k * steps, 8)
    f = IncrementalCholesky(1e-3, 1.5**3 / 12)
    f.reset(K[:n0, :n0], np.full(n0, NOISE))
    f.append(K[:n0, n0 : n0 + k], K[n0 : n0 + k, n0 : n0 + k], np.full(k, NOISE))  # grows
    assert f._buf.shape[0] >= n0 + k * steps  # room for every later append
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for s in range(n0 + k, n0 + k * steps, k):
        f.append(K[:s, s : s + k], K[s : s + k, s : s + k], np.full(k, NOISE))
    faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before
    assert faults < 2 * (steps - 1)  # lazily mapped buffers: >= 12 per append
    np.testing.assert_allclose(f.L @ f.L.T, K[: f.n, : f.n], atol=1e-10)
