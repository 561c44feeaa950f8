"""The thin-plate covariance function of the shape GP and its analytic gradient.

The thin-plate (TP) kernel of Williams & Fitzgibbon [1]_, used for GP implicit surfaces by
Dragiev et al. [2]_ and in the heftkit paper (Eq. 3), is

    k(d) = (2 d³ − 3 R d² + R³) / 12,     d = ‖x − x'‖.

It is a valid (positive semi-definite) covariance only for d ≤ R, i.e. when R is at least the
largest distance between any two points the kernel is evaluated on -- training and query
points alike. :class:`ThinPlateKernel` enforces that on every evaluation and raises
:class:`~heftkit.errors.KernelRangeError` with the numbers when it is violated.

Its derivatives need no division by d:

    dk/dd = d (d − R) / 2,      ∂k/∂x = (d − R)/2 · (x − x').

The numpy form here serves the dense matrices (the fit, tests, references); the hot loops use
the compiled form, :mod:`heftkit.shape._engine.thin_plate`, with the same formula, and get
the kernel's :attr:`ThinPlateKernel.params`.

References
----------
.. [1] O. Williams and A. Fitzgibbon, "Gaussian process implicit surfaces", Gaussian Processes
   in Practice workshop, 2007.
.. [2] S. Dragiev, M. Toussaint and M. Gienger, "Gaussian process implicit surfaces for shape
   estimation and grasping", ICRA 2011.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit._validation import as_array, check_positive
from heftkit.errors import KernelRangeError, ShapeError

__all__ = ["RANGE_RTOL", "ThinPlateKernel", "sq_distances"]

#: Relative slack on the ``d ≤ R`` check, so rounding in d does not trip it.
RANGE_RTOL = 1e-9


def sq_distances(
    A: NDArray[np.float64], B: NDArray[np.float64], *, out: NDArray[np.float64] | None = None
) -> NDArray[np.float64]:
    """Squared Euclidean distances between the rows of ``A`` (a, 3) and ``B`` (b, 3).

    Uses ``|a|² + |b|² − 2 a·b`` (one BLAS product), clipped at 0. Centre both point sets near
    the origin first: the rounding error is about ``eps · max|a|²``.

    Returns
    -------
    ndarray, shape (a, b)
        Squared distances, m², in the dtype of ``A``.
    """
    out = np.matmul(A, (-2.0 * B).T, out=out)
    out += np.einsum("ij,ij->i", A, A)[:, None]
    out += np.einsum("ij,ij->i", B, B)[None, :]
    np.maximum(out, 0.0, out=out)
    return out


@dataclass(frozen=True)
class ThinPlateKernel:
    """Thin-plate covariance ``k(d) = (2d³ − 3Rd² + R³)/12`` (paper Eq. 3).

    Parameters
    ----------
    R : float
        Kernel range, m: must be at least the largest distance between any two points the
        kernel is evaluated on (checked on every call).
    """

    R: float
    """Kernel range, m (> 0)."""

    def __post_init__(self) -> None:
        check_positive(float(self.R), "R")
        object.__setattr__(self, "R", float(self.R))

    @property
    def variance(self) -> float:
        """Prior variance ``k(0) = R³/12``, m³ (the units of the kernel)."""
        return self.R**3 / 12.0

    @property
    def params(self) -> tuple[float]:
        """The parameters the compiled kernel (:mod:`heftkit.shape._engine.thin_plate`) reads:
        ``(R,)``. Every engine loop takes this tuple, never a bare range."""
        return (self.R,)

    # -- functions of the distance ------------------------------------------------------
    def from_distance(self, d: ArrayLike, *, check: bool = True) -> NDArray[np.float64]:
        """Kernel value for distances ``d`` (any shape), m.

        Raises
        ------
        KernelRangeError
            If ``check`` and some ``d > R`` (or ``d < 0``).
        """
        dist = np.array(d, dtype=np.float64)  # a copy: _value_in_place writes into it
        if check:
            self.check_distance(dist)
        return self._value_in_place(dist, dist * dist)

    def derivative(self, d: ArrayLike) -> NDArray[np.float64]:
        """Derivative ``dk/dd = d (d − R) / 2`` for distances ``d`` (any shape), m."""
        dist = np.asarray(d, dtype=np.float64)
        return dist * self._grad_factor(dist)

    def _value_in_place(
        self, d: NDArray[np.float64], d2: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """``k = d²·(d/6 − R/4) + R³/12`` from distances d and their squares d2, written into
        (and returning) ``d``: the one numpy copy of the formula."""
        d *= 1.0 / 6.0
        d -= self.R / 4.0
        d *= d2
        d += self.R**3 / 12.0
        return d

    def _grad_factor(self, d: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(1/d) dk/dd = (d − R)/2``, so that ``∂k/∂x = (d − R)/2 · (x − x')``."""
        out: NDArray[np.float64] = (d - self.R) / 2.0
        return out

    def check_distance(self, d: NDArray[np.floating], what: str = "points") -> None:
        """Raise :class:`KernelRangeError` if any distance lies outside ``[0, R]``."""
        if d.size == 0:
            return
        d_max = float(np.max(d))
        if d_max > self.R * (1.0 + RANGE_RTOL) or float(np.min(d)) < 0.0:
            raise KernelRangeError(
                f"thin-plate kernel evaluated at distance {d_max:.6g} m between {what}, beyond "
                f"its range R = {self.R:.6g} m (a valid covariance needs d <= R)"
            )

    # -- matrices -----------------------------------------------------------------------
    def __call__(
        self,
        A: ArrayLike,
        B: ArrayLike | None = None,
        *,
        check: bool = True,
    ) -> NDArray[np.float64]:
        """Kernel matrix ``K[i, j] = k(‖A_i − B_j‖)``.

        Parameters
        ----------
        A : array_like, shape (a, 3)
            Points, m.
        B : array_like, shape (b, 3), optional
            Points, m; defaults to ``A``.
        check : bool
            Raise :class:`KernelRangeError` if a distance exceeds ``R``.

        Returns
        -------
        ndarray, shape (a, b)
        """
        a = _points(A, "A")
        b = a if B is None else _points(B, "B")
        d2 = sq_distances(a, b)
        return self._from_sq(d2, check=check)

    def _from_sq(self, d2: NDArray[np.float64], *, check: bool) -> NDArray[np.float64]:
        """Kernel values from squared distances; overwrites nothing, returns a new array."""
        d = np.sqrt(d2)
        if check:
            self.check_distance(d)
        return self._value_in_place(d, d2)

    def gradient(self, A: ArrayLike, B: ArrayLike, *, check: bool = True) -> NDArray[np.float64]:
        """Gradient of ``k(A_i, B_j)`` with respect to ``A_i``: ``(d − R)/2 · (A_i − B_j)``.

        Returns
        -------
        ndarray, shape (a, b, 3)
            m² (kernel units per metre).
        """
        a = _points(A, "A")
        b = _points(B, "B")
        diff = a[:, None, :] - b[None, :, :]
        d = np.sqrt(np.einsum("ijk,ijk->ij", diff, diff))
        if check:
            self.check_distance(d)
        out: NDArray[np.float64] = self._grad_factor(d)[:, :, None] * diff
        return out

    def weighted_gradient(
        self,
        A: NDArray[np.float64],
        B: NDArray[np.float64],
        weights: NDArray[np.float64],
        d: NDArray[np.floating],
    ) -> NDArray[np.float64]:
        """``Σ_j w_j ∂k(A_i, B_j)/∂A_i`` without forming the (a, b, 3) tensor.

        Parameters
        ----------
        A : ndarray, shape (a, 3)
            Points, m.
        B : ndarray, shape (b, 3)
            Points, m.
        weights : ndarray, shape (b,)
            Weights ``w_j``.
        d : ndarray, shape (a, b)
            Distances ``‖A_i − B_j‖`` (already checked against R), m.

        Returns
        -------
        ndarray, shape (a, 3)
        """
        # Σ_j w_j (d_ij − R)/2 (a_i − b_j)
        #   = ½ [ a_i (d_i·w) − d_i·(w ∘ B) − R (a_i Σw − wᵀB) ]
        dw = (d @ weights.astype(d.dtype, copy=False)).astype(np.float64)
        dwb = (d @ (weights[:, None] * B).astype(d.dtype, copy=False)).astype(np.float64)
        sw = float(np.sum(weights))
        wb = weights @ B
        out = A * (dw - self.R * sw)[:, None] - dwb + self.R * wb[None, :]
        out *= 0.5
        return out


def _points(value: ArrayLike, name: str) -> NDArray[np.float64]:
    arr = as_array(value, (None, 3), name)
    if arr.shape[0] == 0:
        raise ShapeError(f"{name} must hold at least one point, got shape {arr.shape}")
    return arr
