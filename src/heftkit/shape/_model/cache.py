"""Cached ``V = L⁻¹ K(X, Q)`` for a fixed query set, extended row by row with the factor.

With the factor grown by rows ``[L21 L22]`` for new inputs ``X₂`` and ``z₂`` the new entries of
``z = L⁻¹ (y − m(X))``, the new rows of V are ``V₂ = L22⁻¹ (K(X₂, Q) − L21 V)`` and

    μ(Q) += V₂ᵀ z₂,        colsum(V ∘ V) += colsum(V₂ ∘ V₂),

one pass over V (O(n q k) flops, 8 n q bytes read) instead of a fresh O(n² q) prediction.
The pass is one fused kernel of the engine (:func:`heftkit.shape._engine.watch.watch_extend`:
product, kernel fill, the k × k triangular apply, mean and sum of squares per column tile,
so V is read once) run over column blocks on the calling thread and its helpers
(:func:`heftkit.shape._engine.parallel.run_blocks`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from heftkit.shape import _engine
from heftkit.shape._model.factor import GROWTH, IncrementalCholesky
from heftkit.shape._model.kernel import ThinPlateKernel

if TYPE_CHECKING:
    from heftkit.shape._engine.query import ChunkPlan

__all__ = ["BLOCKS_PER_THREAD", "QueryCache"]

PriorFn = Callable[[NDArray[np.float64]], NDArray[np.float64]]

#: Column blocks per thread in :meth:`QueryCache.extend`: a helper thread that is not
#: scheduled (the other core busy) then leaves most blocks to the caller.
BLOCKS_PER_THREAD = 4


#: Spare rows a fresh cache keeps for the appends that follow (besides :data:`GROWTH`).
_MIN_SPARE_ROWS = 16


def _capacity(n: int) -> int:
    """Row capacity of a fresh cache of n rows: room for a quarter more (a few updates)."""
    return max(int(GROWTH * n), n + _MIN_SPARE_ROWS)


def _buffer(rows: int, q: int) -> NDArray[np.float64]:
    """A zeroed (rows, q) buffer with every page touched now.

    ``np.zeros`` maps pages lazily; the rows an update appends would then fault in a fresh
    (huge) page every few updates, inside the update (docs/benchmarks-gpis.md)."""
    buf = np.empty((rows, q))
    buf.fill(0.0)
    return buf


class QueryCache:
    """Posterior mean and variance at fixed (centred) query points, kept current.

    Parameters
    ----------
    Q : ndarray, shape (q, 3)
        Query points in the GP's centred frame, m.
    V : ndarray, shape (n, q)
        ``L⁻¹ K(X, Q)``.
    mean : ndarray, shape (q,)
        Posterior mean, m.
    k0 : float
        Prior variance ``k(0)``.

    Notes
    -----
    V is stored in float64: a float32 cache halves the memory traffic of an update, but the
    mean drifted by millimetres over tens of updates (measured), so it is not offered.
    """

    def __init__(
        self,
        Q: NDArray[np.float64],
        V: NDArray[np.float64],
        mean: NDArray[np.float64],
        k0: float,
    ) -> None:
        n = V.shape[0]
        buf = _buffer(_capacity(n), Q.shape[0])
        buf[:n] = V
        self._set(Q, buf, n, mean, np.einsum("ij,ij->j", V, V), k0)

    def _set(
        self,
        Q: NDArray[np.float64],
        buf: NDArray[np.float64],
        n: int,
        mean: NDArray[np.float64],
        sumsq: NDArray[np.float64],
        k0: float,
    ) -> None:
        self.Q = Q
        self._Qt = np.ascontiguousarray(Q.T)
        self.n = n
        self._V: NDArray[np.float64] = buf  # (capacity, q), C order; rows :n are V
        self.mean: NDArray[np.float64] = np.ascontiguousarray(mean, dtype=np.float64)
        self.sumsq: NDArray[np.float64] = np.ascontiguousarray(sumsq, dtype=np.float64)
        self.k0 = k0

    @classmethod
    def empty(cls) -> QueryCache:
        """A cache with no query points."""
        return cls(np.zeros((0, 3)), np.zeros((0, 0)), np.zeros(0), 0.0)

    @classmethod
    def build(
        cls,
        Q: NDArray[np.float64],
        factor: IncrementalCholesky,
        kernel: ThinPlateKernel,
        X: NDArray[np.float64],
        z: NDArray[np.float64],
        prior: PriorFn,
        plan: ChunkPlan,
    ) -> QueryCache:
        """Compute V, the mean and the variance at ``Q`` from scratch (O(n² q), chunked over
        ``plan.n_threads`` threads, see :func:`heftkit.shape._engine.query.solve_columns`)."""
        if Q.shape[0] == 0:
            return cls.empty()
        n = X.shape[0]
        buf = _buffer(_capacity(n), Q.shape[0])
        Li = factor.inverse()  # a view: the engine reads the buffer in place
        Xt = np.ascontiguousarray(X.T)
        Qc = np.ascontiguousarray(Q, dtype=np.float64)
        mean, sumsq = _engine.solve_columns(Qc, Xt, kernel.params, Li, z, buf[:n], plan)
        cache = cls.__new__(cls)
        cache._set(Qc, buf, n, prior(Qc) + mean, sumsq, kernel.variance)
        return cache

    @property
    def n_query(self) -> int:
        """Number of query points."""
        return int(self.Q.shape[0])

    @property
    def V(self) -> NDArray[np.float64]:
        """``L⁻¹ K(X, Q)``, shape (n, q) (a view)."""
        out: NDArray[np.float64] = self._V[: self.n]
        return out

    def variance(self) -> NDArray[np.float64]:
        """Latent posterior variance (q,), clipped at 0."""
        out: NDArray[np.float64] = np.maximum(self.k0 - self.sumsq, 0.0)
        return out

    def variance_at(self, j: int) -> NDArray[np.float64]:
        """Latent posterior variance at query ``j``, shape (1,)."""
        out: NDArray[np.float64] = np.maximum(self.k0 - self.sumsq[j : j + 1], 0.0)
        return out

    def extend(
        self,
        kernel: ThinPlateKernel,
        X_new: NDArray[np.float64],
        L21: NDArray[np.float64],
        L22: NDArray[np.float64],
        z_new: NDArray[np.float64],
        n_threads: int,
    ) -> None:
        """Take in k new training rows (their factor rows ``L21`` (k, n), ``L22`` (k, k)).

        One fused pass over V on ``n_threads`` threads: a (k × n)·(n × q) product,
        memory- and FMA-bound (8 n q bytes, 2 n q k flops), plus O(q k²).
        """
        k, q, n = X_new.shape[0], self.n_query, self.n
        if q == 0 or k == 0:
            self.n += k
            return
        if n + k > self._V.shape[0]:
            grown = _buffer(max(int(GROWTH * self._V.shape[0]), n + k), q)
            grown[:n] = self.V
            self._V = grown
        L21c = np.ascontiguousarray(L21, dtype=np.float64)
        L22c = np.ascontiguousarray(L22, dtype=np.float64)
        Xn = np.ascontiguousarray(X_new, dtype=np.float64)
        zn = np.ascontiguousarray(z_new, dtype=np.float64)
        Qt, Vb, mean, sumsq, params = self._Qt, self._V, self.mean, self.sumsq, kernel.params
        unit, tile, extend = _engine.WATCH_ALIGN, _engine.WATCH_TILE, _engine.watch_extend

        def block(u0: int, u1: int) -> None:
            j1 = min(u1 * unit, q)
            extend(Qt, Xn, params, L21c, L22c, zn, Vb, n, mean, sumsq, u0 * unit, j1, tile)

        _engine.run_blocks(block, -(-q // unit), BLOCKS_PER_THREAD * n_threads, n_threads)
        self.n = n + k

    def concat(self, other: QueryCache) -> QueryCache:
        """A cache over the query points of both (built against the same factor)."""
        if self.n_query == 0:
            return other
        if other.n_query == 0:
            return self
        return QueryCache(
            np.vstack([self.Q, other.Q]),
            np.hstack([self.V, other.V]),
            np.concatenate([self.mean, other.mean]),
            self.k0,
        )

    def drop(self, mask: NDArray[np.bool_]) -> None:
        """Forget the query points where ``mask`` is True."""
        keep = ~mask
        self.Q = self.Q[keep]
        self._Qt = np.ascontiguousarray(self.Q.T)
        V = self.V[:, keep]
        self._V = _buffer(_capacity(self.n), self.Q.shape[0])
        self._V[: self.n] = V
        self.mean = self.mean[keep]
        self.sumsq = self.sumsq[keep]
