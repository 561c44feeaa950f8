"""Fused kernel loops: kernel blocks, the new rows' covariances, the posterior mean and its
gradient (numba, single-threaded, GIL-free, cached to disk).

numpy evaluates ``k(‖q − x‖)`` for a (c, n) block in about eight memory passes; these loops do
it in one, and for the posterior mean (and its gradient) never form the matrix at all. The
kernel itself is :mod:`.thin_plate` (inlined): the loops take the kernel's ``params`` tuple.
Every loop releases the GIL (``nogil``): the callers split the rows over threads themselves
(:func:`.parallel.run_blocks`), so no numba or OpenMP pool ever spins next to BLAS.
``cache=True`` keeps the JIT cost off every later process start.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from heftkit.shape._engine import thin_plate as tp

__all__ = ["kernel_fill", "kernel_mean", "kernel_mean_grad", "kernel_new_rows", "row_sumsq"]


@njit(cache=True, fastmath=True, nogil=True)
def kernel_fill(  # pragma: no cover - compiled
    Q: NDArray[np.float64],
    Xt: NDArray[np.float64],
    params: tuple[float, ...],
    out: NDArray[np.float64],
) -> None:
    """``out[i, j] = k(‖Q_i − X_j‖)`` for Q (c, 3), ``Xt = Xᵀ`` (3, n) C order; out (c, n)."""
    c, n = Q.shape[0], Xt.shape[1]
    x0, x1, x2 = Xt[0], Xt[1], Xt[2]
    kc = tp.constants(params)
    for i in range(c):
        q0, q1, q2 = Q[i, 0], Q[i, 1], Q[i, 2]
        for j in range(n):
            d0 = q0 - x0[j]
            d1 = q1 - x1[j]
            d2 = q2 - x2[j]
            out[i, j] = tp.value(d0 * d0 + d1 * d1 + d2 * d2, kc)


@njit(cache=True, fastmath=True, nogil=True)
def kernel_new_rows(  # pragma: no cover - compiled
    X: NDArray[np.float64],
    Xnew: NDArray[np.float64],
    params: tuple[float, ...],
    diag: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The covariances of k new training rows: ``K12[i, j] = k(‖X_i − Xnew_j‖)`` (n, k) and
    ``K22 = K(Xnew, Xnew) + diag(diag)`` (k, k), for X (n, 3) and Xnew (k, 3): two
    :func:`kernel_fill` calls in one compiled call (no Python between them).

    ``K12`` is filled as ``K12ᵀ`` (k, n) and returned as its transpose (a Fortran-ordered
    view): the fill's inner loop then runs over the n training rows and vectorises (over k
    it did not; 4.5 instead of 6.6 µs at n = 506, k = 6), and the factor append, which
    works on ``K12ᵀ``, copies contiguous rows. The same values to the bit (a kernel value
    does not depend on the order of its two points or of the loop)."""
    n, k = X.shape[0], Xnew.shape[0]
    Xt = np.ascontiguousarray(X.T)
    Xnew_t = np.ascontiguousarray(Xnew.T)
    K12t = np.empty((k, n))
    K22 = np.empty((k, k))
    kernel_fill(Xnew, Xt, params, K12t)
    kernel_fill(Xnew, Xnew_t, params, K22)
    for j in range(k):
        K22[j, j] += diag[j]
    return K12t.T, K22


@njit(cache=True, fastmath=True, nogil=True)
def kernel_mean(  # pragma: no cover - compiled
    Q: NDArray[np.float64],
    Xt: NDArray[np.float64],
    w: NDArray[np.float64],
    params: tuple[float, ...],
    out: NDArray[np.float64],
) -> None:
    """``out[i] = Σ_j w_j k(‖Q_i − X_j‖)`` for every row of Q (c, 3), ``Xt = Xᵀ`` (3, n)."""
    c, n = Q.shape[0], Xt.shape[1]
    x0, x1, x2 = Xt[0], Xt[1], Xt[2]
    kc = tp.constants(params)
    wsum = 0.0
    for j in range(n):
        wsum += w[j]
    for i in range(c):
        q0, q1, q2 = Q[i, 0], Q[i, 1], Q[i, 2]
        acc = 0.0
        for j in range(n):
            d0 = q0 - x0[j]
            d1 = q1 - x1[j]
            d2 = q2 - x2[j]
            acc += w[j] * tp.excess(d0 * d0 + d1 * d1 + d2 * d2, kc)
        out[i] = acc + kc[0] * wsum


@njit(cache=True, fastmath=True, nogil=True)
def kernel_mean_grad(  # pragma: no cover - compiled
    Q: NDArray[np.float64],
    Xt: NDArray[np.float64],
    w: NDArray[np.float64],
    params: tuple[float, ...],
    mean: NDArray[np.float64],
    grad: NDArray[np.float64],
) -> None:
    """Mean ``Σ_j w_j k`` into ``mean`` (c,) and its gradient ``Σ_j w_j ∂k/∂Q_i`` into
    ``grad`` (c, 3)."""
    c, n = Q.shape[0], Xt.shape[1]
    x0, x1, x2 = Xt[0], Xt[1], Xt[2]
    kc = tp.constants(params)
    wsum = 0.0
    for j in range(n):
        wsum += w[j]
    for i in range(c):
        q0, q1, q2 = Q[i, 0], Q[i, 1], Q[i, 2]
        acc = 0.0
        g0 = 0.0
        g1 = 0.0
        g2 = 0.0
        for j in range(n):
            d0 = q0 - x0[j]
            d1 = q1 - x1[j]
            d2 = q2 - x2[j]
            s = d0 * d0 + d1 * d1 + d2 * d2
            acc += w[j] * tp.excess(s, kc)
            f = w[j] * tp.grad_factor(np.sqrt(s), kc)
            g0 += f * d0
            g1 += f * d1
            g2 += f * d2
        mean[i] = acc + kc[0] * wsum
        grad[i, 0] = g0
        grad[i, 1] = g1
        grad[i, 2] = g2


@njit(cache=True, fastmath=True, nogil=True)
def row_sumsq(  # pragma: no cover - compiled
    A: NDArray[np.float64], offset: float, sign: float, out: NDArray[np.float64]
) -> None:
    """``out[j] = offset + sign · Σ_i A[j, i]²`` for A (c, n) C order (a column sum of
    squares of the Fortran-ordered ``Aᵀ``), without the GIL."""
    c, n = A.shape
    for j in range(c):
        row = A[j]
        acc = 0.0
        for i in range(n):
            acc += row[i] * row[i]
        out[j] = offset + sign * acc
