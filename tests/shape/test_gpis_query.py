"""Tests of the chunked cold query path (``_query``, the GIL-free ``trmm``)."""

from __future__ import annotations

import numpy as np
import pytest

from heftkit.shape import GPIS, GPISConfig, _query, _threads
from heftkit.shape._blas import trmm_left_lower

CENTRE = np.array([0.3, -0.1, 0.2])
HALF = np.array([0.12, 0.08, 0.05])


def _model(rng: np.random.Generator, n_contacts: int, **cfg: object) -> GPIS:
    u = rng.standard_normal((n_contacts, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    nrm = u / HALF
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    return GPIS(GPISConfig(**cfg)).fit(CENTRE + u * HALF, nrm)  # type: ignore[arg-type]


def test_trmm_left_lower_matches_numpy_and_checks_layout() -> None:
    rng = np.random.default_rng(0)
    A = np.asfortranarray(rng.standard_normal((37, 37)))
    B = np.asfortranarray(rng.standard_normal((37, 11)))
    expected = np.tril(A) @ B
    out = trmm_left_lower(A, B)
    assert out is B
    np.testing.assert_allclose(out, expected, rtol=1e-13, atol=1e-13)
    with pytest.raises(ValueError, match="Fortran"):
        trmm_left_lower(A, np.ascontiguousarray(rng.standard_normal((37, 11))))
    with pytest.raises(ValueError, match="bad operands"):
        trmm_left_lower(A, np.asfortranarray(rng.standard_normal((36, 11))))
    empty = np.zeros((37, 0), order="F")
    assert trmm_left_lower(A, empty).shape == (37, 0)


@pytest.mark.parametrize("cores", [1, 2, 3])
@pytest.mark.parametrize(("n_query", "chunk_bytes"), [(1, 2**20), (1001, 2**20), (777, 4096)])
def test_chunked_query_equals_dense_posterior(
    monkeypatch: pytest.MonkeyPatch, cores: int, n_query: int, chunk_bytes: int
) -> None:
    """Any number of threads and chunks (also several chunks per thread, a partial last one)
    gives what one chunk on one thread gives; ``watch`` builds the same numbers through its
    own path (``Vᵀ z`` for the mean)."""
    rng = np.random.default_rng(3)
    gp = _model(rng, 20, chunk_bytes=chunk_bytes, min_chunk_rows=1)
    q = CENTRE + rng.uniform(-1.3, 1.3, (3 * n_query, 3)) * HALF
    q = q[gp.in_domain(q)][:n_query]
    one = _model(np.random.default_rng(3), 20, chunk_bytes=2**40)
    monkeypatch.setattr(_threads, "usable_cores", lambda: 1)
    monkeypatch.setattr(_query, "usable_cores", lambda: 1)
    ref = one.predict(q)
    assert ref.var is not None
    mean, var = ref.mean, ref.var
    monkeypatch.setattr(_threads, "usable_cores", lambda: cores)
    monkeypatch.setattr(_query, "usable_cores", lambda: cores)
    p = gp.predict(q)
    assert p.var is not None
    np.testing.assert_allclose(p.mean, mean, rtol=0, atol=1e-12)
    np.testing.assert_allclose(p.var, var, rtol=0, atol=1e-12)
    w = gp.watch(q).watched_prediction()
    assert w.var is not None
    np.testing.assert_allclose(w.mean, mean, rtol=0, atol=1e-10)
    np.testing.assert_allclose(w.var, var, rtol=0, atol=1e-10)


def test_float32_variance_still_close() -> None:
    rng = np.random.default_rng(4)
    gp64 = _model(rng, 20)
    rng = np.random.default_rng(4)
    gp32 = _model(rng, 20, float32_variance=True)
    q = CENTRE + rng.uniform(-1.0, 1.0, (600, 3)) * HALF
    p64, p32 = gp64.predict(q), gp32.predict(q)
    assert p64.var is not None and p32.var is not None
    np.testing.assert_allclose(p32.mean, p64.mean, rtol=0, atol=1e-9)
    np.testing.assert_allclose(p32.var, p64.var, rtol=0, atol=1e-4 * gp64._kernel.variance)


def test_n_chunks_has_work_for_every_core(monkeypatch: pytest.MonkeyPatch) -> None:
    plan = _query.ChunkPlan(chunk_bytes=2**20, min_rows=256)
    monkeypatch.setattr(_query, "usable_cores", lambda: 2)
    assert plan.n_chunks(500, 10_000) == 39  # 262 rows of 500 float64 = 1 MiB
    assert plan.n_chunks(500, 300) == 2 * _query.CHUNKS_PER_CORE
    assert plan.n_chunks(500, 1) == 1
    monkeypatch.setattr(_query, "usable_cores", lambda: 1)
    assert plan.n_chunks(500, 300) == _query.CHUNKS_PER_CORE


@pytest.mark.parametrize("cores", [1, 2, 3])
def test_mean_only_blocks_equal_one_block(monkeypatch: pytest.MonkeyPatch, cores: int) -> None:
    """Mean-only and mean+gradient queries large enough to be split over threads give what
    small single-block queries give (the block edges fall anywhere)."""
    rng = np.random.default_rng(11)
    gp = _model(rng, 20)
    q = CENTRE + rng.uniform(-1.3, 1.3, (6000, 3)) * HALF
    q = q[gp.in_domain(q)]
    monkeypatch.setattr(_query, "PARALLEL_MIN_ENTRIES", 1000)
    monkeypatch.setattr(_threads, "usable_cores", lambda: cores)
    monkeypatch.setattr(_query, "usable_cores", lambda: cores)
    whole = gp.predict(q, return_var=False)
    whole_g = gp.predict(q, return_var=False, return_grad=True)
    monkeypatch.setattr(_query, "PARALLEL_MIN_ENTRIES", 10**12)
    parts = [gp.predict(q[s : s + 7], return_var=False) for s in range(0, len(q), 7)]
    parts_g = [
        gp.predict(q[s : s + 7], return_var=False, return_grad=True) for s in range(0, len(q), 7)
    ]
    # equal up to the order of the vectorised sums (the loops see other slice lengths)
    np.testing.assert_allclose(whole.mean, np.concatenate([p.mean for p in parts]), atol=1e-12)
    assert whole_g.grad is not None and all(p.grad is not None for p in parts_g)
    grads = np.concatenate([p.grad for p in parts_g if p.grad is not None])
    np.testing.assert_allclose(whole_g.grad, grads, atol=1e-12)
    np.testing.assert_allclose(whole_g.mean, whole.mean, atol=1e-12)
