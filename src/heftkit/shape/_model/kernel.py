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

**Local term (issue 13).** The thin-plate kernel has no length scale below R: its posterior
mean is the smoothest interpolant, which cannot resolve members a few centimetres thick
from a few touches. The kernel optionally adds a compactly supported Wendland term

    k_loc(d) = σ_loc² ψ(d/ℓ),    ψ(r) = (1 − r)⁴₊ (4r + 1)

(Wendland's ψ_{3,1}, positive definite in 3-D for every point set [3]_), so the sum is
positive semi-definite wherever the thin-plate term is. ``local_variance = 0`` (the default)
is the paper's kernel exactly. With ``r = min(d/ℓ, 1)`` the term needs no branch:

    (1/d) dk_loc/dd = −20 σ_loc² (1 − r)³ / ℓ².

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
from heftkit.shape._config import GPISConfig

__all__ = ["RANGE_RTOL", "ThinPlateKernel", "kernel_for", "sq_distances"]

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


#: Wendland ψ_{3,1} coefficient of the gradient factor: ψ'(r) = −20 r (1 − r)³.
_WENDLAND_GRAD = 20.0


@dataclass(frozen=True)
class ThinPlateKernel:
    """Thin-plate covariance ``k(d) = (2d³ − 3Rd² + R³)/12`` (paper Eq. 3), optionally plus a
    compact local term ``σ_loc² ψ(d/ℓ)`` (module docstring).

    Parameters
    ----------
    R : float
        Kernel range, m: must be at least the largest distance between any two points the
        kernel is evaluated on (checked on every call).
    local_variance : float
        σ_loc², m² (>= 0); 0 (default) is the paper's kernel.
    local_length_m : float
        Support ℓ of the local term, m (> 0); unused when ``local_variance`` is 0. 1.0.
    """

    R: float
    """Kernel range, m (> 0)."""
    local_variance: float = 0.0
    """Variance σ_loc² of the local Wendland term, m²; 0 (default): the paper's kernel."""
    local_length_m: float = 1.0
    """Support radius ℓ of the local term, m; 1.0 (unused while ``local_variance`` is 0)."""

    def __post_init__(self) -> None:
        check_positive(float(self.R), "R")
        check_positive(float(self.local_variance), "local_variance", allow_zero=True)
        check_positive(float(self.local_length_m), "local_length_m")
        object.__setattr__(self, "R", float(self.R))
        object.__setattr__(self, "local_variance", float(self.local_variance))
        object.__setattr__(self, "local_length_m", float(self.local_length_m))

    @property
    def variance(self) -> float:
        """Prior variance ``k(0) = R³/12 + σ_loc²``, m³ (the units of the kernel)."""
        return self.R**3 / 12.0 + self.local_variance

    @property
    def params(self) -> tuple[float, float, float]:
        """The parameters the compiled kernel (:mod:`heftkit.shape._engine.thin_plate`) reads:
        ``(R, σ_loc², 1/ℓ)`` (``(R, 0, 0)`` for the paper's kernel). Every engine loop takes
        this tuple, never a bare range."""
        inv_l = 1.0 / self.local_length_m if self.local_variance > 0.0 else 0.0
        return (self.R, self.local_variance, inv_l)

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
        """``k = d²·(d/6 − R/4) + R³/12 + σ_loc² ψ(d/ℓ)`` from distances d and their squares
        d2, written into (and returning) ``d``: the one numpy copy of the formula."""
        local = self._local(d) if self.local_variance > 0.0 else None
        d *= 1.0 / 6.0
        d -= self.R / 4.0
        d *= d2
        d += self.R**3 / 12.0
        if local is not None:
            d += local
        return d

    def _one_minus_r(self, d: NDArray[np.floating]) -> NDArray[np.float64]:
        """``1 − min(d/ℓ, 1)``."""
        out: NDArray[np.float64] = 1.0 - np.minimum(np.asarray(d, float) / self.local_length_m, 1.0)
        return out

    def _local(self, d: NDArray[np.floating]) -> NDArray[np.float64]:
        """The local term ``σ_loc² (1 − r)⁴ (4r + 1)``, ``r = min(d/ℓ, 1)``."""
        q = self._one_minus_r(d)
        out: NDArray[np.float64] = self.local_variance * q**4 * (5.0 - 4.0 * q)
        return out

    def _local_grad_factor(self, d: NDArray[np.floating]) -> NDArray[np.float64]:
        """``(1/d) dk_loc/dd = −20 σ_loc² (1 − r)³ / ℓ²``."""
        q = self._one_minus_r(d)
        out: NDArray[np.float64] = (
            -_WENDLAND_GRAD * self.local_variance / self.local_length_m**2
        ) * q**3
        return out

    def _grad_factor(self, d: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(1/d) dk/dd = (d − R)/2`` (+ the local term's), so ``∂k/∂x = factor · (x − x')``."""
        out: NDArray[np.float64] = (d - self.R) / 2.0
        if self.local_variance > 0.0:
            out += self._local_grad_factor(d)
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
        if self.local_variance > 0.0:  # Σ_j w_j g_ij (a_i − b_j), g the local factor
            g = self._local_grad_factor(d)
            out += A * (g @ weights)[:, None] - g @ (weights[:, None] * B)
        return out


def kernel_for(R: float, config: GPISConfig) -> ThinPlateKernel:
    """The kernel :attr:`GPISConfig.kernel` names, with range ``R``, m."""
    if config.kernel == "thin_plate_local":
        return ThinPlateKernel(R, config.local_sigma_m**2, config.local_length_m)
    return ThinPlateKernel(R)


def _points(value: ArrayLike, name: str) -> NDArray[np.float64]:
    arr = as_array(value, (None, 3), name)
    if arr.shape[0] == 0:
        raise ShapeError(f"{name} must hold at least one point, got shape {arr.shape}")
    return arr
