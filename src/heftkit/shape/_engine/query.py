"""Cold posterior queries: ``V = L⁻¹ K(X, Q)`` per chunk of query points, on several threads.

For a chunk of c query points the kernel block ``K(Q_c, X)`` (c, n) is filled by one fused
numba loop and multiplied in place by the kept inverse factor (one BLAS ``trmm``, n² c flops,
the whole cost, called without the GIL, :mod:`.blas`); the mean is a GEMV on the same block
(or ``Vᵀ z``), the variance ``k(0) − colsum(V ∘ V)`` (a numba loop, also GIL-free). Chunks
of about 1 MiB keep the block in cache between the three steps. They are shared between the
calling thread and helpers (:func:`.parallel.run_blocks`, ``ChunkPlan.n_threads`` threads),
each running single-threaded BLAS: one threading layer, so OpenBLAS's own pool never wakes
(its workers spin-wait after each call and would then compete with the next update).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import blas

from heftkit.shape._engine.blas import trmm_left_lower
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


def _kernel_block(
    buffers: threading.local,
    qc: NDArray[np.float64],
    Xt: NDArray[np.float64],
    params: tuple[float, ...],
) -> NDArray[np.float64]:
    """``K(qc, X)`` (c, n) in this thread's reused buffer (no page faults per chunk)."""

    c, n = qc.shape[0], Xt.shape[1]
    buf: NDArray[np.float64] | None = getattr(buffers, "K", None)
    if buf is None or buf.shape[0] < c:
        buf = np.empty((c, n))
        buffers.K = buf
    Kc = buf[:c]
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
    buffers = threading.local()

    def chunk(s: int, e: int) -> None:
        body(s, e, _kernel_block(buffers, qc[s:e], Xt, params))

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
        ``L⁻¹``, Fortran order (float32 when ``float32``).
    alpha : ndarray, shape (n,)
        ``K⁻¹ (y − m(X))``.
    k0 : float
        Prior variance k(0), m².
    plan : ChunkPlan
        Chunking.
    float32 : bool
        Run the triangular product in float32.

    Returns
    -------
    mean : ndarray, shape (q,)
        ``K(Q, X) α``, m (the prior mean is not included).
    var : ndarray, shape (q,)
        Latent posterior variance, m², clipped at 0.
    """
    nq = qc.shape[0]
    mean = np.empty(nq)
    var = np.empty(nq)
    if nq == 0:
        return mean, var

    def chunk(s: int, e: int, Kc: NDArray[np.float64]) -> None:
        mean[s:e] = Kc @ alpha
        if float32:
            V = blas.strmm(1.0, Li, Kc.T.astype(np.float32, order="F"), lower=1, overwrite_b=1)
            var[s:e] = k0 - np.einsum("ij,ij->j", V, V, dtype=np.float64)
        else:
            row_sumsq(trmm_left_lower(Li, Kc.T).T, k0, -1.0, var[s:e])

    _over_chunks(qc, Xt, params, plan, chunk)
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
        ``L⁻¹``, Fortran order.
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
        V = trmm_left_lower(Li, Kc.T)  # (n, c), Fortran
        V_out[:, s:e] = V
        mean[s:e] = z @ V
        row_sumsq(V.T, 0.0, 1.0, sumsq[s:e])

    _over_chunks(qc, Xt, params, plan, chunk)
    return mean, sumsq
