"""A growable lower Cholesky factor ``K = L Lᵀ`` with O(n² k) row appends.

Appending k rows to a factored n×n matrix needs only ``L21 = (L⁻¹ K12)ᵀ`` and the factor of
the k×k Schur complement ``K22 − L21 L21ᵀ`` (Golub & Van Loan, *Matrix Computations*, 4th ed.,
Sec. 4.2). The inverse ``L⁻¹`` is kept and extended too (another 2 n² k flops), so every
solve is one GEMM. Both live in preallocated buffers whose capacity doubles, so an append
never copies the n² existing entries.

Every new pivot is checked: in exact arithmetic the Schur complement of a kernel matrix plus a
diagonal noise ``s_i`` has pivots ``l_ii² >= s_i``; a pivot far below that means rounding has
taken over, and :class:`~heftkit.errors.NumericalError` is raised instead of returning a
factor that silently lost positive definiteness.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from heftkit.errors import NumericalError
from heftkit.shape._threads import single_blas_thread

__all__ = ["IncrementalCholesky"]

#: Initial row capacity of the factor buffer.
_INITIAL_CAPACITY = 256
#: Column block of the triangular product with L⁻¹ in :meth:`IncrementalCholesky.append`.
_COL_BLOCK = 128
#: Appended rows after which L⁻¹ is brought up to date inside :meth:`append`.
_MAX_PENDING = 96
#: Pivots² below this many machine epsilons of the diagonal scale are rounding noise.
ROUNDING_FACTOR = 1e3


class IncrementalCholesky:
    """Lower Cholesky factor of a symmetric positive-definite matrix that grows by rows.

    Parameters
    ----------
    pivot_tolerance : float
        A pivot must satisfy ``l_ii² >= pivot_tolerance · min_pivot_sq_i`` where
        ``min_pivot_sq_i`` (the diagonal noise) is passed with each block of rows.
    scale : float
        Size of the matrix's diagonal (the prior variance); pivots² below
        ``ROUNDING_FACTOR · eps · scale`` are rounding noise and also rejected.
    """

    def __init__(self, pivot_tolerance: float, scale: float) -> None:
        self.pivot_tolerance = float(pivot_tolerance)
        self.rounding_floor = ROUNDING_FACTOR * float(np.finfo(np.float64).eps) * float(scale)
        self._buf: NDArray[np.float64] = np.zeros((_INITIAL_CAPACITY, _INITIAL_CAPACITY), order="F")
        self._inv: NDArray[np.float64] = np.zeros_like(self._buf)  # L⁻¹, same layout
        self._n_inv = 0  # rows of _inv that are current
        self.n = 0

    # -- access -------------------------------------------------------------------------
    @property
    def L(self) -> NDArray[np.float64]:
        """The factor, shape (n, n): a view into the buffer (lower triangle; upper is zero)."""
        return self._buf[: self.n, : self.n]

    def inverse(self) -> NDArray[np.float64]:
        """``L⁻¹``, shape (n, n) (lower triangular; a view into a buffer).

        Kept alongside L: computed by :meth:`reset` (n³/3 flops); rows appended since are
        brought in on demand, in one batch, using that the inverse of
        ``[[L11, 0], [L21, L22]]`` is ``[[L11⁻¹, 0], [−L22⁻¹ L21 L11⁻¹, L22⁻¹]]``.
        """
        self._sync_inverse()
        return self._inv[: self.n, : self.n]

    def _sync_inverse(self) -> None:
        m0, n = self._n_inv, self.n
        if m0 == n:
            return
        L22_inv = sla.solve_triangular(
            self._buf[m0:n, m0:n], np.eye(n - m0), lower=True, check_finite=False
        )
        self._inv[m0:n, :m0] = -L22_inv @ (self._buf[m0:n, :m0] @ self._inv[:m0, :m0])
        self._inv[m0:n, m0:n] = L22_inv
        self._n_inv = n

    def _reserve(self, n_total: int) -> None:
        cap = self._buf.shape[0]
        if n_total <= cap:
            return
        while cap < n_total:
            cap *= 2
        new = np.zeros((cap, cap), order="F")
        new[: self.n, : self.n] = self.L
        self._buf = new
        new_inv = np.zeros((cap, cap), order="F")
        new_inv[: self._n_inv, : self._n_inv] = self._inv[: self._n_inv, : self._n_inv]
        self._inv = new_inv

    # -- building -----------------------------------------------------------------------
    def reset(self, K: NDArray[np.float64], min_pivot_sq: NDArray[np.float64]) -> None:
        """Factor ``K`` (n, n) from scratch (LAPACK potrf), replacing the current factor."""
        n = K.shape[0]
        self.n = 0
        self._n_inv = 0
        self._reserve(n)
        # One BLAS thread here too: OpenBLAS's pool, once woken, spin-waits ~0.1 s and then
        # competes with the query threads for the two cores (measured: fit 16-23 ms instead
        # of 47-88 ms at n = 500, and the next 10,000-point query 53-67 ms instead of 83-103).
        with single_blas_thread():
            try:
                L = sla.cholesky(K, lower=True, check_finite=False)
            except np.linalg.LinAlgError as exc:
                raise NumericalError(
                    f"Cholesky factorisation of the {n}x{n} kernel matrix failed: {exc}"
                ) from None
            self._check_pivots(np.diag(L), min_pivot_sq, 0)
            self._buf[:n, :n] = L
            self._set_inverse(n)
        self.n = n

    def _set_inverse(self, n: int) -> None:
        self._inv[:n, :n] = sla.solve_triangular(
            self._buf[:n, :n], np.eye(n), lower=True, check_finite=False
        )
        self._n_inv = n

    def append(
        self,
        K12: NDArray[np.float64],
        K22: NDArray[np.float64],
        min_pivot_sq: NDArray[np.float64],
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Extend the factor by k rows.

        Parameters
        ----------
        K12 : ndarray, shape (n, k)
            Covariance between the existing and the new rows.
        K22 : ndarray, shape (k, k)
            Covariance of the new rows, noise included.
        min_pivot_sq : ndarray, shape (k,)
            Lower bound on the squared pivots in exact arithmetic (the new rows' noise).

        Returns
        -------
        L21 : ndarray, shape (k, n)
            The new off-diagonal rows of the factor.
        L22 : ndarray, shape (k, k)
            The new diagonal block (lower triangular).
        """
        n = self.n
        k = K22.shape[0]
        if n - self._n_inv > _MAX_PENDING:
            self._sync_inverse()
        W = self._solve_pending(K12)  # (n, k) = L⁻¹ K12
        S = K22 - W.T @ W
        try:
            L22 = np.linalg.cholesky(S)
        except np.linalg.LinAlgError:
            raise NumericalError(
                f"Cholesky update lost positive definiteness at row {n}: the Schur complement "
                f"of the {k} new rows has min diagonal {float(np.min(np.diag(S))):.3g}"
            ) from None
        self._check_pivots(np.diag(L22), min_pivot_sq, n)
        self._reserve(n + k)
        self._buf[n : n + k, :n] = W.T
        self._buf[n : n + k, n : n + k] = L22
        self.n = n + k
        return self._buf[n : n + k, :n], self._buf[n : n + k, n : n + k]

    def delete(self, rows: NDArray[np.intp]) -> None:
        """Remove rows/columns ``rows`` of the factored matrix.

        The rows before the first removed one are untouched; the trailing kept block is
        refactored from its Schur complement ``L_t L_tᵀ`` (O(m³) for m trailing rows).
        """
        rows = np.unique(np.asarray(rows, dtype=np.intp))
        if rows.size == 0:
            return
        n = self.n
        i0 = int(rows[0])
        keep_tail = np.setdiff1d(np.arange(i0, n), rows)
        L = self.L
        tail = L[np.ix_(keep_tail, np.arange(i0, n))]  # (m, n - i0)
        left = L[np.ix_(keep_tail, np.arange(i0))]  # (m, i0)
        S = tail @ tail.T
        m = keep_tail.size
        if m:
            try:
                L33 = np.linalg.cholesky(S)
            except np.linalg.LinAlgError:
                raise NumericalError(
                    f"Cholesky downdate lost positive definiteness after removing rows "
                    f"{rows.tolist()}"
                ) from None
        self._buf[i0:n, :n] = 0.0
        if m:
            self._buf[i0 : i0 + m, :i0] = left
            self._buf[i0 : i0 + m, i0 : i0 + m] = L33
        self._inv[:, :] = 0.0
        self._set_inverse(i0 + m)
        self.n = i0 + m

    def _check_pivots(
        self, pivots: NDArray[np.float64], min_pivot_sq: NDArray[np.float64], offset: int
    ) -> None:
        floor = np.maximum(self.pivot_tolerance * min_pivot_sq, self.rounding_floor)
        bad = ~(pivots**2 >= floor)  # also catches NaN
        if np.any(bad):
            i = int(np.argmax(bad))
            raise NumericalError(
                f"Cholesky factor lost accuracy at row {offset + i}: pivot² "
                f"{float(pivots[i] ** 2):.3g} below its floor {float(floor[i]):.3g} "
                f"(noise {float(min_pivot_sq[i]):.3g}, rounding level {self.rounding_floor:.3g}; "
                f"duplicate or near-duplicate training points with too little noise?)"
            )

    # -- solving ------------------------------------------------------------------------
    def _solve_pending(self, B: NDArray[np.float64]) -> NDArray[np.float64]:
        """``L⁻¹ B`` from the current part of the inverse plus a small triangular solve
        over the rows appended since (B of shape (n, k))."""
        m0, n = self._n_inv, self.n
        W = np.zeros(B.shape)
        # L⁻¹ is lower triangular: read only its lower column blocks (~5/8 of the n² entries)
        inv = self._inv
        for s in range(0, m0, _COL_BLOCK):
            e = min(s + _COL_BLOCK, m0)
            W[s:m0] += inv[s:m0, s:e] @ B[s:e]
        if n > m0:
            rhs = B[m0:n] - self._buf[m0:n, :m0] @ W[:m0]
            W[m0:n] = sla.solve_triangular(
                self._buf[m0:n, m0:n], rhs, lower=True, check_finite=False
            )
        return W

    def solve(self, B: NDArray[np.floating]) -> NDArray[np.float64]:
        """``L⁻¹ B`` for B of shape (n,) or (n, m), as one product with the kept inverse."""
        out: NDArray[np.float64] = self.inverse() @ B
        return out

    def solve_T(self, B: NDArray[np.floating]) -> NDArray[np.float64]:
        """``L⁻ᵀ B`` for B of shape (n,) or (n, m)."""
        out: NDArray[np.float64] = self.inverse().T @ B
        return out
