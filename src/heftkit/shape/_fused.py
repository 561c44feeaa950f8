"""Fused thin-plate kernel loops (numba, single-threaded, cached to disk).

numpy evaluates ``k(‖q − x‖)`` for a (c, n) block in about eight memory passes; these loops do
it in one, and for the posterior mean (and its gradient) never form the matrix at all. They
run on one thread on purpose: the only other thread pool in the hot paths is OpenBLAS's, and
two pools spinning on two cores stall each other. ``cache=True`` keeps the JIT cost
(~1 s) off every later process start.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["tp_fill", "tp_mean", "tp_mean_grad"]


@njit(cache=True, fastmath=True, nogil=True)
def tp_fill(  # pragma: no cover - compiled
    Q: NDArray[np.float64], Xt: NDArray[np.float64], R: float, out: NDArray[np.float64]
) -> None:
    """``out[i, j] = k(‖Q_i − X_j‖)`` for Q (c, 3), ``Xt = Xᵀ`` (3, n) C order; out (c, n)."""
    c, n = Q.shape[0], Xt.shape[1]
    x0, x1, x2 = Xt[0], Xt[1], Xt[2]
    a = R**3 / 12.0
    b = R / 4.0
    for i in range(c):
        q0, q1, q2 = Q[i, 0], Q[i, 1], Q[i, 2]
        for j in range(n):
            d0 = q0 - x0[j]
            d1 = q1 - x1[j]
            d2 = q2 - x2[j]
            s = d0 * d0 + d1 * d1 + d2 * d2
            out[i, j] = s * (np.sqrt(s) * (1.0 / 6.0) - b) + a


@njit(cache=True, fastmath=True, nogil=True)
def tp_mean(  # pragma: no cover - compiled
    Q: NDArray[np.float64], Xt: NDArray[np.float64], w: NDArray[np.float64], R: float
) -> NDArray[np.float64]:
    """``Σ_j w_j k(‖Q_i − X_j‖)`` for every row of Q (c, 3), ``Xt = Xᵀ`` (3, n) → (c,)."""
    c, n = Q.shape[0], Xt.shape[1]
    x0, x1, x2 = Xt[0], Xt[1], Xt[2]
    a = R**3 / 12.0
    b = R / 4.0
    wsum = 0.0
    for j in range(n):
        wsum += w[j]
    out = np.empty(c)
    for i in range(c):
        q0, q1, q2 = Q[i, 0], Q[i, 1], Q[i, 2]
        acc = 0.0
        for j in range(n):
            d0 = q0 - x0[j]
            d1 = q1 - x1[j]
            d2 = q2 - x2[j]
            s = d0 * d0 + d1 * d1 + d2 * d2
            acc += w[j] * (s * (np.sqrt(s) * (1.0 / 6.0) - b))
        out[i] = acc + a * wsum
    return out


@njit(cache=True, fastmath=True, nogil=True)
def tp_mean_grad(  # pragma: no cover - compiled
    Q: NDArray[np.float64], Xt: NDArray[np.float64], w: NDArray[np.float64], R: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Mean ``Σ_j w_j k`` (c,) and its gradient ``Σ_j w_j (d − R)/2 (Q_i − X_j)`` (c, 3)."""
    c, n = Q.shape[0], Xt.shape[1]
    x0, x1, x2 = Xt[0], Xt[1], Xt[2]
    a = R**3 / 12.0
    b = R / 4.0
    wsum = 0.0
    for j in range(n):
        wsum += w[j]
    mean = np.empty(c)
    grad = np.empty((c, 3))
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
            d = np.sqrt(s)
            acc += w[j] * (s * (d * (1.0 / 6.0) - b))
            f = w[j] * 0.5 * (d - R)
            g0 += f * d0
            g1 += f * d1
            g2 += f * d2
        mean[i] = acc + a * wsum
        grad[i, 0] = g0
        grad[i, 1] = g1
        grad[i, 2] = g2
    return mean, grad
