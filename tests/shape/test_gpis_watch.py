"""Tests of the watched query set's fast update path (the engine's ``watch_extend`` and
``run_blocks``)."""

from __future__ import annotations

import itertools
import threading

import numpy as np
import pytest

from heftkit.shape import GPIS, GPISConfig, ThinPlateKernel, _engine
from heftkit.shape._engine import WATCH_ALIGN, WATCH_TILE

CENTRE = np.array([0.3, -0.1, 0.2])
HALF = np.array([0.12, 0.08, 0.05])


def _ellipsoid(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    u = rng.standard_normal((n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    nrm = u / HALF
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    return CENTRE + u * HALF, nrm


def _queries(gp: GPIS, rng: np.random.Generator, q: int) -> np.ndarray:
    pts = CENTRE + rng.uniform(-1.3, 1.3, (3 * q, 3)) * HALF
    return pts[gp.in_domain(pts)][:q]


def _max_err(gp: GPIS, q: np.ndarray) -> tuple[float, float]:
    w, p = gp.watched_prediction(), gp.predict(q)
    assert w.var is not None and p.var is not None
    return float(np.max(np.abs(w.mean - p.mean))), float(np.max(np.abs(w.var - p.var)))


# an odd query count: blocks of unequal length, not multiples of WATCH_ALIGN (the cut of
# a block into several tiles is tested on the kernel itself below)
N_QUERY = 1613


@pytest.mark.parametrize("threads", [1, 2, 3])
@pytest.mark.parametrize("tangent_points", [True, False])
def test_watched_set_equals_fresh_prediction_after_many_updates(
    threads: int, tangent_points: bool
) -> None:
    """40 single-contact updates (k = 6 or 3 rows), on 1-3 threads (also on a 1-core
    machine: the threads then just take turns)."""
    rng = np.random.default_rng(11)
    x, nrm = _ellipsoid(rng, 52)
    cfg = GPISConfig(tangent_points=tangent_points, n_threads=threads)
    gp = GPIS(cfg).fit(x[:12], nrm[:12])
    q = _queries(gp, rng, N_QUERY)
    assert q.shape[0] == N_QUERY
    gp.watch(q)
    for i in range(12, 52):
        gp.add_contacts(x[i : i + 1], nrm[i : i + 1])
    d_mean, d_var = _max_err(gp, q)
    assert d_mean < 1e-10
    assert d_var < 1e-10


def test_watched_set_with_several_contacts_and_free_sites_at_once() -> None:
    """k = 18 rows (three register groups) in one update, and k = 1 free-space sites."""
    rng = np.random.default_rng(5)
    x, nrm = _ellipsoid(rng, 30)
    gp = GPIS().fit(x[:10], nrm[:10])
    q = _queries(gp, rng, 1029)
    gp.watch(q)
    gp.add_contacts(x[10:13], nrm[10:13])
    d_mean, d_var = _max_err(gp, q)
    assert d_mean < 1e-10 and d_var < 1e-10
    n_before = gp.n_train_
    gp.add_free(CENTRE + rng.uniform(-1.0, 1.0, (40, 3)) * HALF * np.array([1.0, 1.0, 1.6]))
    for i in range(13, 30, 4):
        gp.add_contacts(x[i : i + 4], nrm[i : i + 4])
    assert gp.n_train_ > n_before
    d_mean, d_var = _max_err(gp, q)
    assert d_mean < 1e-10 and d_var < 1e-10


def test_watched_set_stays_exact_when_the_rows_outgrow_twice_the_first_fit() -> None:
    """The cache holds room for twice the rows it was built with; more rows than that (here
    in one update and then one by one) make it grow, and the watched posterior stays exact."""
    rng = np.random.default_rng(8)
    x, nrm = _ellipsoid(rng, 50)
    gp = GPIS().fit(x[:6], nrm[:6])
    q = _queries(gp, rng, 513)
    gp.watch(q)
    n_watched = gp.n_train_
    gp.add_contacts(x[6:30], nrm[6:30])
    for i in range(30, 50):
        gp.add_contacts(x[i : i + 1], nrm[i : i + 1])
    assert gp.n_train_ > 4 * n_watched  # past the first capacity, and past its doubling
    d_mean, d_var = _max_err(gp, q)
    assert d_mean < 1e-10 and d_var < 1e-10


@pytest.mark.parametrize("threads", [1, 2, 4])
@pytest.mark.parametrize(("n_items", "n_blocks"), [(1, 1), (7, 3), (20, 8), (5, 9), (100, 64)])
def test_run_blocks_covers_every_item_once(threads: int, n_items: int, n_blocks: int) -> None:
    hits = np.zeros(n_items, dtype=int)
    lock = threading.Lock()

    def fn(a: int, b: int) -> None:
        assert 0 <= a < b <= n_items
        with lock:
            hits[a:b] += 1

    _engine.run_blocks(fn, n_items, n_blocks, threads)
    assert np.all(hits == 1)


@pytest.mark.parametrize("threads", [1, 2])
def test_run_blocks_reraises_a_block_error(threads: int) -> None:

    def fn(a: int, b: int) -> None:
        if a <= 5 < b:
            raise ValueError(f"block {a}:{b} failed")

    with pytest.raises(ValueError, match="failed"):
        _engine.run_blocks(fn, 10, 10, threads)
    # the pool is still usable afterwards
    out: list[int] = []
    _engine.run_blocks(lambda a, b: out.extend(range(a, b)), 10, 4, threads)
    assert sorted(out) == list(range(10))


def _extend_reference(
    Qt: np.ndarray, X: np.ndarray, R: float, L21: np.ndarray, L22: np.ndarray, V: np.ndarray
) -> np.ndarray:
    K = ThinPlateKernel(R)(X, Qt.T, check=False)
    out: np.ndarray = np.linalg.solve(L22, K - L21 @ V)
    return out


@pytest.mark.parametrize("k", [1, 3, 6, 7, 13])
@pytest.mark.parametrize("tile", [WATCH_ALIGN, 24, 100, WATCH_TILE])
def test_watch_extend_kernel_matches_numpy(k: int, tile: int) -> None:
    """Column ranges cut into one or many tiles (also tiles that are no multiple of
    WATCH_ALIGN), k below, at and above a register group, n not a multiple of 4."""
    rng = np.random.default_rng(k * 1000 + tile)
    n, q, R = 23, 403, 0.7
    V = np.zeros((n + k + 5, q))
    V[:n] = rng.standard_normal((n, q))
    Qt = np.ascontiguousarray(rng.uniform(-0.3, 0.3, (3, q)))
    X = rng.uniform(-0.3, 0.3, (k, 3))
    L21 = rng.standard_normal((k, n))
    L22 = np.tril(rng.standard_normal((k, k))) * 0.3 + 2.0 * np.eye(k)
    z = rng.standard_normal(k)
    mean0, sumsq0 = rng.standard_normal(q), rng.uniform(0.0, 1.0, q)
    mean, sumsq = mean0.copy(), sumsq0.copy()
    edges = [0, 1, 9, 200, 331, q]  # ranges of 1, 8, 191, 131 and 72 columns
    for j0, j1 in itertools.pairwise(edges):
        _engine.watch_extend(
            Qt, X, ThinPlateKernel(R).params, L21, L22, z, V, n, mean, sumsq, j0, j1, tile
        )
    V2 = _extend_reference(Qt, X, R, L21, L22, V[:n])
    np.testing.assert_allclose(V[n : n + k], V2, rtol=0.0, atol=1e-11)
    np.testing.assert_allclose(mean, mean0 + z @ V2, rtol=0.0, atol=1e-11)
    np.testing.assert_allclose(sumsq, sumsq0 + np.sum(V2 * V2, axis=0), rtol=0.0, atol=1e-11)
    assert np.all(V[n + k :] == 0.0)
