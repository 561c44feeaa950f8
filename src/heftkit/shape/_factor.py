"""A growable lower Cholesky factor ``K = L Lᵀ`` with O(n² k) row appends.

Appending k rows to a factored n×n matrix needs only ``L21 = (L⁻¹ K12)ᵀ`` and the factor of
the k×k Schur complement ``K22 − L21 L21ᵀ`` (Golub & Van Loan, *Matrix Computations*, 4th ed.,
Sec. 4.2). The inverse ``L⁻¹`` is kept and extended in the same call (its new rows are
``[−L22⁻¹ L21 L11⁻¹, L22⁻¹]``, another 2 n² k flops), so every solve is one product. Both
live in preallocated buffers whose capacity doubles, so an append never copies the n²
existing entries.

The append is one compiled loop (:func:`_append_kernel`): one pass over the rows of the
lower triangle of ``L⁻¹`` (dots with each row give ``L21 = (L⁻¹ K12)ᵀ``; axpys with the same
rows, still in L1, give ``L21 L11⁻¹``) and the k×k work. Both buffers are row-major, so the
k new rows are contiguous writes (in a column-major buffer they were 2 n scattered cache
lines, most of them cold). For these skinny products (k ≤ ~10 columns) BLAS is the wrong
tool: ``dgemm`` packs the n×n operand first and ``dtrmm``/``dtrsm`` run at GEMV speed
(measured at n = 500, k = 6: 0.23-0.30 ms per product plus 0.15 ms per contact for bringing
L⁻¹ up to date in batches; see docs/benchmarks-gpis.md for the compiled append).

Every new pivot is checked: in exact arithmetic the Schur complement of a kernel matrix plus a
diagonal noise ``s_i`` has pivots ``l_ii² >= s_i``; a pivot far below that means rounding has
taken over, and :class:`~heftkit.errors.NumericalError` is raised instead of returning a
factor that silently lost positive definiteness.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from numba import njit
from numpy.typing import NDArray

from heftkit.errors import NumericalError
from heftkit.shape._threads import single_blas_thread

__all__ = ["IncrementalCholesky"]

#: Initial row capacity of the factor buffer.
_INITIAL_CAPACITY = 256
#: Pivots² below this many machine epsilons of the diagonal scale are rounding noise.
ROUNDING_FACTOR = 1e3


#: New rows per register group of the compiled append (k is padded to a multiple of it).
_GROUP = 6
#: Rows of ``L⁻¹`` per step of the append's product (one load/store of the six U rows each).
_ROWS = 4

_FLAGS = {"reassoc", "contract"}  # vectorised sums, NaN semantics kept


@njit(cache=True, fastmath=_FLAGS, nogil=True)
def lower_inverse(L: NDArray[np.float64]) -> NDArray[np.float64]:  # pragma: no cover
    """``L⁻¹`` of a small (k, k) lower-triangular L by forward substitution, (k, k)."""
    k = L.shape[0]
    out = np.zeros((k, k))
    for c in range(k):
        out[c, c] = 1.0 / L[c, c]
        for r in range(c + 1, k):
            acc = 0.0
            for m in range(c, r):
                acc += L[r, m] * out[m, c]
            out[r, c] = -acc / L[r, r]
    return out


@njit(cache=True, fastmath=_FLAGS, nogil=True)
def _row_dots(  # pragma: no cover - compiled
    Li: NDArray[np.float64], r: int, Bt: NDArray[np.float64], g: int, W: NDArray[np.float64]
) -> None:
    """``W[g:g+6, r] = Bt[g:g+6, :r+1] @ Li[r, :r+1]`` (six dots with one row of L⁻¹)."""
    m = r + 1
    row = Li[r, :m]
    b0, b1, b2 = Bt[g, :m], Bt[g + 1, :m], Bt[g + 2, :m]
    b3, b4, b5 = Bt[g + 3, :m], Bt[g + 4, :m], Bt[g + 5, :m]
    a0 = a1 = a2 = a3 = a4 = a5 = 0.0
    for c in range(m):
        v = row[c]
        a0 += b0[c] * v
        a1 += b1[c] * v
        a2 += b2[c] * v
        a3 += b3[c] * v
        a4 += b4[c] * v
        a5 += b5[c] * v
    W[g, r], W[g + 1, r], W[g + 2, r] = a0, a1, a2
    W[g + 3, r], W[g + 4, r], W[g + 5, r] = a3, a4, a5


@njit(cache=True, fastmath=_FLAGS, nogil=True)
def _lower_pass(  # pragma: no cover - compiled
    Li: NDArray[np.float64],
    n: int,
    Bt: NDArray[np.float64],
    g: int,
    W: NDArray[np.float64],
    U: NDArray[np.float64],
) -> None:
    """One pass over the rows of lower-triangular ``Li[:n, :n]`` (C order, rows contiguous)
    for six right-hand sides ``Bt[g:g+6]`` (each (n,)): ``W[g:g+6] = (Li Btᵀ)ᵀ`` by dots with
    each row and, from the same rows while they sit in L1, ``U[g:g+6] += W[g:g+6] Li``
    (axpys, four rows of Li per step). U must be zero on entry."""
    n4 = n - n % _ROWS
    for r0 in range(0, n4, _ROWS):
        for r in range(r0, r0 + _ROWS):
            _row_dots(Li, r, Bt, g, W)
        m = r0 + 1  # columns shared by the four rows
        p0, p1, p2, p3 = Li[r0, :m], Li[r0 + 1, :m], Li[r0 + 2, :m], Li[r0 + 3, :m]
        w00, w01, w02, w03 = W[g, r0], W[g, r0 + 1], W[g, r0 + 2], W[g, r0 + 3]
        w10, w11, w12, w13 = W[g + 1, r0], W[g + 1, r0 + 1], W[g + 1, r0 + 2], W[g + 1, r0 + 3]
        w20, w21, w22, w23 = W[g + 2, r0], W[g + 2, r0 + 1], W[g + 2, r0 + 2], W[g + 2, r0 + 3]
        w30, w31, w32, w33 = W[g + 3, r0], W[g + 3, r0 + 1], W[g + 3, r0 + 2], W[g + 3, r0 + 3]
        w40, w41, w42, w43 = W[g + 4, r0], W[g + 4, r0 + 1], W[g + 4, r0 + 2], W[g + 4, r0 + 3]
        w50, w51, w52, w53 = W[g + 5, r0], W[g + 5, r0 + 1], W[g + 5, r0 + 2], W[g + 5, r0 + 3]
        u0, u1, u2 = U[g, :m], U[g + 1, :m], U[g + 2, :m]
        u3, u4, u5 = U[g + 3, :m], U[g + 4, :m], U[g + 5, :m]
        for c in range(m):
            v0, v1, v2, v3 = p0[c], p1[c], p2[c], p3[c]
            u0[c] += w00 * v0 + w01 * v1 + w02 * v2 + w03 * v3
            u1[c] += w10 * v0 + w11 * v1 + w12 * v2 + w13 * v3
            u2[c] += w20 * v0 + w21 * v1 + w22 * v2 + w23 * v3
            u3[c] += w30 * v0 + w31 * v1 + w32 * v2 + w33 * v3
            u4[c] += w40 * v0 + w41 * v1 + w42 * v2 + w43 * v3
            u5[c] += w50 * v0 + w51 * v1 + w52 * v2 + w53 * v3
        for r in range(r0 + 1, r0 + _ROWS):  # the triangle's tail of this row block
            for c in range(m, r + 1):
                v = Li[r, c]
                for a in range(_GROUP):
                    U[g + a, c] += W[g + a, r] * v
    for r in range(n4, n):
        _row_dots(Li, r, Bt, g, W)
        for c in range(r + 1):
            v = Li[r, c]
            for a in range(_GROUP):
                U[g + a, c] += W[g + a, r] * v


@njit(cache=True, fastmath=_FLAGS, nogil=True)
def _append_kernel(  # pragma: no cover - compiled
    L: NDArray[np.float64],
    Li: NDArray[np.float64],
    n: int,
    K12: NDArray[np.float64],
    K22: NDArray[np.float64],
) -> int:
    """Write k new rows of ``L`` and of ``L⁻¹`` (both (cap, cap) C-order buffers whose
    leading n×n blocks are current; the new rows are contiguous) for the new covariance rows
    ``K12`` (n, k) and ``K22`` (k, k).

    Returns −1, or the index (0…k−1) of the first Schur-complement pivot that is not
    positive (nothing then counts as written: the caller keeps its row count).
    """
    k = K22.shape[0]
    kp = -(-k // _GROUP) * _GROUP
    Bt = np.zeros((kp, n))
    Bt[:k] = K12.T
    W = np.empty((kp, n))  # rows :k are L21 = (L11⁻¹ K12)ᵀ
    U = np.zeros((kp, n))  # rows :k are L21 L11⁻¹
    for g in range(0, kp, _GROUP):
        _lower_pass(Li, n, Bt, g, W, U)
    # L22 = chol(K22 − L21 L21ᵀ) and its inverse, by forward substitution (k × k)
    S = np.empty((k, k))
    for a in range(k):
        for b in range(a + 1):
            acc = 0.0
            for r in range(n):
                acc += W[a, r] * W[b, r]
            S[a, b] = K22[a, b] - acc
    L22 = np.zeros((k, k))
    for j in range(k):
        d = S[j, j]
        for m in range(j):
            d -= L22[j, m] * L22[j, m]
        if not d > 0.0:  # also NaN
            return j
        L22[j, j] = np.sqrt(d)
        for i in range(j + 1, k):
            acc = S[i, j]
            for m in range(j):
                acc -= L22[i, m] * L22[j, m]
            L22[i, j] = acc / L22[j, j]
    L22i = lower_inverse(L22)
    for a in range(k):
        for c in range(n):
            L[n + a, c] = W[a, c]
            acc = 0.0
            for b in range(a + 1):
                acc += L22i[a, b] * U[b, c]
            Li[n + a, c] = -acc
        for c in range(k):
            L[n + a, n + c] = L22[a, c]
            Li[n + a, n + c] = L22i[a, c]
    return -1


@njit(cache=True, fastmath=_FLAGS, nogil=True)
def _new_rows_solve(  # pragma: no cover - compiled
    L: NDArray[np.float64],
    Li: NDArray[np.float64],
    s: int,
    z: NDArray[np.float64],
    b_new: NDArray[np.float64],
) -> NDArray[np.float64]:
    """``Li[s:s+k, s:s+k] (b_new − L[s:s+k, :s] z)`` for the k rows appended at row s."""
    k = b_new.shape[0]
    rhs = np.empty(k)
    for a in range(k):
        acc = 0.0
        row = L[s + a, :s]
        for c in range(s):
            acc += row[c] * z[c]
        rhs[a] = b_new[a] - acc
    out = np.zeros(k)
    for a in range(k):
        for b in range(a + 1):
            out[a] += Li[s + a, s + b] * rhs[b]
    return out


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
        self._buf: NDArray[np.float64] = np.zeros((_INITIAL_CAPACITY, _INITIAL_CAPACITY))
        self._inv: NDArray[np.float64] = np.zeros_like(self._buf)  # L⁻¹, same layout
        self.n = 0

    # -- access -------------------------------------------------------------------------
    @property
    def L(self) -> NDArray[np.float64]:
        """The factor, shape (n, n): a view into the buffer (lower triangle; upper is zero)."""
        return self._buf[: self.n, : self.n]

    def inverse(self) -> NDArray[np.float64]:
        """``L⁻¹``, shape (n, n): a view into a buffer (lower triangular), always current.

        Computed by :meth:`reset` (n³/3 flops) and extended by every :meth:`append`, using
        that the inverse of ``[[L11, 0], [L21, L22]]`` is ``[[L11⁻¹, 0], [−L22⁻¹ L21 L11⁻¹,
        L22⁻¹]]``.
        """
        return self._inv[: self.n, : self.n]

    def _reserve(self, n_total: int) -> None:
        cap = self._buf.shape[0]
        if n_total <= cap:
            return
        while cap < n_total:
            cap *= 2
        new = np.zeros((cap, cap))
        new[: self.n, : self.n] = self.L
        self._buf = new
        new_inv = np.zeros((cap, cap))
        new_inv[: self.n, : self.n] = self._inv[: self.n, : self.n]
        self._inv = new_inv

    # -- building -----------------------------------------------------------------------
    def reset(self, K: NDArray[np.float64], min_pivot_sq: NDArray[np.float64]) -> None:
        """Factor ``K`` (n, n) from scratch (LAPACK potrf), replacing the current factor."""
        n = K.shape[0]
        self.n = 0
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
            self._set_inverse(L)
        self.n = n

    def _set_inverse(self, L: NDArray[np.float64]) -> None:
        """Set ``L⁻¹`` from a contiguous factor L (m, m) (a buffer view costs a copy)."""
        m = L.shape[0]
        self._inv[:m, :m] = sla.solve_triangular(L, np.eye(m), lower=True, check_finite=False)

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
        self._reserve(n + k)
        K12c = np.ascontiguousarray(K12, dtype=np.float64)
        K22c = np.ascontiguousarray(K22, dtype=np.float64)
        bad = _append_kernel(self._buf, self._inv, n, K12c, K22c)
        if bad >= 0:
            S = K22c - K12c.T @ self.solve(K12c) if n else K22c
            raise NumericalError(
                f"Cholesky update lost positive definiteness at row {n + bad}: the Schur "
                f"complement of the {k} new rows has min diagonal {float(np.min(np.diag(S))):.3g}"
            )
        self._check_pivots(np.diag(self._buf[n : n + k, n : n + k]), min_pivot_sq, n)
        self.n = n + k
        return self._buf[n : n + k, :n], self._buf[n : n + k, n : n + k]

    def new_rows_solve(
        self, z: NDArray[np.float64], b_new: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """The last k entries of ``L⁻¹ b`` after an :meth:`append` of k rows, given
        ``z = L11⁻¹ b[:n − k]`` (n − k,) and ``b_new = b[n − k:]`` (k,):
        ``L22⁻¹ (b_new − L21 z)``, O(n k), compiled (no BLAS call: a GEMV this size would
        wake OpenBLAS's thread pool beyond n ≈ 1,500)."""
        n, k = self.n, b_new.shape[0]
        return _new_rows_solve(
            self._buf, self._inv, n - k, np.ascontiguousarray(z, dtype=np.float64), b_new
        )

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
        self._set_inverse(np.array(self._buf[: i0 + m, : i0 + m], order="F"))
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
    def solve(self, B: NDArray[np.floating]) -> NDArray[np.float64]:
        """``L⁻¹ B`` for B of shape (n,) or (n, m), as one product with the kept inverse."""
        out: NDArray[np.float64] = self.inverse() @ B
        return out

    def solve_T(self, B: NDArray[np.floating]) -> NDArray[np.float64]:
        """``L⁻ᵀ B`` for B of shape (n,) or (n, m)."""
        out: NDArray[np.float64] = self.inverse().T @ B
        return out
