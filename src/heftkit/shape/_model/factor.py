"""A growable lower Cholesky factor ``K = L Lᵀ`` with O(n² k) row appends.

Appending k rows to a factored n×n matrix needs only ``L21 = (L⁻¹ K12)ᵀ`` and the factor of
the k×k Schur complement ``K22 − L21 L21ᵀ`` (Golub & Van Loan, *Matrix Computations*, 4th ed.,
Sec. 4.2). The inverse ``L⁻¹`` is kept and extended in the same call (its new rows are
``[−L22⁻¹ L21 L11⁻¹, L22⁻¹]``, another 2 n² k flops), so every solve is one product. Both
live in preallocated buffers whose capacity grows by a quarter when full (amortised O(1)
copies per row, at most 1.25² ≈ 1.6× the memory the rows need), bounded by ``max_bytes``:
a factor that would not fit raises :class:`~heftkit.errors.CapacityError` before anything
is allocated.

The append is one compiled loop of the engine
(:func:`heftkit.shape._engine.factor_loops.append_rows`): one pass over the rows of the lower
triangle of ``L⁻¹`` (dots with each row give ``L21 = (L⁻¹ K12)ᵀ``; axpys with the same rows,
still in L1, give ``L21 L11⁻¹``) and the k×k work. Both buffers are row-major, so the k new
rows are contiguous writes. For these skinny products (k ≤ ~10 columns) BLAS is the wrong
tool: ``dgemm`` packs the n×n operand first and ``dtrmm``/``dtrsm`` run at GEMV speed (the
figures are in docs/benchmarks-gpis.md).

Every new pivot is checked: in exact arithmetic the Schur complement of a kernel matrix plus a
diagonal noise ``s_i`` has pivots ``l_ii² >= s_i``; a pivot far below that means rounding has
taken over, and :class:`~heftkit.errors.NumericalError` is raised instead of returning a
factor that silently lost positive definiteness.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from heftkit.errors import CapacityError, NumericalError
from heftkit.shape import _engine

__all__ = ["IncrementalCholesky", "check_capacity", "max_rows"]

#: Initial row capacity of the factor buffer.
_INITIAL_CAPACITY = 256
#: A full buffer grows to this multiple of its rows (or of the rows asked for, if more).
GROWTH = 1.25
#: Bytes per row² of the factor: L and L⁻¹ in float64.
BYTES_PER_ROW_SQ = 2 * 8
#: Pivots² below this many machine epsilons of the diagonal scale are rounding noise.
ROUNDING_FACTOR = 1e3


def max_rows(max_bytes: int | None) -> int | None:
    """Most rows a factor (L and L⁻¹, float64) may have within ``max_bytes``; None: any."""
    return None if max_bytes is None else int(np.sqrt(max_bytes / BYTES_PER_ROW_SQ))


def check_capacity(n_total: int, limit_rows: int | None) -> None:
    """Raise :class:`CapacityError`, with the sizes, if ``n_total`` rows exceed ``limit_rows``.

    Parameters
    ----------
    n_total : int
        Training rows the factor would hold.
    limit_rows : int or None
        :func:`max_rows` of ``GPISConfig.max_factor_bytes``; None: no bound.
    """
    if limit_rows is None or n_total <= limit_rows:
        return
    need = BYTES_PER_ROW_SQ * n_total**2
    bound = BYTES_PER_ROW_SQ * limit_rows**2
    raise CapacityError(
        f"the shape model would need {n_total} training rows, whose factor (L and L⁻¹, "
        f"2 × {n_total}² × 8 B) takes {need / 2**30:.3g} GiB, more than "
        f"GPISConfig.max_factor_bytes allows ({bound / 2**30:.3g} GiB, {limit_rows} rows); "
        f"use fewer contacts (GPISConfig.max_contacts), cloud points or free-space sites, or "
        f"raise the bound"
    )


def _touched_zeros(cap: int) -> NDArray[np.float64]:
    """A zeroed (cap, cap) buffer with every page written now.

    ``np.zeros`` maps pages lazily: each appended row would then fault in fresh pages inside
    the add (12-14 minor faults per 6-row contact at n ≈ 500, counted with ``getrusage``;
    docs/benchmarks-gpis.md, session 12). Writing the zeros here moves that cost to the
    growth, which copies the factor anyway."""
    buf = np.empty((cap, cap))
    buf.fill(0.0)
    return buf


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
    max_bytes : int, optional
        Most bytes the two n×n buffers (L and L⁻¹) may take; None: unbounded.
    """

    def __init__(self, pivot_tolerance: float, scale: float, max_bytes: int | None = None) -> None:
        self.pivot_tolerance = float(pivot_tolerance)
        self.max_rows = max_rows(max_bytes)
        self.rounding_floor = ROUNDING_FACTOR * float(np.finfo(np.float64).eps) * float(scale)
        self._buf: NDArray[np.float64] = _touched_zeros(_INITIAL_CAPACITY)
        self._inv: NDArray[np.float64] = _touched_zeros(_INITIAL_CAPACITY)  # L⁻¹, same layout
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

    def truncate(self, n: int) -> None:
        """Forget every row from ``n`` on (the rows before it are untouched)."""
        if not 0 <= n <= self.n:
            raise ValueError(f"truncate: n must lie in [0, {self.n}], got {n}")
        self.n = n

    def room(self, k: int) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
        """The buffers of L and ``L⁻¹`` ((cap, cap), C order) if they hold k more rows as they
        are, else None (then :meth:`append` grows them). A compiled append writes rows n to
        n + k − 1 of both and :meth:`commit` counts them in."""
        if self.n + k > self._buf.shape[0]:
            return None
        return self._buf, self._inv

    def commit(self, k: int) -> None:
        """Count the k rows a compiled append wrote past :attr:`n` (into :meth:`room`'s
        buffers, pivots checked) as part of the factor."""
        self.n += k

    def check_capacity(self, n_total: int) -> None:
        """Raise :class:`CapacityError` if a factor of ``n_total`` rows exceeds the bound."""
        check_capacity(n_total, self.max_rows)

    def _reserve(self, n_total: int) -> None:
        check_capacity(n_total, self.max_rows)
        cap = self._buf.shape[0]
        if n_total <= cap:
            return
        cap = max(n_total, int(np.ceil(GROWTH * cap)))
        if self.max_rows is not None:
            cap = min(cap, self.max_rows)
        new = _touched_zeros(cap)
        new[: self.n, : self.n] = self.L
        self._buf = new
        new_inv = _touched_zeros(cap)
        new_inv[: self.n, : self.n] = self._inv[: self.n, : self.n]
        self._inv = new_inv

    # -- building -----------------------------------------------------------------------
    def reset(self, K: NDArray[np.float64], min_pivot_sq: NDArray[np.float64]) -> None:
        """Factor ``K`` (n, n) from scratch (LAPACK potrf), replacing the current factor."""
        n = K.shape[0]
        self.n = 0
        self._reserve(n)
        # One BLAS thread here too: OpenBLAS's pool, once woken, spin-waits and then competes
        # with the query threads for the cores (docs/benchmarks-gpis.md).
        with _engine.single_blas_thread():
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
        bad = _engine.append_rows(self._buf, self._inv, n, K12c, K22c)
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
        wake OpenBLAS's thread pool for large n)."""
        n, k = self.n, b_new.shape[0]
        return _engine.new_rows_solve(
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
