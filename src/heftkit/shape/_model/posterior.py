"""The fitted GP of a GPIS: kernel, prior, training set, factor, solves and cached query sets.

With ``K = L Lᵀ`` the kernel matrix of the n training inputs plus noise, ``z = L⁻¹ (y − m(X))``
and ``V = L⁻¹ K(X, Q)``:

    μ(Q) = m(Q) + Vᵀ z,         σ²(Q) = k(0) − colsum(V ∘ V)         (paper Eqs. 1-2)

Both extend by appending rows to L, z and V (:meth:`Posterior.append`): O(n² k) for the factor
and O(n q k) per cached query set. Everything here is in the GP's centred frame (input frame
minus :attr:`Domain.center`); :class:`heftkit.shape.GPIS` translates.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from heftkit.shape import _engine
from heftkit.shape._config import GPISConfig
from heftkit.shape._model.cache import QueryCache
from heftkit.shape._model.domain import DOMAIN_RTOL, Domain
from heftkit.shape._model.factor import IncrementalCholesky
from heftkit.shape._model.free_space import free_space_sites
from heftkit.shape._model.kernel import ThinPlateKernel
from heftkit.shape._model.prior import PriorMean
from heftkit.shape._model.training import (
    RowBlock,
    RowKind,
    TrainingSet,
    contact_row_template,
    contact_rows,
)

if TYPE_CHECKING:
    from heftkit.shape._engine.query import ChunkPlan

__all__ = ["Contact", "Posterior", "PosteriorAt"]


@dataclass(frozen=True)
class Contact:
    """A contact in the model, centred frame."""

    point: NDArray[np.float64]
    """The touched point (3,), m."""
    normal: NDArray[np.float64]
    """Its outward unit normal (3,)."""


@dataclass(frozen=True)
class PosteriorAt:
    """μ, σ² and ∇μ at query points (whichever were asked for)."""

    mean: NDArray[np.float64]
    """(q,), m."""
    var: NDArray[np.float64] | None
    """(q,), m²."""
    grad: NDArray[np.float64] | None
    """(q, 3)."""


class Posterior:
    """The GP after a fit, kept current under row appends, removals and refactorings.

    Parameters
    ----------
    config : GPISConfig
        Noise, jitter, pivot tolerance, free-space and chunking settings.
    domain : Domain
        The valid domain (its centre defines the centred frame).
    kernel : ThinPlateKernel
        The covariance.
    prior : PriorMean
        The prior mean m(x).
    rows : RowBlock
        The initial training rows, centred frame.
    contacts : list of Contact
        The contacts among them (their rows carry the contact's index in this list).
    """

    def __init__(
        self,
        config: GPISConfig,
        domain: Domain,
        kernel: ThinPlateKernel,
        prior: PriorMean,
        rows: RowBlock,
        contacts: list[Contact],
    ) -> None:
        self.config = config
        self.domain = domain
        self.kernel = kernel
        self.prior = prior
        self.k0 = kernel.variance
        self.jitter = config.jitter * self.k0
        self.contacts = list(contacts)
        self.training = TrainingSet()
        self.training.append(rows)
        K = kernel(rows.X, check=True)
        K[np.diag_indices_from(K)] += rows.noise + self.jitter
        self.factor = IncrementalCholesky(config.pivot_tolerance, self.k0, config.max_factor_bytes)
        self.factor.reset(K, rows.noise + self.jitter)
        self.z = self.factor.solve(rows.y - prior(rows.X))
        self._alpha: NDArray[np.float64] | None = None
        self.free = QueryCache.empty()
        """Pending free-space points (not yet sites), with the posterior there."""
        self.watched: QueryCache | None = None
        """The watched query set, if any."""
        self._row_template = contact_row_template(config)
        """Targets, noise and kinds of the r rows of one contact (r,) each."""
        eps = config.epsilon_m
        self._add_constants = (
            np.ascontiguousarray(domain.center, dtype=np.float64),
            domain.radius * (1.0 + DOMAIN_RTOL),
            (eps, eps * config.tangent_scale, config.tangent_points),
            kernel.params,
            (self.jitter, self.factor.pivot_tolerance, self.factor.rounding_floor),
        )
        """What :meth:`try_add_contacts` passes on every call and never changes: the domain
        centre and radius (with its slack), the row offsets, the kernel, the pivot floors."""

    # -- settings -----------------------------------------------------------------------
    @property
    def n_threads(self) -> int:
        """Threads of the hot paths (``config.n_threads``, or every usable core)."""
        return int(_engine.thread_count(self.config.n_threads))

    def plan(self) -> ChunkPlan:
        """The chunking of a query, from the config (read at every call)."""
        cfg = self.config
        return _engine.ChunkPlan(cfg.chunk_bytes, cfg.min_chunk_rows, self.n_threads)

    @property
    def alpha(self) -> NDArray[np.float64]:
        """``K⁻¹ (y − m(X))`` (n,), computed on first use after each change."""
        if self._alpha is None:
            self._alpha = self.factor.solve_T(self.z)
        return self._alpha

    # -- changing the training set --------------------------------------------------------
    def append(self, block: RowBlock) -> None:
        """Append training rows: factor, z and every cached query set in O(n² k + n q k).

        Compiled loops only (no BLAS call, so no BLAS thread pool wakes).
        """
        diag = block.noise + self.jitter
        X_new = np.ascontiguousarray(block.X)
        K12, K22 = _engine.kernel_new_rows(self.training.X, X_new, self.kernel.params, diag)
        L21, L22 = self.factor.append(K12, K22, diag)
        z_new = self.factor.new_rows_solve(self.z, block.y - self.prior(X_new))
        self.training.append(block)
        self.z = np.concatenate([self.z, z_new])
        self._alpha = None
        for cache in (self.free, self.watched):
            if cache is not None and cache.n_query:
                cache.extend(self.kernel, X_new, L21, L22, z_new, self.n_threads)

    def add_free(self, points_c: NDArray[np.float64]) -> None:
        """Hold free points (centred frame, (k, 3)) inside S and absorb those that need a site."""
        inside = np.linalg.norm(points_c, axis=1) < self.domain.s_radius
        points_c = points_c[inside]
        if points_c.shape[0] == 0:
            return
        self.free = self.free.concat(self.cache_at(points_c))
        self.absorb_free()

    def absorb_free(self) -> None:
        """Append an EP site for every pending free point the posterior gets wrong."""
        for site in free_space_sites(self.free, self.config, self.training.count(RowKind.FREE)):
            self.append(site)

    def add_contacts(
        self,
        points_c: NDArray[np.float64],
        normals: NDArray[np.float64],
        noise_scale: NDArray[np.float64] | None = None,
    ) -> None:
        """Append the rows of contacts (m, 3) with unit normals (m, 3), then absorb free space.

        ``noise_scale`` (m,), optional: multiplies the noise variances of each contact's rows
        (mirror copies are less certain than touches)."""
        rows = contact_rows(points_c, normals, len(self.contacts), self.config)
        if noise_scale is not None:
            per_contact = rows.n // points_c.shape[0]
            rows = replace(rows, noise=rows.noise * np.repeat(noise_scale, per_contact))
        self.append(rows)
        self.contacts.extend(Contact(p, n) for p, n in zip(points_c, normals, strict=True))
        self.absorb_free()

    def try_add_contacts(
        self, points_m: NDArray[np.float64], normals: NDArray[np.float64], unit_tol: float
    ) -> bool:
        """:meth:`add_contacts` for contacts (k, 3) in the *input* frame and their normals
        (k, 3) in one compiled call (:func:`heftkit.shape._engine.add_contacts
        .append_contacts`): the checks, the rows, the factor append and the pivot checks.

        Returns False, having changed nothing, where that call does not apply (a buffer
        that must grow first) or refuses the input (non-finite, normals off unit length by
        more than ``unit_tol``, a point outside the domain, a lost pivot): the caller then
        takes the general path, which raises the named error or, at a rounding tie, accepts
        the input as before. The numbers are those of the general path, bit for bit (the
        same compiled loops; tests/shape/test_add_contacts.py compares the two).
        """
        k = points_m.shape[0]
        m = k * self._row_template[0].shape[0]
        factor, training = self.factor, self.training
        buffers = factor.room(m)
        store = training.room(m)
        if buffers is None or store is None:
            return False
        n = training.n
        center, radius_max, shape, params, pivots = self._add_constants
        xc = np.empty((k, 3))
        nrm = np.empty((k, 3))
        zero_prior = self.prior.is_zero
        z_new = np.empty(m if zero_prior else 0)
        status = _engine.append_contacts(
            points_m,
            normals,
            center,
            radius_max,
            unit_tol,
            shape,
            params,
            self._row_template,
            pivots,
            store[:4],
            store[4],
            n,
            len(self.contacts),
            buffers[0],
            buffers[1],
            self.z,
            xc,
            nrm,
            z_new,
        )
        if status != _engine.ADD_OK:
            return False
        factor.commit(m)
        training.commit(m)
        X_new = store[0][n : n + m]
        if not zero_prior:
            z_new = factor.new_rows_solve(self.z, store[1][n : n + m] - self.prior(X_new))
        self.z = np.concatenate([self.z, z_new])
        self._alpha = None
        for cache in (self.free, self.watched):
            if cache is not None and cache.n_query:
                L = buffers[0]
                cache.extend(
                    self.kernel,
                    X_new,
                    L[n : n + m, :n],
                    L[n : n + m, n : n + m],
                    z_new,
                    self.n_threads,
                )
        self.contacts.extend(Contact(p, q) for p, q in zip(xc, nrm, strict=True))
        if self.free.n_query:
            self.absorb_free()
        return True

    def remove_contact(self, index: int) -> None:
        """Drop contact ``index`` and its rows (factor and set), then rebuild the solves."""
        rows = np.flatnonzero(self.training.contact == index)
        self.factor.delete(rows)
        kept = self.training.rows(np.setdiff1d(np.arange(self.training.n), rows))
        kept.contact[kept.contact > index] -= 1  # a copy: later contacts move up by one
        self.training.replace(kept)
        del self.contacts[index]
        self.rebuild_solves()

    def refactor(self) -> None:
        """Refactor the current rows from scratch (one O(n³) LAPACK Cholesky)."""
        X, noise = self.training.X, self.training.noise
        K = self.kernel(X, check=False)
        K[np.diag_indices_from(K)] += noise + self.jitter
        self.factor.reset(K, noise + self.jitter)
        self.rebuild_solves()

    def rebuild_solves(self) -> None:
        """z, α and every cached query set from the current factor."""
        self.z = self.factor.solve(self.training.y - self.prior(self.training.X))
        self._alpha = None
        self.free = self.cache_at(self.free.Q)
        if self.watched is not None:
            self.watched = self.cache_at(self.watched.Q)

    # -- queries --------------------------------------------------------------------------
    def cache_at(self, Q_c: NDArray[np.float64]) -> QueryCache:
        """A fresh ``L⁻¹K(X, Q)`` cache at centred points ``Q_c`` (q, 3)."""
        return QueryCache.build(
            Q_c, self.factor, self.kernel, self.training.X, self.z, self.prior, self.plan()
        )

    def at(self, qc: NDArray[np.float64], return_var: bool, return_grad: bool) -> PosteriorAt:
        """μ (and σ², ∇μ) at centred query points ``qc`` (q, 3), C order."""
        alpha = self.alpha
        Xt = np.ascontiguousarray(self.training.X.T)
        params, plan = self.kernel.params, self.plan()
        m_val, m_grad = self.prior.with_gradient(qc, return_grad)
        grad = None
        if return_grad:
            k_mean, grad = _engine.mean_grad(qc, Xt, params, alpha, True, plan)
            if grad is not None and m_grad is not None:
                grad += m_grad
        var = None
        if return_var:
            f32 = self.config.float32_variance
            Li = self.factor.inverse()  # a view: the engine reads the buffer as it is
            k_mean, var = _engine.mean_var(qc, Xt, params, Li, alpha, self.k0, plan, f32)
        elif not return_grad:
            k_mean = _engine.mean_grad(qc, Xt, params, alpha, False, plan)[0]
        return PosteriorAt(mean=m_val + k_mean, var=var, grad=grad)

    def log_marginal_likelihood(self) -> float:
        """``−½ rᵀK⁻¹r − Σ log L_ii − (n/2) log 2π`` from the kept factor, O(n)."""
        diag = np.diag(self.factor.L)
        n = self.training.n
        return float(-0.5 * self.z @ self.z - np.sum(np.log(diag)) - 0.5 * n * np.log(2.0 * np.pi))
