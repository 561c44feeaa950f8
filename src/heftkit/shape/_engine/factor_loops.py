"""Compiled loops of the growable Cholesky factor (:mod:`heftkit.shape._model.factor`): the row
append and the forward substitution for the appended rows (numba, single-threaded, GIL-free,
cached to disk).

One pass over the rows of the lower triangle of ``L⁻¹`` (row-major) gives both
``L21 = (L⁻¹ K12)ᵀ`` (six dots per row) and ``L21 L11⁻¹`` (axpys with the same rows while they
sit in L1); then the k×k Cholesky of the Schur complement and its inverse (Golub & Van Loan,
*Matrix Computations*, 4th ed., Sec. 4.2).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["append_rows", "lower_inverse", "new_rows_solve"]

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
def append_rows(  # pragma: no cover - compiled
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
def new_rows_solve(  # pragma: no cover - compiled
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
