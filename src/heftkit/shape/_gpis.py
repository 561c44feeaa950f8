"""Gaussian-process implicit surface (GPIS) of a touched object (paper Sec. IV).

φ(x) > 0 outside, < 0 inside, = 0 on the surface. Training data (paper Sec. IV):

* exterior boundary points S on a sphere around the data, φ(S) = σ;
* each contact x with outward normal n: φ(x) = 0 and φ(x ± ε n) = ±ε;
* point-cloud surface points (voxel-subsampled): φ = 0;
* free space (points known to be outside): the inequality φ > δ, entered as expectation-
  propagation sites only where the current posterior disagrees (see :mod:`._prior`).

The GP has the thin-plate covariance (:class:`~heftkit.shape.ThinPlateKernel`) on top of a
prior mean (zero by default, or a sphere's signed distance). With ``K = L Lᵀ`` the kernel
matrix of the n training inputs plus noise, ``z = L⁻¹ (y − m(X))`` and ``V = L⁻¹ K(X, Q)``:

    μ(Q) = m(Q) + Vᵀ z,         σ²(Q) = k(0) − colsum(V ∘ V)         (paper Eqs. 1-2)

Both extend by appending rows to L, z and V, which is what :meth:`GPIS.add_contacts` and the
watched query set (:meth:`GPIS.watch`) do in O(n² k) and O(n q k).

This module is the facade: input checks, frames and the fitted attributes. The model itself
is :mod:`heftkit.shape._model` (numpy; :class:`~heftkit.shape._model.posterior.Posterior`
holds the fitted state) and its hot paths are :mod:`heftkit.shape._engine`.

Domain rule: every training and query point must lie in the ball of radius ρ
(:attr:`GPIS.domain_radius_m_`) about :attr:`GPIS.center_m_`, and the kernel range is
R = 2ρ · R_factor (default and least 1.4); then no two points are farther apart than
R / 1.4 = 0.714 R and the kernel is a valid covariance (in 3-D it is positive semi-definite on
point sets of diameter <= 3R/4 only; the paper's rule d <= R is necessary, not sufficient --
see :attr:`~heftkit.shape.GPISConfig.R_factor`). Queries outside the ball raise
:class:`~heftkit.errors.KernelRangeError`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit._validation import as_array, as_unit_vectors
from heftkit.errors import (
    CapacityError,
    InsufficientDataError,
    InvalidValueError,
    NotFittedError,
    ShapeError,
)
from heftkit.shape._config import GPISConfig
from heftkit.shape._model.build import build_posterior, mirrored_posterior, scored_candidates
from heftkit.shape._model.calibration import (
    evidence_variance_scale,
    loo_quantile_variance_scale,
    loo_variance_scale,
)
from heftkit.shape._model.checks import check_extent, check_normals
from heftkit.shape._model.domain import evenly_spaced, thin_contacts
from heftkit.shape._model.free_rays import place_on_rays, ray_round
from heftkit.shape._model.posterior import Posterior
from heftkit.shape._model.symmetry import MirrorPlane, choose_planes, mirror_copies
from heftkit.shape._model.symmetry_greedy import greedy_planes
from heftkit.shape._model.training import RowKind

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


class GPIS:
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
        Training rows in the factor (boundary, contacts ×3 or ×6, cloud, free-space sites).
    n_contacts_ : int
        Contacts in the model (at most ``config.max_contacts``: a fit thins larger sets).
    epsilon_m_ : float
        The normal offset ε used, m (shrunk on objects below 0.2 m, see
        :attr:`GPISConfig.length_fraction`).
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
    training_points_m_, training_values_, training_noise_ : ndarray
        The training rows: inputs (n_train_, 3) in the input frame, targets (n_train_,) and
        noise variances plus jitter (n_train_,).
    log_marginal_likelihood_ : float
        Log evidence of the training rows.
    """

    def __init__(self, config: GPISConfig | None = None) -> None:
        self.config = GPISConfig() if config is None else config
        self._posterior: Posterior | None = None
        self._planes: list[MirrorPlane] = []
        self._candidates: list[MirrorPlane] = []
        self._real_scale = 0.0
        """With mirror planes, the evidence scale of the real rows alone; 0 otherwise."""
        self._source: list[int] = []
        """The real contact each model contact is (a mirror copy of)."""
        self._is_real: list[bool] = []
        self._n_real = 0
        """Real contacts (``n_contacts_``)."""
        """Whether each model contact is a real one (not a mirror copy)."""

    # ================================================================ fitting
    def fit(
        self,
        contacts_m: ArrayLike,
        normals: ArrayLike,
        free_m: ArrayLike | None = None,
        cloud_m: ArrayLike | None = None,
        free_rays_m: ArrayLike | None = None,
    ) -> GPIS:
        """Fit the GPIS from scratch.

        Parameters
        ----------
        contacts_m : array_like, shape (n, 3)
            Contact points on the surface, m; more than ``config.max_contacts`` are thinned
            to that many (one per voxel, see :attr:`GPISConfig.max_contacts`).
        normals : array_like, shape (n, 3)
            Outward unit surface normals at the contacts (renormalised to unit length).
        free_m : array_like, shape (k, 3), optional
            Points known to lie outside the object (probing motions without contact), m.
        cloud_m : array_like, shape (p, 3), optional
            Surface points from a depth sensor, m; voxel-subsampled to bound n.
        free_rays_m : array_like, shape (r, 2, 3), optional
            Free segments (start, end), m: stretches of probing motions known to have met
            nothing (a miss's path, a hit's approach short of the contact). Each of
            ``config.free_ray_rounds`` rounds adds, per segment, the free point where the
            posterior most puts the segment inside (:meth:`add_free_rays`), before mirror
            planes are looked for.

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
        PlausibilityError
            Contacts spanning more than ``config.max_extent_m`` (the robot's reach) or less
            than ``config.min_extent_m``, or normals that mostly point into the object
            (``config.max_inward_fraction``); the message names the rows.
        CapacityError
            A factor beyond ``config.max_factor_bytes``.
        KernelRangeError
            With a fixed ``config.R_m`` too small for the data.
        """
        contacts, nrm = self._check_contacts(contacts_m, normals)
        if contacts.shape[0] < self.config.min_contacts:
            raise InsufficientDataError(
                f"GPIS needs at least {self.config.min_contacts} contacts, got {contacts.shape[0]}"
            )
        free = _optional_points(free_m, "free_m")
        cloud = _optional_points(cloud_m, "cloud_m")
        rays = _optional_rays(free_rays_m)
        rays = rays[evenly_spaced(rays.shape[0], self.config.free_max_rays)]
        extent = check_extent(contacts, self.config)
        if cloud.shape[0]:
            check_extent(np.vstack([contacts, cloud]), self.config, "contact and cloud point")
        check_normals(contacts, nrm, self.config)
        cfg = self.config.for_extent(extent)  # ε, offsets, padding scaled to small objects
        self._planes, self._candidates = [], []
        keep = thin_contacts(contacts, cfg.max_contacts)
        contacts, nrm = contacts[keep], nrm[keep]
        post = build_posterior(contacts, nrm, free, cloud, cfg)
        if rays.shape[0]:
            placed = place_on_rays(post, rays)
            free = np.vstack([free, placed])
        self._real_scale = 0.0
        if cfg.symmetry == "detect":
            cands = scored_candidates(post, contacts, nrm)  # centred frame
            back = -post.domain.center
            self._planes = [p.shifted(back) for p in choose_planes(cands, post.config)]
            self._candidates = [p.shifted(back) for p in cands]
            if self._planes and cfg.symmetry_acceptance == "greedy":
                self._planes = greedy_planes(self._planes[0], contacts, nrm, free, cloud, cfg)
            self._real_scale = self._object_scale(post) if self._planes else 0.0
        if self._planes:
            contacts, nrm, post = mirrored_posterior(contacts, nrm, free, cloud, self._planes, cfg)
        self._posterior = post
        m = len(post.contacts) >> len(self._planes)
        self._source = list(range(m)) * (2 ** len(self._planes))
        self._is_real = [i < m for i in range(len(post.contacts))]
        self._n_real = m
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
        CapacityError
            More than ``config.max_contacts`` contacts in all (refit: the fit thins them).
        NumericalError
            The factor lost positive definiteness.
        """
        post = self._fitted()
        if not self._planes and self._fast_add(post, points_m, normals):
            return self
        pts, nrm = self._check_contacts(points_m, normals)
        if pts.shape[0] == 0:
            return self
        k, n_real = pts.shape[0], self.n_contacts_
        if self._planes:
            pts, nrm_all = mirror_copies(pts, self._planes, nrm)
            assert nrm_all is not None
            nrm = nrm_all
        post.domain.check(pts, "new contact")
        n_c, limit = len(post.contacts), post.config.max_contacts
        if n_c + pts.shape[0] > limit:
            raise CapacityError(
                f"adding {pts.shape[0]} contact(s) to {n_c} would exceed "
                f"GPISConfig.max_contacts = {limit}; refit with all contacts instead (fit() "
                f"thins a larger set to {limit})"
            )
        scale = None
        if self._planes:
            scale = np.full(pts.shape[0], post.config.symmetry_noise_scale)
            scale[:k] = 1.0
        post.add_contacts(pts - post.domain.center, nrm, scale)
        self._source += [n_real + i % k for i in range(pts.shape[0])]
        self._is_real += [i < k for i in range(pts.shape[0])]
        self._n_real += k
        return self

    def _fast_add(self, post: Posterior, points_m: ArrayLike, normals: ArrayLike) -> bool:
        """:meth:`add_contacts` without mirror planes for C-ordered float64 (k, 3) arrays,
        in one compiled call (:meth:`Posterior.try_add_contacts`); False, having changed
        nothing, where the general path must run (other input types or layouts, which would
        each compile a variant of the call; a full buffer; anything to refuse: the general
        path then raises the usual error)."""
        if not (
            type(points_m) is np.ndarray
            and type(normals) is np.ndarray
            and points_m.dtype == np.float64
            and normals.dtype == np.float64
            and points_m.ndim == 2
            and points_m.shape[1] == 3
            and normals.shape == points_m.shape
            and points_m.flags.c_contiguous
            and normals.flags.c_contiguous
        ):
            return False
        k = points_m.shape[0]
        if k == 0 or len(post.contacts) + k > post.config.max_contacts:
            return False
        if not post.try_add_contacts(points_m, normals, self.config.normal_tolerance):
            return False
        n_real = self._n_real
        self._source.extend(range(n_real, n_real + k))
        self._is_real.extend([True] * k)
        self._n_real = n_real + k
        return True

    def add_free(self, points_m: ArrayLike) -> GPIS:
        """Add points known to lie outside the object (negative information).

        Points outside the boundary sphere S carry no information and are dropped; the
        others are held and enter as inequality sites whenever the posterior puts more than
        ``config.free_inclusion_prob`` probability on φ <= δ there (now or after later
        updates).
        """
        post = self._fitted()
        pts = as_array(points_m, (None, 3), "free_m")
        if self._planes:
            pts = mirror_copies(pts, self._planes, None)[0]
        post.add_free(pts - post.domain.center)
        return self

    def add_free_rays(self, rays_m: ArrayLike) -> GPIS:
        """Add free segments: stretches of probing motions that met nothing.

        Each of ``config.free_ray_rounds`` rounds samples every segment at
        ``config.free_ray_samples`` points and adds, per segment, the one the current posterior
        most puts inside (if ``P(φ <= δ) > config.free_inclusion_prob``) as a free point
        (:meth:`add_free`; with mirror planes, with its copies), so sites land where the mean
        crosses zero between members rather than where random points along the path fall.

        Parameters
        ----------
        rays_m : array_like, shape (r, 2, 3)
            Segments (start, end), m, input frame.
        """
        post = self._fitted()
        rays = _optional_rays(rays_m)
        rays = rays[evenly_spaced(rays.shape[0], self.config.free_max_rays)]
        for _ in range(self.config.free_ray_rounds):
            points = ray_round(post, rays - post.domain.center)
            if points.shape[0] == 0:
                break
            self.add_free(points + post.domain.center)
        return self

    def remove_contact(self, index: int) -> GPIS:
        """Remove contact ``index`` (e.g. a suspect touch) and its normal points.

        The factor rows before the contact stay; the trailing block is refactored (O(m³) for
        m trailing rows). Cached query sets are rebuilt (O(n² q)).
        """
        post = self._fitted()
        n_c = self._check_contact_index(index)
        if n_c - 1 < self.config.min_contacts:
            raise InsufficientDataError(
                f"removing contact {index} would leave {n_c - 1} contacts, fewer than "
                f"{self.config.min_contacts}"
            )
        for j in sorted(self._model_indices(index), reverse=True):
            post.remove_contact(j)
            del self._source[j], self._is_real[j]
        self._n_real -= 1
        self._source = [i - (i > index) for i in self._source]
        return self

    def downweight_contact(self, index: int, noise_scale: float) -> GPIS:
        """Multiply the noise variance of contact ``index``'s rows by ``noise_scale``.

        A suspect touch (slip, a bumped fixture) can be softened rather than dropped; a large
        scale (1e6) is close to :meth:`remove_contact`. Refactors the model (one O(n³)
        Cholesky).
        """
        post = self._fitted()
        self._check_contact_index(index)
        if not (np.isfinite(noise_scale) and noise_scale > 0):
            raise InvalidValueError(f"noise_scale must be finite and > 0, got {noise_scale!r}")
        rows = np.isin(post.training.contact, self._model_indices(index))
        post.training.noise[rows] *= noise_scale
        return self.refactor()

    def refactor(self) -> GPIS:
        """Refactor the current training rows from scratch (one O(n³) LAPACK Cholesky).

        The model is unchanged in exact arithmetic; use it to compare against the incremental
        factor or to shed rounding error accumulated over many updates.
        """
        self._fitted().refactor()
        return self

    # ================================================================ queries
    def in_domain(self, query_m: ArrayLike) -> NDArray[np.bool_]:
        """Boolean mask (q,): which query points lie in the valid domain ball."""
        post = self._fitted()
        return post.domain.contains(as_array(query_m, (None, 3), "query_m"))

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
        post = self._fitted()
        q = as_array(query_m, (None, 3), "query_m")
        post.domain.check(q, "query point")
        at = post.at(np.ascontiguousarray(q - post.domain.center), return_var, return_grad)
        var = at.var if at.var is None else at.var * self.variance_scale_
        return GPISPrediction(mean=at.mean, var=var, grad=at.grad)

    def watch(self, query_m: ArrayLike) -> GPIS:
        """Cache ``L⁻¹ K(X, Q)`` for a fixed query set (particles, a meshing grid).

        Afterwards every update (:meth:`add_contacts`, :meth:`add_free`) refreshes the mean
        and variance at the watched points in one O(n q k) pass;
        :meth:`watched_prediction` reads them. Memory: 8 n q bytes.
        """
        post = self._fitted()
        q = as_array(query_m, (None, 3), "query_m")
        post.domain.check(q, "watched point")
        post.watched = post.cache_at(q - post.domain.center)
        return self

    def watched_prediction(self) -> GPISPrediction:
        """Mean and variance at the watched points (see :meth:`watch`), kept up to date."""
        watched = self._fitted().watched
        if watched is None:
            raise NotFittedError("no watched query set: call watch(query_m) first")
        return GPISPrediction(
            mean=watched.mean.copy(), var=watched.variance() * self.variance_scale_
        )

    @property
    def variance_scale_(self) -> float:
        """Factor on every reported σ²: 1 with ``variance_scale="model"``, the evidence scale
        ĉ = rᵀK⁻¹r/n of the current training rows with ``"evidence"``, the leave-one-out
        scale mean(α_i²/[K⁻¹]_ii) with ``"loo"``, or its quantile form with
        ``variance_quantile`` (with mirror planes, at least the ĉ of the real rows alone at
        the fit)."""
        post = self._fitted()
        if self.config.variance_scale == "model":
            return 1.0
        # Mirror copies fit their own originals well and would shrink ĉ: never below the
        # scale of the real rows alone.
        return max(self._object_scale(post), self._real_scale)

    def _object_scale(self, post: Posterior) -> float:
        """ĉ of ``post``'s training rows by the configured rule ("evidence" or "loo")."""
        if self.config.variance_scale == "loo":
            args = (post.alpha, post.factor.inverse(), post.training.contact)
            if self.config.variance_quantile is not None:
                return loo_quantile_variance_scale(*args, self.config.variance_quantile)
            return loo_variance_scale(*args)
        return evidence_variance_scale(post.z)

    # ================================================================ fitted attributes
    @property
    def epsilon_m_(self) -> float:
        """Normal offset ε the fit used, m (``config.epsilon_m``, or less on a small object:
        :attr:`GPISConfig.length_fraction`)."""
        return self._fitted().config.epsilon_m

    @property
    def R_(self) -> float:
        return self._fitted().kernel.R

    @property
    def center_m_(self) -> NDArray[np.float64]:
        return self._fitted().domain.center.copy()

    @property
    def domain_radius_m_(self) -> float:
        return self._fitted().domain.radius

    @property
    def bounds_m_(self) -> NDArray[np.float64]:
        return self._fitted().domain.bounds.copy()

    @property
    def n_train_(self) -> int:
        return self._fitted().training.n

    @property
    def n_contacts_(self) -> int:
        self._fitted()
        return self._n_real

    @property
    def n_free_sites_(self) -> int:
        return self._fitted().training.count(RowKind.FREE)

    @property
    def n_free_pending_(self) -> int:
        return self._fitted().free.n_query

    @property
    def contacts_m_(self) -> NDArray[np.float64]:
        post = self._fitted()
        real = zip(post.contacts, self._is_real, strict=True)
        points = np.array([c.point for c, r in real if r]).reshape(-1, 3)
        return points + post.domain.center

    @property
    def normals_(self) -> NDArray[np.float64]:
        real = zip(self._fitted().contacts, self._is_real, strict=True)
        return np.array([c.normal for c, r in real if r]).reshape(-1, 3)

    @property
    def surface_points_m_(self) -> NDArray[np.float64]:
        """Every contact point in the model (n, 3), input frame, m: the real contacts and,
        with mirror planes, their copies (``contacts_m_`` without planes)."""
        post = self._fitted()
        points = np.array([c.point for c in post.contacts]).reshape(-1, 3)
        return points + post.domain.center

    @property
    def free_points_m_(self) -> NDArray[np.float64]:
        """Every free-space point the model holds (k, 3), input frame, m: those that became
        EP sites and those still pending (the posterior already puts them outside); with
        mirror planes, their copies too."""
        post = self._fitted()
        sites = post.training.X[post.training.kind == RowKind.FREE]
        return np.vstack([sites, post.free.Q]).reshape(-1, 3) + post.domain.center

    @property
    def symmetry_planes_(self) -> NDArray[np.float64]:
        """Accepted mirror planes (k, 4), input frame: rows ``(u_x, u_y, u_z, d_m)`` of the
        planes ``u · x = d`` (k = 0 with ``symmetry="none"`` or when none is supported)."""
        self._fitted()
        return np.array([[*p.normal, p.offset_m] for p in self._planes]).reshape(-1, 4)

    @property
    def symmetry_candidates_(self) -> list[MirrorPlane]:
        """Every candidate mirror plane the detector scored at the last fit, accepted or not,
        input frame (empty with ``symmetry="none"``): diagnostics for the plane tests."""
        self._fitted()
        return list(self._candidates)

    @property
    def prior_center_m_(self) -> NDArray[np.float64]:
        post = self._fitted()
        return post.prior.center + post.domain.center

    @property
    def prior_radius_m_(self) -> float:
        return self._fitted().prior.radius

    @property
    def training_points_m_(self) -> NDArray[np.float64]:
        """Training inputs (n_train_, 3) in the input frame, m (boundary points first)."""
        post = self._fitted()
        return post.training.X + post.domain.center

    @property
    def training_values_(self) -> NDArray[np.float64]:
        """Training targets (n_train_,), m (free-space sites hold their EP pseudo-value)."""
        return self._fitted().training.y.copy()

    @property
    def training_noise_(self) -> NDArray[np.float64]:
        """Noise variance of each training row plus the jitter (n_train_,), m²."""
        post = self._fitted()
        out: NDArray[np.float64] = post.training.noise + post.jitter
        return out

    @property
    def log_marginal_likelihood_(self) -> float:
        """Log evidence ``−½ rᵀK⁻¹r − Σ log L_ii − (n/2) log 2π`` of the training rows (r =
        targets minus prior mean), from the kept factor in O(n): compare kernel ranges
        (``GPISConfig.R_m`` / ``R_factor``) on a known shape, as the paper does on a cube."""
        return self._fitted().log_marginal_likelihood()

    # ================================================================ checks
    def _fitted(self) -> Posterior:
        if self._posterior is None:
            raise NotFittedError("GPIS is not fitted: call fit(contacts_m, normals) first")
        return self._posterior

    def _check_contacts(
        self, contacts_m: ArrayLike, normals: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        pts = as_array(contacts_m, (None, 3), "contacts_m")
        nrm = as_unit_vectors(normals, (pts.shape[0], 3), "normals", self.config.normal_tolerance)
        return pts, nrm

    def _model_indices(self, index: int) -> list[int]:
        """The model contacts that are real contact ``index`` or its mirror copies."""
        return [j for j, src in enumerate(self._source) if src == index]

    def _check_contact_index(self, index: int) -> int:
        n_c = self.n_contacts_
        if not (0 <= index < n_c):
            raise InvalidValueError(f"contact index must lie in [0, {n_c}), got {index}")
        return n_c


def _optional_points(value: ArrayLike | None, name: str) -> NDArray[np.float64]:
    """An optional (k, 3) point array, empty (0, 3) when None."""
    if value is None:
        return np.zeros((0, 3))
    return as_array(value, (None, 3), name)


def _optional_rays(value: ArrayLike | None) -> NDArray[np.float64]:
    """Optional free segments (r, 2, 3), m; empty (0, 2, 3) when None."""
    if value is None:
        return np.zeros((0, 2, 3))
    shape = np.shape(value)
    if len(shape) != 3 or tuple(shape[1:]) != (2, 3):
        raise ShapeError(f"free_rays_m must have shape (r, 2, 3), got {shape}")
    flat = as_array(np.reshape(value, (-1, 3)), (None, 3), "free_rays_m")  # finite, float
    return flat.reshape(-1, 2, 3)
