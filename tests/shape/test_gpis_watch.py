"""Tests of the watched query set's fast update path (``QueryCache.extend``, ``run_blocks``)."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from heftkit.shape import GPIS, GPISConfig, _threads, _watch
from heftkit.shape._fused import WATCH_TILE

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


# an odd query count: several tiles, a partial last tile, blocks of unequal length
N_QUERY = 3 * WATCH_TILE + 77


@pytest.mark.parametrize("cores", [1, 2, 3])
@pytest.mark.parametrize("tangent_points", [True, False])
def test_watched_set_equals_fresh_prediction_after_many_updates(
    monkeypatch: pytest.MonkeyPatch, cores: int, tangent_points: bool
) -> None:
    """40 single-contact updates (k = 6 or 3 rows), on 1-3 worker threads (also on a 1-core
    machine: the threads then just take turns)."""
    monkeypatch.setattr(_watch, "usable_cores", lambda: cores)
    monkeypatch.setattr(_threads, "usable_cores", lambda: cores)
    rng = np.random.default_rng(11)
    x, nrm = _ellipsoid(rng, 52)
    gp = GPIS(GPISConfig(tangent_points=tangent_points)).fit(x[:12], nrm[:12])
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
    q = _queries(gp, rng, 2 * WATCH_TILE + 5)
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


def test_watched_cache_grows_past_its_capacity() -> None:
    rng = np.random.default_rng(8)
    x, nrm = _ellipsoid(rng, 40)
    gp = GPIS().fit(x[:6], nrm[:6])
    q = _queries(gp, rng, WATCH_TILE + 1)
    gp.watch(q)
    assert gp._watch is not None
    cap = gp._watch._V.shape[0]
    gp.add_contacts(x[6:], nrm[6:])
    assert gp._watch._V.shape[0] > cap
    d_mean, d_var = _max_err(gp, q)
    assert d_mean < 1e-10 and d_var < 1e-10


@pytest.mark.parametrize("cores", [1, 2, 4])
@pytest.mark.parametrize(("n_items", "n_blocks"), [(1, 1), (7, 3), (20, 8), (5, 9), (100, 64)])
def test_run_blocks_covers_every_item_once(
    monkeypatch: pytest.MonkeyPatch, cores: int, n_items: int, n_blocks: int
) -> None:
    monkeypatch.setattr(_threads, "usable_cores", lambda: cores)
    hits = np.zeros(n_items, dtype=int)
    lock = threading.Lock()

    def fn(a: int, b: int) -> None:
        assert 0 <= a < b <= n_items
        with lock:
            hits[a:b] += 1

    _threads.run_blocks(fn, n_items, n_blocks)
    assert np.all(hits == 1)


@pytest.mark.parametrize("cores", [1, 2])
def test_run_blocks_reraises_a_block_error(monkeypatch: pytest.MonkeyPatch, cores: int) -> None:
    monkeypatch.setattr(_threads, "usable_cores", lambda: cores)

    def fn(a: int, b: int) -> None:
        if a <= 5 < b:
            raise ValueError(f"block {a}:{b} failed")

    with pytest.raises(ValueError, match="failed"):
        _threads.run_blocks(fn, 10, 10)
    # the pool is still usable afterwards
    out: list[int] = []
    _threads.run_blocks(lambda a, b: out.extend(range(a, b)), 10, 4)
    assert sorted(out) == list(range(10))
