"""The watched-set update: one fused pass over the cached ``V = L⁻¹ K(X, Q)`` for k new
training rows (numba, single-threaded, GIL-free, cached to disk).

Per column tile it forms ``L21 V`` (the product, FMA- and memory-bound), the kernel block
``K(X_new, Q)`` (:mod:`.thin_plate`, inlined), the k × k triangular apply, and folds the new
rows into the mean and the sum of squares, so V is read once. The callers split the columns
over threads (:func:`.parallel.run_blocks`).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from heftkit.shape._engine import thin_plate as tp
from heftkit.shape._engine.factor_loops import lower_inverse

__all__ = ["WATCH_ALIGN", "WATCH_GROUP", "WATCH_TILE", "watch_extend"]


#: Most query columns per tile of :func:`watch_extend` (a column range is cut into equal
#: tiles of at most this many, multiples of :data:`WATCH_ALIGN`). The (k, tile) accumulator
#: (96 KiB for k = 6) and the four row pieces of V it is updated from sit in L2 while the
#: rows of V stream through; longer row pieces (16 KiB) stream better than 4 KiB ones (the
#: tile-width A/B is in docs/benchmarks-gpis.md).
WATCH_TILE = 2048
#: Column granularity of tiles and blocks (one 64-byte cache line of float64).
WATCH_ALIGN = 8
#: Rows of ``L21`` per register group of the :func:`watch_extend` product (the kernel pads
#: ``L21`` with zero rows to a multiple of this).
WATCH_GROUP = 6


@njit(cache=True, fastmath=True, nogil=True)
def watch_extend(  # pragma: no cover - compiled
    Qt: NDArray[np.float64],
    Xnew: NDArray[np.float64],
    params: tuple[float, ...],
    L21: NDArray[np.float64],
    L22: NDArray[np.float64],
    z_new: NDArray[np.float64],
    V: NDArray[np.float64],
    n: int,
    mean: NDArray[np.float64],
    sumsq: NDArray[np.float64],
    j0: int,
    j1: int,
    tile: int,
) -> None:
    """One fused pass of a watched-set update over query columns ``j0:j1``.

    With ``V[:n] = L⁻¹ K(X, Q)`` and the factor grown by rows ``[L21 L22]`` for k new inputs,
    writes ``V[n:n+k] = L22⁻¹ (K(X_new, Q) − L21 V[:n])`` and adds ``z_newᵀ V[n:n+k]`` to
    ``mean`` and ``colsum(V[n:n+k]²)`` to ``sumsq``, for the columns ``j0:j1`` only (so
    disjoint column ranges can run on different threads).

    Parameters
    ----------
    Qt : (3, q) query points, transposed, C order.   Xnew : (k, 3) new inputs.
    params : the kernel's parameters (``ThinPlateKernel.params``).
    L21 : (k, n).   L22 : (k, k) lower triangular.   z_new : (k,).
    V : (cap, q) cache buffer, cap >= n + k.   mean, sumsq : (q,), updated in place.
    tile : most query columns per accumulator tile (:data:`WATCH_TILE`); ``j0:j1`` is cut
        into equal tiles (multiples of :data:`WATCH_ALIGN`, the last one shorter), not into
        full tiles and a short remainder (a short tile costs nearly as much as a full one).
    """
    k = Xnew.shape[0]
    # L21 padded to whole register groups and L22⁻¹, per call (O(k n + k³)): in Python they
    # were cold scipy/numpy calls after the pass over V (docs/benchmarks-gpis.md)
    kp = -(-k // WATCH_GROUP) * WATCH_GROUP
    L21p = np.zeros((kp, n))
    L21p[:k] = L21[:, :n]
    L22_inv = lower_inverse(L22)
    width = max(j1 - j0, 1)
    n_tiles = -(-width // tile)
    T = -(-width // (n_tiles * WATCH_ALIGN)) * WATCH_ALIGN
    kc = tp.constants(params)
    acc = np.empty((kp, T))
    tmp = np.empty(T)
    n4 = n - n % 4
    for t0 in range(j0, j1, T):
        m = min(T, j1 - t0)
        acc[:, :m] = 0.0
        for g in range(0, kp, 6):
            a0 = acc[g]
            a1 = acc[g + 1]
            a2 = acc[g + 2]
            a3 = acc[g + 3]
            a4 = acc[g + 4]
            a5 = acc[g + 5]
            c0 = L21p[g]
            c1 = L21p[g + 1]
            c2 = L21p[g + 2]
            c3 = L21p[g + 3]
            c4 = L21p[g + 4]
            c5 = L21p[g + 5]
            for i in range(0, n4, 4):
                # 24 scalars hoisted out of the column loop, which then touches only the
                # accumulator rows and four rows of V (so LLVM vectorises it)
                l00, l01, l02, l03 = c0[i], c0[i + 1], c0[i + 2], c0[i + 3]
                l10, l11, l12, l13 = c1[i], c1[i + 1], c1[i + 2], c1[i + 3]
                l20, l21, l22, l23 = c2[i], c2[i + 1], c2[i + 2], c2[i + 3]
                l30, l31, l32, l33 = c3[i], c3[i + 1], c3[i + 2], c3[i + 3]
                l40, l41, l42, l43 = c4[i], c4[i + 1], c4[i + 2], c4[i + 3]
                l50, l51, l52, l53 = c5[i], c5[i + 1], c5[i + 2], c5[i + 3]
                r0 = V[i, t0 : t0 + m]
                r1 = V[i + 1, t0 : t0 + m]
                r2 = V[i + 2, t0 : t0 + m]
                r3 = V[i + 3, t0 : t0 + m]
                for j in range(m):
                    v0 = r0[j]
                    v1 = r1[j]
                    v2 = r2[j]
                    v3 = r3[j]
                    a0[j] += l00 * v0 + l01 * v1 + l02 * v2 + l03 * v3
                    a1[j] += l10 * v0 + l11 * v1 + l12 * v2 + l13 * v3
                    a2[j] += l20 * v0 + l21 * v1 + l22 * v2 + l23 * v3
                    a3[j] += l30 * v0 + l31 * v1 + l32 * v2 + l33 * v3
                    a4[j] += l40 * v0 + l41 * v1 + l42 * v2 + l43 * v3
                    a5[j] += l50 * v0 + l51 * v1 + l52 * v2 + l53 * v3
            for i in range(n4, n):
                r0 = V[i, t0 : t0 + m]
                for kk in range(g, g + 6):
                    c = L21p[kk, i]
                    a = acc[kk]
                    for j in range(m):
                        a[j] += c * r0[j]
        # rhs = K(X_new, Q) − L21 V, in place
        q0 = Qt[0, t0 : t0 + m]
        q1 = Qt[1, t0 : t0 + m]
        q2 = Qt[2, t0 : t0 + m]
        for kk in range(k):
            x0, x1, x2 = Xnew[kk, 0], Xnew[kk, 1], Xnew[kk, 2]
            a = acc[kk]
            for j in range(m):
                d0 = q0[j] - x0
                d1 = q1[j] - x1
                d2 = q2[j] - x2
                a[j] = tp.value(d0 * d0 + d1 * d1 + d2 * d2, kc) - a[j]
        # V2 = L22⁻¹ rhs, stored, and folded into the mean and the sum of squares
        mu = mean[t0 : t0 + m]
        ss = sumsq[t0 : t0 + m]
        for kk in range(k):
            tmp[:m] = 0.0
            for ll in range(kk + 1):
                c = L22_inv[kk, ll]
                a = acc[ll]
                for j in range(m):
                    tmp[j] += c * a[j]
            row = V[n + kk, t0 : t0 + m]
            zk = z_new[kk]
            for j in range(m):
                t = tmp[j]
                row[j] = t
                mu[j] += zk * t
                ss[j] += t * t
