"""Cached ``V = L⁻¹ K(X, Q)`` for a fixed query set, extended row by row with the factor.

With the factor grown by rows ``[L21 L22]`` for new inputs ``X₂`` and ``z₂`` the new entries of
``z = L⁻¹ (y − m(X))``, the new rows of V are ``V₂ = L22⁻¹ (K(X₂, Q) − L21 V)`` and

    μ(Q) += V₂ᵀ z₂,        colsum(V ∘ V) += colsum(V₂ ∘ V₂),

one pass over V (O(n q k) flops, 8 n q bytes read) instead of a fresh O(n² q) prediction.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from heftkit.shape._factor import IncrementalCholesky
from heftkit.shape.kernels import ThinPlateKernel

__all__ = ["QueryCache"]

PriorFn = Callable[[NDArray[np.float64]], NDArray[np.float64]]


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
    dtype : numpy dtype
        Storage of V (float64; float32 halves the memory traffic of an update but the mean
        drifts by millimetres over tens of updates, measured, so GPIS does not use it).
    """

    def __init__(
        self,
        Q: NDArray[np.float64],
        V: NDArray[np.float64],
        mean: NDArray[np.float64],
        k0: float,
        dtype: type[np.floating[Any]] = np.float64,
    ) -> None:
        self.Q = Q
        self.n = V.shape[0]
        self.dtype = dtype
        cap = max(2 * self.n, 16)
        self._V: NDArray[Any] = np.zeros((cap, Q.shape[0]), dtype=dtype)
        self._V[: self.n] = V
        self.mean = mean
        self.sumsq = np.einsum("ij,ij->j", V, V)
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
        dtype: type[np.floating[Any]] = np.float64,
    ) -> QueryCache:
        """Compute V, the mean and the variance at ``Q`` from scratch (O(n² q))."""
        if Q.shape[0] == 0:
            return cls.empty()
        V = factor.solve(kernel(X, Q, check=False))
        return cls(Q, V, prior(Q) + V.T @ z, kernel.variance, dtype)

    @property
    def n_query(self) -> int:
        """Number of query points."""
        return int(self.Q.shape[0])

    @property
    def V(self) -> NDArray[Any]:
        """``L⁻¹ K(X, Q)``, shape (n, q) (a view, in the storage dtype)."""
        out: NDArray[Any] = self._V[: self.n]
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
    ) -> None:
        """Take in k new training rows (their factor rows ``L21`` (k, n), ``L22`` (k, k)).

        One pass over V: a (k × n)·(n × q) product, memory-bound (8 n q bytes).
        """
        from heftkit.shape._fused import tp_fill

        k, q = X_new.shape[0], self.n_query
        Kt = np.empty((q, k))
        tp_fill(self.Q, np.ascontiguousarray(X_new.T), kernel.R, Kt)
        L22_inv = sla.solve_triangular(L22, np.eye(k), lower=True, check_finite=False)
        rhs = Kt.T - (L21.astype(self.dtype) @ self.V).astype(np.float64, copy=False)
        V2 = L22_inv @ rhs
        if self.n + k > self._V.shape[0]:
            grown = np.zeros((max(2 * self._V.shape[0], self.n + k), q), dtype=self.dtype)
            grown[: self.n] = self.V
            self._V = grown
        self._V[self.n : self.n + k] = V2
        self.n += k
        self.mean += z_new @ V2
        self.sumsq += np.einsum("ij,ij->j", V2, V2)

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
            self.dtype,
        )

    def drop(self, mask: NDArray[np.bool_]) -> None:
        """Forget the query points where ``mask`` is True."""
        keep = ~mask
        self.Q = self.Q[keep]
        V = self.V[:, keep]
        self._V = np.zeros((max(2 * self.n, 16), self.Q.shape[0]), dtype=self.dtype)
        self._V[: self.n] = V
        self.mean = self.mean[keep]
        self.sumsq = self.sumsq[keep]
