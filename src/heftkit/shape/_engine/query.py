"""Cold posterior queries: ``V = L⁻¹ K(X, Q)`` per chunk of query points, on several threads.

For a chunk of c query points the kernel block ``K(Q_c, X)`` (c, n) is filled by one fused
numba loop and multiplied in place by the kept inverse factor (one BLAS ``trmm``, n² c flops,
the whole cost, called without the GIL, :mod:`.blas`); the mean is a GEMV on the same block
(or ``Vᵀ z``), the variance ``k(0) − colsum(V ∘ V)`` (a numba loop, also GIL-free). Chunks
of about 1 MiB keep the block in cache between the three steps. They are shared between the
calling thread and helpers (:func:`.parallel.run_blocks`, ``ChunkPlan.n_threads`` threads),
each running single-threaded BLAS: one threading layer, so OpenBLAS's own pool never wakes
(its workers spin-wait after each call and would then compete with the next update).

A mean + variance chunk is one compiled call (:func:`_mean_var_chunk`: the fill, BLAS's
``dgemv`` and ``dtrmm`` through :func:`.blas.blas_pointers`, the sum of squares), so a chunk
takes the GIL once, for its dispatch, and ``trmm`` reads ``L⁻¹`` where the factor keeps it:
its row-major buffer is, to Fortran BLAS, the upper-triangular ``L⁻ᵀ`` (``uplo='U'``,
``transa='T'``, ``lda`` = the buffer's row length), so no per-query copy of ``L⁻¹`` is made.
The numbers are those of the separate calls, bit for bit (the same routines on the same
chunks; tests/shape/test_gpis_query.py).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray
from scipy.linalg import blas

from heftkit.shape._engine.blas import blas_pointers, trmm_lower_rows
from heftkit.shape._engine.fills import kernel_fill, kernel_mean, kernel_mean_grad, row_sumsq
from heftkit.shape._engine.parallel import run_blocks, single_blas_thread

__all__ = ["ChunkPlan", "mean_grad", "mean_var", "solve_columns"]

#: Kernel entries (query rows × training rows) below which a mean-only query runs on the
#: calling thread alone (about a millisecond of work, a few times the cost of waking a helper).
PARALLEL_MIN_ENTRIES = 1_000_000
#: Row blocks per thread of a mean-only query.
MEAN_BLOCKS_PER_THREAD = 4

#: Chunks per thread at least (more chunks than threads let an unscheduled helper take
#: fewer; the chunk size is capped by :attr:`ChunkPlan.chunk_bytes` anyway).
CHUNKS_PER_THREAD = 2


@dataclass(frozen=True)
class ChunkPlan:
    """How a query is cut into chunks and spread over threads."""

    chunk_bytes: int
    """Target size of one (chunk, n) float64 kernel block, bytes."""
    min_rows: int
    """Fewest query rows per chunk."""
    n_threads: int
    """Threads in all, the caller's included (>= 1)."""
    parallel_min_entries: int = PARALLEL_MIN_ENTRIES
    """Kernel entries below which a mean-only query stays on the calling thread."""

    def n_chunks(self, n: int, nq: int) -> int:
        """Number of chunks for ``nq`` queries against ``n`` training rows."""
        rows = max(self.min_rows, self.chunk_bytes // (8 * max(n, 1)))
        by_size = -(-nq // rows)
        return max(1, min(nq, max(by_size, CHUNKS_PER_THREAD * self.n_threads)))


#: Fortran BLAS option characters, as bytes for the compiled chunk (``'T'``, ``'L'``, ``'U'``,
#: ``'N'``).
_T, _L, _U, _N = (ord(ch) for ch in "TLUN")


@njit(cache=True, nogil=True)
def _mean_var_chunk(  # pragma: no cover - compiled
    qc: NDArray[np.float64],
    Xt: NDArray[np.float64],
    params: tuple[float, ...],
    Li: NDArray[np.float64],
    alpha: NDArray[np.float64],
    k0: float,
    K: NDArray[np.float64],
    dtrmm: Any,
    dgemv: Any,
    mean: NDArray[np.float64],
    var: NDArray[np.float64],
) -> None:
    """One chunk of :func:`mean_var`: ``K(qc, X)`` into ``K[:c]``, ``mean = K α`` (for c ≥ 2;
    ``mean`` is not written for one row), then ``K ← (L⁻¹ Kᵀ)ᵀ`` and
    ``var = k0 − rowsum(K ∘ K)``, for qc (c, 3).

    ``Li`` (n, n) is ``L⁻¹`` with contiguous rows (any row stride): to Fortran BLAS an
    upper-triangular matrix with ``lda`` = the row stride whose transpose is ``L⁻¹``. ``K``
    (≥ c, n) is C-ordered scratch, ``dtrmm``/``dgemv`` scipy's routines
    (:func:`.blas.blas_pointers`). BLAS sees exactly the operands of ``Kc @ α`` and of
    :func:`.blas.trmm_left_lower` on a Fortran copy of ``L⁻¹`` (same results to the bit)."""
    c, n = qc.shape[0], Xt.shape[1]
    Kc = K[:c]
    kernel_fill(qc, Xt, params, Kc)
    ch = np.empty(4, np.uint8)
    ch[0], ch[1], ch[2], ch[3] = _T, _L, _U, _N
    ints = np.empty(4, np.int32)
    ints[0], ints[1], ints[2], ints[3] = n, c, Li.strides[0] // 8, 1
    dbl = np.empty(2)
    dbl[0], dbl[1] = 1.0, 0.0
    p_ch, p_int, p_dbl = ch.ctypes.data, ints.ctypes.data, dbl.ctypes.data
    # mean = Kc α: Kc is, to Fortran, the (n, c) matrix Kcᵀ, so dgemv('T'). numpy computes
    # a one-row product without BLAS (other rounding): the caller does that one.
    if c > 1:
        dgemv(
            p_ch,
            p_int,
            p_int + 4,
            p_dbl,
            Kc.ctypes.data,
            p_int,
            alpha.ctypes.data,
            p_int + 12,
            p_dbl + 8,
            mean.ctypes.data,
            p_int + 12,
        )
    # Kcᵀ ← L⁻¹ Kcᵀ in place: dtrmm('L', 'U', 'T', 'N') on the buffer's L⁻ᵀ
    dtrmm(
        p_ch + 1,
        p_ch + 2,
        p_ch,
        p_ch + 3,
        p_int,
        p_int + 4,
        p_dbl,
        Li.ctypes.data,
        p_int + 8,
        Kc.ctypes.data,
        p_int,
    )
    row_sumsq(Kc, k0, -1.0, var)


#: Each thread's scratch for kernel blocks, kept between queries: a fresh block per query was
#: a fresh mapping, whose pages then faulted in (with the old per-query Fortran copy of L⁻¹,
#: ~950 minor faults per 10,000-point query at n = 500; docs/benchmarks-gpis.md, session 12).
_SCRATCH = threading.local()


def _scratch(c: int, n: int) -> NDArray[np.float64]:
    """This thread's (c, n) float64 scratch block: a view of a buffer kept for the thread
    and grown, written once, when a larger block is asked for (a chunk holds about
    ``ChunkPlan.chunk_bytes``, so this is that much per thread)."""
    buf: NDArray[np.float64] | None = getattr(_SCRATCH, "buf", None)
    if buf is None or buf.size < c * n:
        buf = np.empty(c * n)
        buf.fill(0.0)
        _SCRATCH.buf = buf
    return buf[: c * n].reshape(c, n)


def _kernel_block(
    qc: NDArray[np.float64],
    Xt: NDArray[np.float64],
    params: tuple[float, ...],
) -> NDArray[np.float64]:
    """``K(qc, X)`` (c, n) in this thread's reused buffer (no page faults per chunk)."""

    Kc = _scratch(qc.shape[0], Xt.shape[1])
    kernel_fill(qc, Xt, params, Kc)
    return Kc


def _over_chunks(
    qc: NDArray[np.float64],
    Xt: NDArray[np.float64],
    params: tuple[float, ...],
    plan: ChunkPlan,
    body: Callable[[int, int, NDArray[np.float64]], None],
) -> None:
    """``body(s, e, K(qc[s:e], X))`` for each chunk of the plan, on its threads, with BLAS
    capped at one thread; each thread fills its kernel blocks into one reused buffer."""

    def chunk(s: int, e: int) -> None:
        body(s, e, _kernel_block(qc[s:e], Xt, params))

    nq = qc.shape[0]
    with single_blas_thread():
        run_blocks(chunk, nq, plan.n_chunks(Xt.shape[1], nq), plan.n_threads)


def mean_var(
    qc: NDArray[np.float64],
    Xt: NDArray[np.float64],
    params: tuple[float, ...],
    Li: NDArray[Any],
    alpha: NDArray[np.float64],
    k0: float,
    plan: ChunkPlan,
    float32: bool = False,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Kernel part of the posterior mean and the latent variance at ``qc``.

    Parameters
    ----------
    qc : ndarray, shape (q, 3)
        Query points in the GP's centred frame, m.
    Xt : ndarray, shape (3, n)
        Training inputs, transposed, C order, m.
    params : tuple
        The kernel's parameters (``ThinPlateKernel.params``).
    Li : ndarray, shape (n, n)
        ``L⁻¹`` (lower triangular; the upper triangle is not read), float64, contiguous
        rows with any row stride (a C-ordered view into a larger buffer, as
        ``IncrementalCholesky.inverse`` gives).
    alpha : ndarray, shape (n,)
        ``K⁻¹ (y − m(X))``.
    k0 : float
        Prior variance k(0), m².
    plan : ChunkPlan
        Chunking.
    float32 : bool
        Run the triangular product in float32 (on a float32 Fortran copy of ``Li``).

    Returns
    -------
    mean : ndarray, shape (q,)
        ``K(Q, X) α``, m (the prior mean is not included).
    var : ndarray, shape (q,)
        Latent posterior variance, m², clipped at 0.
    """
    nq, n = qc.shape[0], Xt.shape[1]
    mean = np.empty(nq)
    var = np.empty(nq)
    if nq == 0:
        return mean, var
    if float32:
        Li32 = np.asfortranarray(Li, dtype=np.float32)

        def chunk32(s: int, e: int, Kc: NDArray[np.float64]) -> None:
            mean[s:e] = Kc @ alpha
            V = blas.strmm(1.0, Li32, Kc.T.astype(np.float32, order="F"), lower=1, overwrite_b=1)
            var[s:e] = k0 - np.einsum("ij,ij->j", V, V, dtype=np.float64)

        _over_chunks(qc, Xt, params, plan, chunk32)
    else:
        if Li.dtype != np.float64 or Li.shape != (n, n) or Li.strides[1] != Li.itemsize:
            raise ValueError(f"mean_var: L⁻¹ needs contiguous float64 rows, got {Li.strides}")
        dtrmm, dgemv = blas_pointers()

        n_chunks = plan.n_chunks(n, nq)
        rows = -(-nq // n_chunks)  # the largest chunk: a thread's scratch then fits them all

        def chunk(s: int, e: int) -> None:
            K = _scratch(rows, n)
            if e - s == 1:  # numpy's product, as for any other query (see _mean_var_chunk)
                kernel_fill(qc[s:e], Xt, params, K[:1])
                mean[s:e] = K[:1] @ alpha
            _mean_var_chunk(
                qc[s:e], Xt, params, Li, alpha, k0, K, dtrmm, dgemv, mean[s:e], var[s:e]
            )

        with single_blas_thread():
            run_blocks(chunk, nq, n_chunks, plan.n_threads)
    np.maximum(var, 0.0, out=var)
    return mean, var


def mean_grad(
    qc: NDArray[np.float64],
    Xt: NDArray[np.float64],
    params: tuple[float, ...],
    alpha: NDArray[np.float64],
    grad: bool,
    plan: ChunkPlan,
) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """Kernel part of the posterior mean ``K(Q, X) α`` (q,) and, with ``grad``, its gradient
    (q, 3), never forming ``K(Q, X)``: fused numba loops over row blocks shared by the caller
    and the helpers (only queries of ``plan.parallel_min_entries`` kernel entries or more).

    Parameters
    ----------
    qc : ndarray, shape (q, 3)
        Query points in the GP's centred frame, m.
    Xt : ndarray, shape (3, n)
        Training inputs, transposed, C order, m.
    params : tuple
        The kernel's parameters (``ThinPlateKernel.params``).
    alpha : ndarray, shape (n,)
        ``K⁻¹ (y − m(X))``.
    grad : bool
        Also return the gradient.
    plan : ChunkPlan
        Threads and the size below which the query stays on one thread.
    """
    nq = qc.shape[0]
    mean = np.empty(nq)
    g = np.empty((nq, 3)) if grad else None

    def block(s: int, e: int) -> None:
        if g is None:
            kernel_mean(qc[s:e], Xt, alpha, params, mean[s:e])
        else:
            kernel_mean_grad(qc[s:e], Xt, alpha, params, mean[s:e], g[s:e])

    if nq * Xt.shape[1] < plan.parallel_min_entries:
        block(0, nq)
    else:
        run_blocks(block, nq, MEAN_BLOCKS_PER_THREAD * plan.n_threads, plan.n_threads)
    return mean, g


def solve_columns(
    qc: NDArray[np.float64],
    Xt: NDArray[np.float64],
    params: tuple[float, ...],
    Li: NDArray[np.float64],
    z: NDArray[np.float64],
    V_out: NDArray[np.float64],
    plan: ChunkPlan,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``V = L⁻¹ K(X, Q)`` written into ``V_out`` (n, q), with ``Vᵀ z`` and ``colsum(V ∘ V)``.

    Parameters
    ----------
    qc : ndarray, shape (q, 3)
        Query points in the GP's centred frame, m.
    Xt : ndarray, shape (3, n)
        Training inputs, transposed, C order, m.
    params : tuple
        The kernel's parameters (``ThinPlateKernel.params``).
    Li : ndarray, shape (n, n)
        ``L⁻¹`` (lower triangular), float64, contiguous rows with any row stride (as
        ``IncrementalCholesky.inverse`` gives; read in place, :func:`.blas.trmm_lower_rows`).
    z : ndarray, shape (n,)
        ``L⁻¹ (y − m(X))``.
    V_out : ndarray, shape (n, q)
        Destination (any strides, e.g. the first n rows of a larger buffer).
    plan : ChunkPlan
        Chunking.

    Returns
    -------
    mean : ndarray, shape (q,)
        ``Vᵀ z``, m (the prior mean is not included).
    sumsq : ndarray, shape (q,)
        ``colsum(V ∘ V)``, m².
    """
    nq = qc.shape[0]
    mean = np.empty(nq)
    sumsq = np.empty(nq)

    def chunk(s: int, e: int, Kc: NDArray[np.float64]) -> None:
        V = trmm_lower_rows(Li, Kc.T)  # (n, c), Fortran
        V_out[:, s:e] = V
        mean[s:e] = z @ V
        row_sumsq(V.T, 0.0, 1.0, sumsq[s:e])

    _over_chunks(qc, Xt, params, plan, chunk)
    return mean, sumsq
