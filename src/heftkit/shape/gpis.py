"""Gaussian-process implicit surface (GPIS) of a touched object (paper Sec. IV).

φ(x) > 0 outside, < 0 inside, = 0 on the surface. Training data (paper Sec. IV):

* exterior boundary points S on a sphere around the data, φ(S) = σ;
* each contact x with outward normal n: φ(x) = 0 and φ(x ± ε n) = ±ε;
* point-cloud surface points (voxel-subsampled): φ = 0;
* free space (points known to be outside): the inequality φ > δ, entered as expectation-
  propagation sites only where the current posterior disagrees (see :mod:`._prior`).

The GP has the thin-plate covariance (:class:`~heftkit.shape.kernels.ThinPlateKernel`) on top
of a prior mean (a sphere's signed distance by default). With ``K = L Lᵀ`` the kernel matrix
of the n training inputs plus noise, ``z = L⁻¹ (y − m(X))`` and ``V = L⁻¹ K(X, Q)``:

    μ(Q) = m(Q) + Vᵀ z,         σ²(Q) = k(0) − colsum(V ∘ V)         (paper Eqs. 1-2)

Both extend by appending rows to L, z and V, which is what :meth:`GPIS.add_contacts` and the
watched query set (:meth:`GPIS.watch`) do in O(n² k) and O(n q k).

Domain rule: every training and query point must lie in the ball of radius ρ
(:attr:`GPIS.domain_radius_m_`) about :attr:`GPIS.center_m_`, and the kernel range is
R = 2ρ · R_factor (default 4/3); then no two points are farther apart than R / R_factor and
the kernel is a valid covariance (the paper's rule d <= R is necessary but, in 3-D, not
sufficient -- see :class:`~heftkit.shape.config.GPISConfig.R_factor`). Queries outside the
ball raise :class:`~heftkit.errors.KernelRangeError`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit._validation import as_array
from heftkit.errors import (
    InsufficientDataError,
    InvalidValueError,
    KernelRangeError,
    NotFittedError,
)
from heftkit.shape._factor import IncrementalCholesky
from heftkit.shape._free import absorb_free
from heftkit.shape._geometry import make_domain, voxel_subsample
from heftkit.shape._prior import fibonacci_sphere, fit_sphere, sphere_mean
from heftkit.shape._query import ChunkPlan, mean_grad, mean_var
from heftkit.shape._rows import (
    KIND_BOUNDARY,
    KIND_CLOUD,
    KIND_FREE,
    block_rows,
    contact_rows,
    optional_points,
)
from heftkit.shape._state import FittedState
from heftkit.shape._watch import QueryCache
from heftkit.shape.config import GPISConfig
from heftkit.shape.kernels import ThinPlateKernel

__all__ = ["GPIS", "GPISPrediction"]


@dataclass(frozen=True)
class GPISPrediction:
    """Posterior of φ at q query points."""

    mean: NDArray[np.float64]
    """Posterior mean μ (q,), m (> 0 outside)."""
    var: NDArray[np.float64] | None = None
    """Posterior variance σ² of the latent φ (q,), m² (noise-free, >= 0); None if not asked."""
    grad: NDArray[np.float64] | None = None
    """Gradient of μ (q, 3), dimensionless (the outward normal direction); None if not asked."""


class GPIS(FittedState):
    """Gaussian-process implicit surface with contacts, normals, free space and updates.

    Parameters
    ----------
    config : GPISConfig, optional
        Settings; defaults to ``GPISConfig()``.

    Attributes
    ----------
    R_ : float
        Kernel range, m.
    center_m_ : ndarray, shape (3,)
        Centre of the valid domain, m (input frame).
    domain_radius_m_ : float
        Radius of the valid domain ball, m (= R_ / (2 R_factor)).
    bounds_m_ : ndarray, shape (2, 3)
        Padded data box ``[min, max]``, m: a meshing domain that lies inside the ball.
    n_train_ : int
        Training rows in the factor (boundary, contacts ×3, cloud, free-space sites).
    n_contacts_ : int
        Contacts in the model.
    n_free_sites_ : int
        Free points that entered as inequality sites.
    n_free_pending_ : int
        Free points held but currently satisfied by the posterior (no row).
    contacts_m_, normals_ : ndarray, shape (n_contacts_, 3)
        The contacts and their outward unit normals, input frame.
    prior_center_m_ : ndarray, shape (3,)
        Centre of the prior-mean sphere, m (input frame).
    prior_radius_m_ : float
        Radius of the prior-mean sphere, m (0 for ``prior_mean="zero"``).
    """

    def __init__(self, config: GPISConfig | None = None) -> None:
        self.config = GPISConfig() if config is None else config
        self._fitted = False

    # ================================================================ fitting
    def fit(
        self,
        contacts_m: ArrayLike,
        normals: ArrayLike,
        free_m: ArrayLike | None = None,
        cloud_m: ArrayLike | None = None,
    ) -> GPIS:
        """Fit the GPIS from scratch.

        Parameters
        ----------
        contacts_m : array_like, shape (n, 3)
            Contact points on the surface, m.
        normals : array_like, shape (n, 3)
            Outward unit surface normals at the contacts.
        free_m : array_like, shape (k, 3), optional
            Points known to lie outside the object (probing motions without contact), m.
        cloud_m : array_like, shape (p, 3), optional
            Surface points from a depth sensor, m; voxel-subsampled to bound n.

        Returns
        -------
        GPIS
            ``self``.

        Raises
        ------
        InsufficientDataError
            Fewer than ``config.min_contacts`` contacts.
        ShapeError, InvalidValueError
            Wrong shapes, NaN, non-unit normals.
        KernelRangeError
            With a fixed ``config.R_m`` too small for the data.
        """
        cfg = self.config
        contacts, nrm = self._check_contacts(contacts_m, normals)
        if contacts.shape[0] < cfg.min_contacts:
            raise InsufficientDataError(
                f"GPIS needs at least {cfg.min_contacts} contacts, got {contacts.shape[0]}"
            )
        free = optional_points(free_m, "free_m")
        cloud = optional_points(cloud_m, "cloud_m")
        if cloud.shape[0]:
            cloud = voxel_subsample(cloud, cfg.cloud_voxel_m, cfg.cloud_max_points)
        self._domain = make_domain(np.vstack([contacts, cloud]), cfg)
        self._kernel = ThinPlateKernel(self._domain.R)
        c = self._domain.center
        contacts_c, cloud_c = contacts - c, cloud - c
        self._k0 = self._kernel.variance
        self._jitter = cfg.jitter * self._k0

        if cfg.prior_mean == "sphere":
            self._prior_c, self._prior_r = fit_sphere(contacts_c, nrm, self._domain.s_radius)
        else:
            self._prior_c, self._prior_r = np.zeros(3), 0.0

        S = fibonacci_sphere(cfg.n_boundary, self._domain.s_radius)
        if cfg.boundary_value is None:
            s_val = self._prior_at(S) if cfg.prior_mean == "sphere" else None
            y_s = s_val if s_val is not None else np.full(len(S), self._domain.s_radius)
        else:
            y_s = np.full(len(S), float(cfg.boundary_value))
        rows = [block_rows(S, y_s, cfg.noise_boundary, KIND_BOUNDARY)]
        self._contacts: list[tuple[NDArray[np.float64], NDArray[np.float64]]] = []
        rows.append(contact_rows(contacts_c, nrm, 0, cfg))
        self._contacts.extend(zip(contacts_c, nrm, strict=True))
        if cloud_c.shape[0]:
            rows.append(block_rows(cloud_c, np.zeros(len(cloud_c)), cfg.noise_cloud, KIND_CLOUD))
        X, y, noise, kind, group = (np.concatenate([r[i] for r in rows]) for i in range(5))

        self._n = 0
        self._X = np.empty((0, 3))
        self._y = np.empty(0)
        self._noise = np.empty(0)
        self._kind = np.empty(0, dtype=np.int8)
        self._group = np.empty(0, dtype=np.intp)
        self._store_rows(X, y, noise, kind, group)
        K = self._kernel(X, check=True)
        K[np.diag_indices_from(K)] += noise + self._jitter
        self._factor = IncrementalCholesky(cfg.pivot_tolerance, self._k0)
        self._factor.reset(K, noise + self._jitter)
        self._z = self._factor.solve(y - self._prior_at(X))
        self._alpha: NDArray[np.float64] | None = None
        self._watch: QueryCache | None = None
        self._free = QueryCache.empty()
        self._fitted = True
        if free.shape[0]:
            self._add_free_points(free)
        return self

    def add_contacts(self, points_m: ArrayLike, normals: ArrayLike) -> GPIS:
        """Add contacts by extending the Cholesky factor (O(n² k), no refactorisation).

        Parameters
        ----------
        points_m : array_like, shape (k, 3)
            New contact points, m.
        normals : array_like, shape (k, 3)
            Their outward unit normals.

        Raises
        ------
        KernelRangeError
            A contact outside the domain ball (refit with all contacts instead).
        NumericalError
            The factor lost positive definiteness.
        """
        self._require_fit()
        pts, nrm = self._check_contacts(points_m, normals)
        if pts.shape[0] == 0:
            return self
        self._check_domain(pts, "new contact")
        pts_c = pts - self._domain.center
        rows = contact_rows(pts_c, nrm, len(self._contacts), self.config)
        self._contacts.extend(zip(pts_c, nrm, strict=True))
        self._append_rows(*rows)
        self._absorb_free()
        return self

    def add_free(self, points_m: ArrayLike) -> GPIS:
        """Add points known to lie outside the object (negative information).

        Points outside the boundary sphere S carry no information and are dropped; the
        others are held and enter as inequality sites whenever the posterior puts more than
        ``config.free_inclusion_prob`` probability on φ <= δ there (now or after later
        updates).
        """
        self._require_fit()
        pts = as_array(points_m, (None, 3), "free_m")
        self._add_free_points(pts)
        return self

    def remove_contact(self, index: int) -> GPIS:
        """Remove contact ``index`` (e.g. a suspect touch) and its normal points.

        The factor rows before the contact stay; the trailing block is refactored (O(m³) for
        m trailing rows). Cached query sets are rebuilt (O(n² q)).
        """
        self._require_fit()
        n_c = len(self._contacts)
        if not (0 <= index < n_c):
            raise InvalidValueError(f"contact index must lie in [0, {n_c}), got {index}")
        if n_c - 1 < self.config.min_contacts:
            raise InsufficientDataError(
                f"removing contact {index} would leave {n_c - 1} contacts, fewer than "
                f"{self.config.min_contacts}"
            )
        rows = np.flatnonzero(self._group[: self._n] == index)
        self._factor.delete(rows)
        keep = np.setdiff1d(np.arange(self._n), rows)
        X, y, noise = self._X[keep], self._y[keep], self._noise[keep]
        kind, group = self._kind[keep], self._group[keep]
        group[group > index] -= 1
        self._n = 0
        self._store_rows(X, y, noise, kind, group)
        del self._contacts[index]
        self._rebuild_solves()
        return self

    def downweight_contact(self, index: int, noise_scale: float) -> GPIS:
        """Multiply the noise variance of contact ``index``'s rows by ``noise_scale``.

        A suspect touch (slip, a bumped fixture) can be softened rather than dropped; a large
        scale (1e6) is close to :meth:`remove_contact`. Refactors the model (one O(n³)
        Cholesky, ~5 ms at n = 500).
        """
        self._require_fit()
        n_c = len(self._contacts)
        if not (0 <= index < n_c):
            raise InvalidValueError(f"contact index must lie in [0, {n_c}), got {index}")
        if not (np.isfinite(noise_scale) and noise_scale > 0):
            raise InvalidValueError(f"noise_scale must be finite and > 0, got {noise_scale!r}")
        rows = self._group[: self._n] == index
        self._noise[: self._n][rows] *= noise_scale
        return self.refactor()

    def refactor(self) -> GPIS:
        """Refactor the current training rows from scratch (one O(n³) LAPACK Cholesky).

        The model is unchanged in exact arithmetic; use it to compare against the incremental
        factor or to shed rounding error accumulated over many updates.
        """
        self._require_fit()
        X = self._X[: self._n]
        noise = self._noise[: self._n]
        K = self._kernel(X, check=False)
        K[np.diag_indices_from(K)] += noise + self._jitter
        self._factor.reset(K, noise + self._jitter)
        self._rebuild_solves()
        return self

    def _rebuild_solves(self) -> None:
        X = self._X[: self._n]
        self._z = self._factor.solve(self._y[: self._n] - self._prior_at(X))
        self._alpha = None
        self._free = self._cache_at(self._free.Q)
        if self._watch is not None:
            self._watch = self._cache_at(self._watch.Q)

    def _cache_at(self, Q_c: NDArray[np.float64]) -> QueryCache:
        """A fresh ``L⁻¹K(X, Q)`` cache at centred points ``Q_c`` (q, 3) for the current fit."""
        return QueryCache.build(
            Q_c,
            self._factor,
            self._kernel,
            self._X[: self._n],
            self._z,
            self._prior_at,
            self._chunk_plan(),
        )

    # ================================================================ queries
    def in_domain(self, query_m: ArrayLike) -> NDArray[np.bool_]:
        """Boolean mask (q,): which query points lie in the valid domain ball."""
        self._require_fit()
        q = as_array(query_m, (None, 3), "query_m")
        d = np.linalg.norm(q - self._domain.center, axis=1)
        mask: NDArray[np.bool_] = d <= self._domain.radius * (1.0 + 1e-12)
        return mask

    def predict(
        self, query_m: ArrayLike, *, return_var: bool = True, return_grad: bool = False
    ) -> GPISPrediction:
        """Posterior mean (and variance, gradient of the mean) of φ at query points.

        Parameters
        ----------
        query_m : array_like, shape (q, 3)
            Query points, m; must lie in the domain ball (see :meth:`in_domain`).
        return_var, return_grad : bool
            Also return the latent variance (q,) / the mean's gradient (q, 3).

        Raises
        ------
        KernelRangeError
            A query point outside the domain ball.
        """
        self._require_fit()
        q = as_array(query_m, (None, 3), "query_m")
        self._check_domain(q, "query point")
        qc = np.ascontiguousarray(q - self._domain.center)
        alpha = self._get_alpha()
        Xt = np.ascontiguousarray(self._X[: self._n].T)
        R = self._kernel.R
        m_val, m_grad = self._prior_at_grad(qc, return_grad)
        grad = None
        if return_grad:
            k_mean, grad = mean_grad(qc, Xt, R, alpha, True)
            if grad is not None and m_grad is not None:
                grad += m_grad
        var = None
        if return_var:
            k_mean, var = self._mean_var(qc, Xt, alpha)
        elif not return_grad:
            k_mean = mean_grad(qc, Xt, R, alpha, False)[0]
        return GPISPrediction(mean=m_val + k_mean, var=var, grad=grad)

    def _mean_var(
        self, qc: NDArray[np.float64], Xt: NDArray[np.float64], alpha: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Kernel part of the mean and the variance, chunked on all usable cores: per chunk
        one fused kernel fill, a GEMV for the mean and one single-thread BLAS ``trmm`` with
        the kept ``L⁻¹`` (see :mod:`._query`)."""
        f32 = self.config.float32_variance
        Li = np.asfortranarray(self._factor.inverse(), dtype=np.float32 if f32 else np.float64)
        return mean_var(qc, Xt, self._kernel.R, Li, alpha, self._k0, self._chunk_plan(), f32)

    def _chunk_plan(self) -> ChunkPlan:
        return ChunkPlan(self.config.chunk_bytes, self.config.min_chunk_rows)

    def watch(self, query_m: ArrayLike) -> GPIS:
        """Cache ``L⁻¹ K(X, Q)`` for a fixed query set (particles, a meshing grid).

        Afterwards every update (:meth:`add_contacts`, :meth:`add_free`) refreshes the mean
        and variance at the watched points in one O(n q k) pass;
        :meth:`watched_prediction` reads them. Memory: 8 n q bytes.
        """
        self._require_fit()
        q = as_array(query_m, (None, 3), "query_m")
        self._check_domain(q, "watched point")
        self._watch = self._cache_at(q - self._domain.center)
        return self

    def watched_prediction(self) -> GPISPrediction:
        """Mean and variance at the watched points (see :meth:`watch`), kept up to date."""
        self._require_fit()
        if self._watch is None:
            raise NotFittedError("no watched query set: call watch(query_m) first")
        return GPISPrediction(mean=self._watch.mean.copy(), var=self._watch.variance())

    # ================================================================ internals
    def _check_contacts(
        self, contacts_m: ArrayLike, normals: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        pts = as_array(contacts_m, (None, 3), "contacts_m")
        nrm = as_array(normals, (pts.shape[0], 3), "normals")
        norms = np.linalg.norm(nrm, axis=1)
        bad = np.abs(norms - 1.0) > self.config.normal_tolerance
        if np.any(bad):
            i = int(np.argmax(bad))
            raise InvalidValueError(
                f"normals must be unit vectors (tolerance {self.config.normal_tolerance}); "
                f"normal {i} has length {norms[i]:.6g}"
            )
        return pts, nrm / norms[:, None]

    def _check_domain(self, pts: NDArray[np.float64], what: str) -> None:
        if pts.shape[0] == 0:
            return
        d = np.linalg.norm(pts - self._domain.center, axis=1)
        i = int(np.argmax(d))
        if d[i] > self._domain.radius * (1.0 + 1e-12):
            raise KernelRangeError(
                f"{what} {i} at {pts[i].tolist()} lies {d[i]:.6g} m from the GPIS centre "
                f"{self._domain.center.tolist()}, outside the valid domain radius "
                f"{self._domain.radius:.6g} m (kernel range R = {self._kernel.R:.6g} m)"
            )

    def _prior_at(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        return self._prior_at_grad(x, False)[0]

    def _prior_at_grad(
        self, x: NDArray[np.float64], grad: bool
    ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
        if self.config.prior_mean == "zero":
            return np.zeros(x.shape[0]), (np.zeros((x.shape[0], 3)) if grad else None)
        return sphere_mean(x, self._prior_c, self._prior_r, grad=grad)

    def _store_rows(
        self,
        X: NDArray[np.float64],
        y: NDArray[np.float64],
        noise: NDArray[np.float64],
        kind: NDArray[np.int8],
        group: NDArray[np.intp],
    ) -> None:
        n, k = self._n, X.shape[0]
        if n + k > self._X.shape[0]:
            cap = max(2 * self._X.shape[0], n + k, 64)
            for name in ("_X", "_y", "_noise", "_kind", "_group"):
                old = getattr(self, name)
                new = np.zeros((cap, *old.shape[1:]), dtype=old.dtype)
                new[:n] = old[:n]
                setattr(self, name, new)
        self._X[n : n + k] = X
        self._y[n : n + k] = y
        self._noise[n : n + k] = noise
        self._kind[n : n + k] = kind
        self._group[n : n + k] = group
        self._n = n + k

    def _append_rows(
        self,
        X_new: NDArray[np.float64],
        y_new: NDArray[np.float64],
        noise_new: NDArray[np.float64],
        kind: NDArray[np.int8],
        group: NDArray[np.intp],
    ) -> None:
        """Append training rows: factor, z and every cached query set in O(n² k + n q k).

        Compiled loops only (no BLAS call, so no BLAS thread pool wakes; a busy second core
        made the BLAS version of this update take 10-30 ms instead of 6 ms on this VM).
        """
        from heftkit.shape._fused import tp_new_rows

        diag = noise_new + self._jitter
        X_new = np.ascontiguousarray(X_new)
        K12, K22 = tp_new_rows(self._X[: self._n], X_new, self._kernel.R, diag)
        L21, L22 = self._factor.append(K12, K22, diag)
        z_new = self._factor.new_rows_solve(self._z, y_new - self._prior_at(X_new))
        self._store_rows(X_new, y_new, noise_new, kind, group)
        self._z = np.concatenate([self._z, z_new])
        self._alpha = None
        for cache in (self._free, self._watch):
            if cache is not None and cache.n_query:
                cache.extend(self._kernel, X_new, L21, L22, z_new)

    def _get_alpha(self) -> NDArray[np.float64]:
        if self._alpha is None:
            self._alpha = self._factor.solve_T(self._z)
        return self._alpha

    # -- free space ---------------------------------------------------------------------
    def _add_free_points(self, pts: NDArray[np.float64]) -> None:
        pts_c = pts - self._domain.center
        inside = np.linalg.norm(pts_c, axis=1) < self._domain.s_radius
        pts_c = pts_c[inside]
        if pts_c.shape[0] == 0:
            return
        self._free = self._free.concat(self._cache_at(pts_c))
        self._absorb_free()

    def _absorb_free(self) -> None:
        """Turn free points the posterior gets wrong into EP sites (see :mod:`._free`)."""

        def append_site(
            point: NDArray[np.float64], value: NDArray[np.float64], noise: NDArray[np.float64]
        ) -> None:
            kind = np.array([KIND_FREE], dtype=np.int8)
            self._append_rows(point, value, noise, kind, np.array([-1], dtype=np.intp))

        absorb_free(self._free, self.config, self.n_free_sites_, append_site)
