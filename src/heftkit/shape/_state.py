"""Fitted state of a GPIS: the arrays behind it and its scikit-learn style ``*_`` attributes.

:class:`~heftkit.shape.gpis.GPIS` holds the algorithms; this base class holds what ``fit``
stores and the read-only views of it, each raising NotFittedError before ``fit``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from heftkit.errors import NotFittedError
from heftkit.shape._factor import IncrementalCholesky
from heftkit.shape._geometry import Domain
from heftkit.shape._rows import KIND_FREE
from heftkit.shape._watch import QueryCache
from heftkit.shape.kernels import ThinPlateKernel

__all__ = ["FittedState"]


class FittedState:
    """Training rows, factor, caches and the fitted attributes of a GPIS."""

    _fitted: bool = False
    _domain: Domain
    _kernel: ThinPlateKernel
    _factor: IncrementalCholesky
    _k0: float
    _jitter: float
    _prior_c: NDArray[np.float64]
    _prior_r: float
    _n: int
    _X: NDArray[np.float64]
    _y: NDArray[np.float64]
    _noise: NDArray[np.float64]
    _kind: NDArray[np.int8]
    _group: NDArray[np.intp]
    _z: NDArray[np.float64]
    _alpha: NDArray[np.float64] | None
    _contacts: list[tuple[NDArray[np.float64], NDArray[np.float64]]]
    _free: QueryCache
    _watch: QueryCache | None

    def _require_fit(self) -> None:
        if not self._fitted:
            raise NotFittedError("GPIS is not fitted: call fit(contacts_m, normals) first")

    @property
    def R_(self) -> float:
        self._require_fit()
        return self._kernel.R

    @property
    def center_m_(self) -> NDArray[np.float64]:
        self._require_fit()
        return self._domain.center.copy()

    @property
    def domain_radius_m_(self) -> float:
        self._require_fit()
        return self._domain.radius

    @property
    def bounds_m_(self) -> NDArray[np.float64]:
        self._require_fit()
        return self._domain.bounds.copy()

    @property
    def n_train_(self) -> int:
        self._require_fit()
        return self._n

    @property
    def n_contacts_(self) -> int:
        self._require_fit()
        return len(self._contacts)

    @property
    def n_free_sites_(self) -> int:
        self._require_fit()
        return int(np.count_nonzero(self._kind[: self._n] == KIND_FREE))

    @property
    def n_free_pending_(self) -> int:
        self._require_fit()
        return self._free.n_query

    @property
    def contacts_m_(self) -> NDArray[np.float64]:
        self._require_fit()
        return np.array([c for c, _ in self._contacts]).reshape(-1, 3) + self._domain.center

    @property
    def normals_(self) -> NDArray[np.float64]:
        self._require_fit()
        return np.array([nrm for _, nrm in self._contacts]).reshape(-1, 3)

    @property
    def prior_center_m_(self) -> NDArray[np.float64]:
        self._require_fit()
        return self._prior_c + self._domain.center

    @property
    def prior_radius_m_(self) -> float:
        self._require_fit()
        return self._prior_r

    @property
    def training_points_m_(self) -> NDArray[np.float64]:
        """Training inputs (n_train_, 3) in the input frame, m (boundary points first)."""
        self._require_fit()
        return self._X[: self._n] + self._domain.center

    @property
    def training_values_(self) -> NDArray[np.float64]:
        """Training targets (n_train_,), m (free-space sites hold their EP pseudo-value)."""
        self._require_fit()
        return self._y[: self._n].copy()

    @property
    def log_marginal_likelihood_(self) -> float:
        """Log evidence ``−½ rᵀK⁻¹r − Σ log L_ii − (n/2) log 2π`` of the training rows (r =
        targets minus prior mean), from the kept factor in O(n): compare kernel ranges
        (``GPISConfig.R_m`` / ``R_factor``) on a known shape, as the paper does on a cube."""
        self._require_fit()
        n = self._n
        diag = np.diag(self._factor.L)
        return float(
            -0.5 * self._z @ self._z - np.sum(np.log(diag)) - 0.5 * n * np.log(2.0 * np.pi)
        )

    @property
    def training_noise_(self) -> NDArray[np.float64]:
        """Noise variance of each training row plus the jitter (n_train_,), m²."""
        self._require_fit()
        out: NDArray[np.float64] = self._noise[: self._n] + self._jitter
        return out
