"""Tests of the chunked cold query path (engine ``query``, the GIL-free ``trmm``)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from heftkit.shape import GPIS, GPISConfig, ThinPlateKernel, _engine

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
    out = _engine.trmm_left_lower(A, B)
    assert out is B
    np.testing.assert_allclose(out, expected, rtol=1e-13, atol=1e-13)
    with pytest.raises(ValueError, match="Fortran"):
        _engine.trmm_left_lower(A, np.ascontiguousarray(rng.standard_normal((37, 11))))
    with pytest.raises(ValueError, match="bad operands"):
        _engine.trmm_left_lower(A, np.asfortranarray(rng.standard_normal((36, 11))))
    empty = np.zeros((37, 0), order="F")
    assert _engine.trmm_left_lower(A, empty).shape == (37, 0)


@pytest.mark.parametrize("threads", [1, 2, 3])
@pytest.mark.parametrize(("n_query", "chunk_bytes"), [(1, 2**20), (1001, 2**20), (777, 4096)])
def test_chunked_query_equals_dense_posterior(threads: int, n_query: int, chunk_bytes: int) -> None:
    """Any number of threads and chunks (also several chunks per thread, a partial last one)
    gives what one chunk on one thread gives; ``watch`` builds the same numbers through its
    own path (``Vᵀ z`` for the mean)."""
    rng = np.random.default_rng(3)
    gp = _model(rng, 20, chunk_bytes=chunk_bytes, min_chunk_rows=1, n_threads=threads)
    q = CENTRE + rng.uniform(-1.3, 1.3, (3 * n_query, 3)) * HALF
    q = q[gp.in_domain(q)][:n_query]
    one = _model(np.random.default_rng(3), 20, chunk_bytes=2**40, n_threads=1)
    ref = one.predict(q)
    assert ref.var is not None
    mean, var = ref.mean, ref.var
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
    k0 = ThinPlateKernel(gp64.R_).variance
    np.testing.assert_allclose(p32.mean, p64.mean, rtol=0, atol=1e-9)
    np.testing.assert_allclose(p32.var, p64.var, rtol=0, atol=1e-4 * k0)


def test_n_chunks_has_work_for_every_thread() -> None:
    plan = _engine.ChunkPlan(chunk_bytes=2**20, min_rows=256, n_threads=2)
    assert plan.n_chunks(500, 10_000) == 39  # 262 rows of 500 float64 = 1 MiB
    assert plan.n_chunks(500, 300) == 2 * 2  # two chunks per thread
    assert plan.n_chunks(500, 1) == 1
    one = _engine.ChunkPlan(chunk_bytes=2**20, min_rows=256, n_threads=1)
    assert one.n_chunks(500, 300) == 2


def test_config_threads_reach_the_plan() -> None:
    assert _engine.thread_count(3) == 3
    assert _engine.thread_count(None) == _engine.usable_cores()
    with pytest.raises(Exception, match="n_threads"):
        GPISConfig(n_threads=0)


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_mean_only_blocks_equal_one_block(threads: int) -> None:
    """The engine's mean-only and mean+gradient loops, split into row blocks over threads,
    give what small single-block calls give (the block edges fall anywhere)."""
    rng = np.random.default_rng(11)
    n, nq = 130, 2000
    Xt = np.ascontiguousarray(rng.uniform(-0.2, 0.2, (3, n)))
    qc = np.ascontiguousarray(rng.uniform(-0.2, 0.2, (nq, 3)))
    alpha = rng.standard_normal(n)
    params = ThinPlateKernel(0.9).params
    split = _engine.ChunkPlan(2**20, 1, threads, parallel_min_entries=1000)
    whole = _engine.ChunkPlan(2**20, 1, threads, parallel_min_entries=10**12)
    mean, _ = _engine.mean_grad(qc, Xt, params, alpha, False, split)
    mean_g, grad = _engine.mean_grad(qc, Xt, params, alpha, True, split)
    parts = [
        _engine.mean_grad(qc[s : s + 7], Xt, params, alpha, True, whole) for s in range(0, nq, 7)
    ]
    # equal up to the order of the vectorised sums (the loops see other slice lengths)
    np.testing.assert_allclose(mean, np.concatenate([m for m, _ in parts]), atol=1e-12)
    assert grad is not None and all(g is not None for _, g in parts)
    np.testing.assert_allclose(
        grad, np.concatenate([g for _, g in parts if g is not None]), atol=1e-12
    )
    np.testing.assert_allclose(mean_g, mean, atol=1e-12)


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize(("n", "nq"), [(37, 1), (130, 1001), (300, 777)])
def test_fused_chunks_equal_separate_blas_calls(threads: int, n: int, nq: int) -> None:
    """The one-call chunk (fill, ``dgemv``, ``dtrmm`` on the factor's row-major buffer,
    sum of squares) gives, to the last bit, what the separate calls give on a Fortran copy
    of ``L⁻¹``: ``K α`` by numpy, ``trmm_left_lower`` and ``k0 − rowsum(V²)``."""
    rng = np.random.default_rng(n)
    X = rng.uniform(-0.2, 0.2, (n, 3))
    Xt = np.ascontiguousarray(X.T)
    qc = np.ascontiguousarray(rng.uniform(-0.2, 0.2, (nq, 3)))
    kern = ThinPlateKernel(0.9)
    K = kern(X, check=False) + 1e-4 * np.eye(n)
    buf = np.zeros((n + 9, n + 9))  # L⁻¹ as the factor keeps it: a view into a wider buffer
    buf[:n, :n] = np.linalg.inv(np.linalg.cholesky(K))
    Li = buf[:n, :n]
    alpha = rng.standard_normal(n)
    k0 = kern.variance
    plan = _engine.ChunkPlan(2**13, 1, threads)
    mean, var = _engine.mean_var(qc, Xt, kern.params, Li, alpha, k0, plan)
    LiF = np.asfortranarray(Li)
    ref_mean, ref_var = np.empty(nq), np.empty(nq)
    n_blocks = max(1, min(plan.n_chunks(n, nq), nq))
    edges = [nq * b // n_blocks for b in range(n_blocks + 1)]  # run_blocks' chunks
    for s, e in itertools.pairwise(edges):
        Kc = np.empty((e - s, n))
        _engine.kernel_fill(qc[s:e], Xt, kern.params, Kc)
        ref_mean[s:e] = Kc @ alpha
        _engine.row_sumsq(_engine.trmm_left_lower(LiF, Kc.T).T, k0, -1.0, ref_var[s:e])
    np.maximum(ref_var, 0.0, out=ref_var)
    assert np.array_equal(mean, ref_mean)
    assert np.array_equal(var, ref_var)
    Kq = kern(qc, X, check=False)  # and the dense formulas, to rounding
    np.testing.assert_allclose(mean, Kq @ alpha, rtol=0, atol=1e-12)
    dense_var = np.maximum(k0 - np.sum((np.tril(Li) @ Kq.T) ** 2, axis=0), 0.0)
    np.testing.assert_allclose(var, dense_var, rtol=0, atol=1e-10 * k0)
    with pytest.raises(ValueError, match="contiguous float64 rows"):
        _engine.mean_var(qc, Xt, kern.params, np.asfortranarray(Li), alpha, k0, plan)


def test_repeated_cold_queries_allocate_no_factor_sized_memory() -> None:
    """A cold mean + variance query reads ``L⁻¹`` where the factor keeps it and fills its
    kernel blocks into scratch kept per thread: after the first query, a query allocates its
    inputs' and outputs' size (and a helper thread that took no chunk before sizes its 1 MiB
    scratch), less than one copy of ``L⁻¹`` (n² float64). The per-query Fortran copy of
    ``L⁻¹`` and fresh 1 MiB blocks (~950 page faults per 10,000-point query at n = 500)
    allocated 4.4 MB here."""
    import tracemalloc

    rng = np.random.default_rng(12)
    gp = _model(rng, 80, n_boundary=20, n_threads=2)  # n = 20 + 6 · 80 = 500 rows
    n = gp.n_train_
    lo, hi = gp.bounds_m_
    q = rng.uniform(lo, hi, (6000, 3))
    q = q[gp.in_domain(q)]
    first = gp.predict(q)
    tracemalloc.start()
    try:
        again = gp.predict(q)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert again.var is not None and first.var is not None
    assert np.array_equal(again.var, first.var) and np.array_equal(again.mean, first.mean)
    assert peak < 8 * n * n, peak  # a helper's first chunk may still size its scratch


def test_trmm_lower_rows_reads_a_row_major_view_in_place() -> None:
    """``trmm_lower_rows`` on a strided row-major view gives what ``trmm_left_lower`` gives
    on a Fortran copy, to the bit, and refuses a layout it cannot read in place."""
    rng = np.random.default_rng(5)
    buf = rng.standard_normal((45, 45))
    Li = buf[:37, :37]  # rows of stride 45, as the factor's buffer
    B0 = rng.standard_normal((37, 300))
    B = np.asfortranarray(B0)
    ref = _engine.trmm_left_lower(np.asfortranarray(Li), B.copy(order="F"))
    out = _engine.trmm_lower_rows(Li, B)
    assert out is B
    assert np.array_equal(out, ref)
    np.testing.assert_allclose(out, np.tril(Li) @ B0, rtol=1e-12, atol=1e-12)
    with pytest.raises(ValueError, match="contiguous float64 rows"):
        _engine.trmm_lower_rows(np.asfortranarray(Li), B)
    with pytest.raises(ValueError, match="Fortran-ordered"):
        _engine.trmm_lower_rows(Li, np.ascontiguousarray(B))
    assert _engine.trmm_lower_rows(Li, np.zeros((37, 0), order="F")).shape == (37, 0)
