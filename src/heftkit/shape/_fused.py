"""Fused thin-plate kernel loops and the contact-row geometry (numba, single-threaded, cached
to disk, imported on first use so that importing heftkit does not load numba).

numpy evaluates ``k(‖q − x‖)`` for a (c, n) block in about eight memory passes; these loops do
it in one, and for the posterior mean (and its gradient) never form the matrix at all.
:func:`watch_extend` is the whole watched-set update for a range of query columns in one pass
over the cached V. Every loop is single-threaded and releases the GIL (``nogil``): the callers
split the columns over threads themselves (:func:`heftkit.shape._threads.run_blocks`), so no
numba or OpenMP pool ever spins next to BLAS. ``cache=True`` keeps the JIT cost (~1 s) off
every later process start.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from heftkit.shape._chol_loops import lower_inverse

__all__ = [
    "WATCH_ALIGN",
    "WATCH_GROUP",
    "WATCH_TILE",
    "contact_points",
    "tp_fill",
    "tp_mean",
    "tp_mean_grad",
    "tp_new_rows",
    "watch_extend",
]


#: cos and sin of the three tangent-point directions of a contact, 120° apart.
_TANGENT_COS = (1.0, -0.5, -0.5)
_TANGENT_SIN = (0.0, 0.5 * np.sqrt(3.0), -0.5 * np.sqrt(3.0))


@njit(cache=True, nogil=True)
def contact_points(  # pragma: no cover - compiled
    x: NDArray[np.float64], nrm: NDArray[np.float64], eps: float, et: float, tangent: bool
) -> NDArray[np.float64]:
    """Training inputs of contacts x (m, 3) with unit normals (m, 3): per contact x, x + εn,
    x − εn and, with ``tangent``, ``x + ε_t (c t1 + s t2)`` for the three tangent directions;
    (m · r, 3). ``t1 = n × e`` (e the axis of n's smallest component, normalised),
    ``t2 = n × t1``. One compiled loop: the numpy version cost ~70 µs per contact, a fifth of
    a GPIS update."""
    m = x.shape[0]
    r = 6 if tangent else 3
    out = np.empty((m * r, 3))
    for i in range(m):
        n0, n1, n2 = nrm[i, 0], nrm[i, 1], nrm[i, 2]
        o = i * r
        for d in range(3):
            out[o, d] = x[i, d]
            out[o + 1, d] = x[i, d] + eps * nrm[i, d]
            out[o + 2, d] = x[i, d] - eps * nrm[i, d]
        if not tangent:
            continue
        a0, a1, a2 = abs(n0), abs(n1), abs(n2)
        if a0 <= a1 and a0 <= a2:  # n × e0
            u0, u1, u2 = 0.0, n2, -n1
        elif a1 <= a2:  # n × e1
            u0, u1, u2 = -n2, 0.0, n0
        else:  # n × e2
            u0, u1, u2 = n1, -n0, 0.0
        norm = np.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
        u0, u1, u2 = u0 / norm, u1 / norm, u2 / norm
        v0 = n1 * u2 - n2 * u1
        v1 = n2 * u0 - n0 * u2
        v2 = n0 * u1 - n1 * u0
        for t in range(3):
            c, s = _TANGENT_COS[t], _TANGENT_SIN[t]
            out[o + 3 + t, 0] = x[i, 0] + et * (c * u0 + s * v0)
            out[o + 3 + t, 1] = x[i, 1] + et * (c * u1 + s * v1)
            out[o + 3 + t, 2] = x[i, 2] + et * (c * u2 + s * v2)
    return out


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
def tp_new_rows(  # pragma: no cover - compiled
    X: NDArray[np.float64], Xnew: NDArray[np.float64], R: float, diag: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The covariances of k new training rows: ``K12[i, j] = k(‖X_i − Xnew_j‖)`` (n, k) and
    ``K22 = K(Xnew, Xnew) + diag(diag)`` (k, k), for X (n, 3) and Xnew (k, 3): two
    :func:`tp_fill` calls in one compiled call (no Python between them)."""
    n, k = X.shape[0], Xnew.shape[0]
    Xt = np.ascontiguousarray(Xnew.T)
    K12 = np.empty((n, k))
    K22 = np.empty((k, k))
    tp_fill(X, Xt, R, K12)
    tp_fill(Xnew, Xt, R, K22)
    for j in range(k):
        K22[j, j] += diag[j]
    return K12, K22


@njit(cache=True, fastmath=True, nogil=True)
def tp_mean(  # pragma: no cover - compiled
    Q: NDArray[np.float64],
    Xt: NDArray[np.float64],
    w: NDArray[np.float64],
    R: float,
    out: NDArray[np.float64],
) -> None:
    """``out[i] = Σ_j w_j k(‖Q_i − X_j‖)`` for every row of Q (c, 3), ``Xt = Xᵀ`` (3, n)."""
    c, n = Q.shape[0], Xt.shape[1]
    x0, x1, x2 = Xt[0], Xt[1], Xt[2]
    a = R**3 / 12.0
    b = R / 4.0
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
            s = d0 * d0 + d1 * d1 + d2 * d2
            acc += w[j] * (s * (np.sqrt(s) * (1.0 / 6.0) - b))
        out[i] = acc + a * wsum


@njit(cache=True, fastmath=True, nogil=True)
def tp_mean_grad(  # pragma: no cover - compiled
    Q: NDArray[np.float64],
    Xt: NDArray[np.float64],
    w: NDArray[np.float64],
    R: float,
    mean: NDArray[np.float64],
    grad: NDArray[np.float64],
) -> None:
    """Mean ``Σ_j w_j k`` into ``mean`` (c,) and its gradient ``Σ_j w_j (d − R)/2 (Q_i − X_j)``
    into ``grad`` (c, 3)."""
    c, n = Q.shape[0], Xt.shape[1]
    x0, x1, x2 = Xt[0], Xt[1], Xt[2]
    a = R**3 / 12.0
    b = R / 4.0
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


#: Most query columns per tile of :func:`watch_extend` (a column range is cut into equal
#: tiles of at most this many, multiples of :data:`WATCH_ALIGN`). The (k, tile) accumulator
#: (96 KiB for k = 6) and the four row pieces of V it is updated from sit in L2 while the
#: 500 rows of V stream through; longer row pieces (16 KiB) stream better than 4 KiB ones
#: (measured: the pass at n = 500, q = 10,000 took ~15 % less than with 512 columns).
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
    R: float,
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
    R : kernel range.   L21 : (k, n).   L22 : (k, k) lower triangular.   z_new : (k,).
    V : (cap, q) cache buffer, cap >= n + k.   mean, sumsq : (q,), updated in place.
    tile : most query columns per accumulator tile (:data:`WATCH_TILE`); ``j0:j1`` is cut
        into equal tiles (multiples of :data:`WATCH_ALIGN`, the last one shorter), not into
        full tiles and a short remainder (a short tile costs nearly as much as a full one).
    """
    k = Xnew.shape[0]
    # L21 padded to whole register groups and L22⁻¹, per call (O(k n + k³)): done in Python
    # they cost ~0.2 ms per update, their code and data being cold after the pass over V
    kp = -(-k // WATCH_GROUP) * WATCH_GROUP
    L21p = np.zeros((kp, n))
    L21p[:k] = L21[:, :n]
    L22_inv = lower_inverse(L22)
    width = max(j1 - j0, 1)
    n_tiles = -(-width // tile)
    T = -(-width // (n_tiles * WATCH_ALIGN)) * WATCH_ALIGN
    a_k = R**3 / 12.0
    b_k = R / 4.0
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
                s = d0 * d0 + d1 * d1 + d2 * d2
                a[j] = s * (np.sqrt(s) * (1.0 / 6.0) - b_k) + a_k - a[j]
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
