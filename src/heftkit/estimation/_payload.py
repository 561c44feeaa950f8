"""Joint Bayesian estimation of mass, COM and F/T sensor bias (the default estimator).

The static wrench is linear in θ = (m, m·c, b_f, b_τ) once the sensor orientation is known
(:mod:`heftkit.estimation._linear_model`), so with a Gaussian prior the posterior is exact.
This goes beyond the paper (Section III), which ignores the sensor offset: an untared
sensor's few newtons of bias would otherwise masquerade as mass and its tenths of N·m as COM.

Batch :meth:`JointPayloadEstimator.fit` runs the pipeline a real log needs: invalid rows
dropped, quasi-static samples kept, a robust start from per-dwell medians, gross errors
(kicks, spikes) rejected and widened in time, then an EM fit of a Student-t likelihood
with the noise levels re-estimated. :meth:`JointPayloadEstimator.update` is the online
form: one sample at a time, fixed noise levels, Student-t weights against the running
estimate.

Results are read scikit-learn style from attributes ending in ``_`` (``estimate_``,
``theta_``, ``theta_cov_``, ``diagnostics_``, ``used_mask_``): current after ``fit`` and
after every ``update``; before either, reading one raises
:class:`~heftkit.errors.NotFittedError`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit.errors import (
    HeftkitError,
    ImplausibleEstimateError,
    InvalidValueError,
    ShapeError,
)
from heftkit.estimation._checks import log_variants
from heftkit.estimation._config import PayloadConfig
from heftkit.estimation._fit_input import (
    Undo,
    sorted_chunks,
    undo_chunks,
)
from heftkit.estimation._fitted import require_fitted
from heftkit.estimation._linear_model import (
    channel_precision,
    com_from_params,
    design_matrices,
    fill_gravity_entries,
    parameter_names,
    spd_inverse,
)
from heftkit.estimation._log_fit import fit_log, payload_prior, plausibility_problem
from heftkit.estimation._observability import observability_warnings
from heftkit.estimation._result import EstimateEvent, FitDiagnostics, PayloadEstimate
from heftkit.estimation._samples import (
    WrenchSamples,
    gravity_in_sensor,
    require_samples,
)
from heftkit.estimation._select import StaticSamples, StaticSelector, UnsortedLogError
from heftkit.spatial import QUATERNION_NORM_TOLERANCE

__all__ = ["JointPayloadEstimator"]


class JointPayloadEstimator:
    """Bayesian linear regression of mass, COM and sensor bias from wrist F/T samples.

    Parameters
    ----------
    config
        Estimator configuration; ``config.bias == "none"`` drops the bias parameters.

    Attributes
    ----------
    estimate_ : PayloadEstimate
        Mass, COM, biases and their uncertainty; current after ``fit`` and after every
        ``update`` (built on first read after a change, then cached).
    theta_ : ndarray (p,)
        Posterior mean of θ (names in :attr:`parameter_names`).
    theta_cov_ : ndarray (p, p)
        Posterior covariance of θ (symmetric).
    n_updates_ : int
        Samples absorbed so far (those the batch fit kept, plus online updates).
    diagnostics_ : FitDiagnostics
        The last batch fit's rejection counts, noise levels and dwells (online updates
        after it do not change it).
    used_mask_ : ndarray of bool (n,)
        The input samples of the last batch fit that entered it.

    Notes
    -----
    Reading any of them before ``fit`` or ``update`` raises
    :class:`~heftkit.errors.NotFittedError` (``diagnostics_`` and ``used_mask_`` need a
    batch ``fit``).
    """

    def __init__(self, config: PayloadConfig | None = None) -> None:
        self.config = config or PayloadConfig()
        self.with_bias = self.config.bias == "estimate"
        self._batch: _BatchResult | None = None
        self._last_batch: _BatchResult | None = None
        self._estimate: PayloadEstimate | None = None
        self._reset_online()

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Names of θ's entries (10 with bias, 4 without)."""
        return parameter_names(self.with_bias)

    # ------------------------------------------------------------------ priors
    # ------------------------------------------------------------------ batch
    def fit(self, samples: WrenchSamples) -> JointPayloadEstimator:
        """Fit to a whole log (see the module docstring for the steps).

        Parameters
        ----------
        samples
            The log (n rows, any order; rows holding NaN are skipped and counted).

        Returns
        -------
        JointPayloadEstimator
            ``self``, with ``estimate_``, ``theta_``, ``theta_cov_``, ``diagnostics_`` and
            ``used_mask_`` set (a previous fit and any online updates are forgotten).

        Raises
        ------
        InvalidValueError
            If ``samples`` is not a :class:`WrenchSamples`.
        InsufficientDataError
            If no valid row, no quasi-static sample, or fewer usable samples than needed
            (e.g. every sample clipped at the sensor's range).
        ImplausibleEstimateError
            If the estimate is physically impossible (``config.plausibility``); the message
            names the likely cause (sign, units, quaternion order or direction, an empty
            gripper).
        """
        require_samples(samples, "JointPayloadEstimator.fit")

        def select(variant: Undo | None) -> StaticSamples:
            return self._select(sorted_chunks(samples, variant))

        return self._fit_selected(select)

    def fit_chunks(self, chunks: Callable[[], Iterable[WrenchSamples]]) -> JointPayloadEstimator:
        """Fit to a log given as consecutive chunks, in bounded memory (e.g. a long LOG.csv).

        The same fit as :meth:`fit` on the chunks' concatenation: the chunks are read once
        and only what the fit needs of each quasi-static sample is kept (96 bytes a
        sample); the design matrices and per-sample statistics are never formed for the
        whole log. A log out of time order is read again and fitted in memory.

        Parameters
        ----------
        chunks
            Called with no argument, returns the chunks in order (e.g.
            ``lambda: iter_wrench_log(path)``); called again only to diagnose an
            implausible estimate or to sort a log out of time order.

        Returns
        -------
        JointPayloadEstimator
            ``self``, as :meth:`fit` (``used_mask_`` indexes the concatenated rows).

        Raises
        ------
        InsufficientDataError, ImplausibleEstimateError
            As :meth:`fit`.
        """

        def select(variant: Undo | None) -> StaticSamples:
            return self._select(undo_chunks(chunks(), variant))

        try:
            return self._fit_selected(select)
        except UnsortedLogError:
            parts = list(chunks())
            return self.fit(
                WrenchSamples(
                    np.concatenate([c.t_s for c in parts]),
                    np.concatenate([c.force_n for c in parts]),
                    np.concatenate([c.torque_nm for c in parts]),
                    np.concatenate([c.quat_world_sensor_wxyz for c in parts]),
                )
            )

    def _select(
        self, chunks: Iterable[tuple[WrenchSamples, NDArray[np.int64] | None]]
    ) -> StaticSamples:
        selector = StaticSelector(self.config.quasi_static)
        for chunk, rows in chunks:
            selector.push(chunk, rows)
        return selector.finish()

    def _fit_selected(
        self, select: Callable[[Undo | None], StaticSamples]
    ) -> JointPayloadEstimator:
        self._reset_online()  # a fit that fails leaves the estimator unfitted, not stale
        result = fit_log(select(None), self.config, self.with_bias)
        limits = self.config.plausibility
        if limits.check:
            problem = plausibility_problem(result, limits)
            if problem is not None:
                raise ImplausibleEstimateError(self._diagnose(select, problem))
        self._prior_prec = result.prior_prec
        self._start_online(result.theta, spd_inverse(result.information), result.n_used)
        self._batch = _BatchResult(
            result.cov,
            result.n_samples,
            result.n_used,
            result.diagnostics,
            result.used_mask,
            result.events,
        )
        self._estimate = self._build_estimate()
        return self

    def _diagnose(self, select: Callable[[Undo | None], StaticSamples], problem: str) -> str:
        """One line: what is impossible and, where a reading of the log fixes it, why."""
        limits = self.config.plausibility
        for cause, undo in log_variants():
            try:
                alt = fit_log(select(undo), self.config, self.with_bias)
            except HeftkitError:
                continue
            if plausibility_problem(alt, limits) is None:
                return f"implausible estimate: {problem}; likely cause: {cause}"
        if "told from zero" in problem or "not positive" in problem:
            return (
                f"implausible estimate: {problem}; likely cause: nothing is held (an empty "
                "gripper, or a sensor tared with the payload on); "
                "PlausibilityConfig.min_mass_kg sets the limit"
            )
        return (
            f"implausible estimate: {problem}; check the units (N, N·m), the sign of the "
            "wrench and the quaternion convention (w, x, y, z, sensor in world); "
            "PayloadConfig.plausibility sets the limits"
        )

    # ------------------------------------------------------------------ online
    def _reset_online(self) -> None:
        cfg = self.config
        prior_mean, prior_prec = payload_prior(cfg, self.with_bias, cfg.prior.mass_mean_kg)
        self._prior_prec = prior_prec
        self._start_online(prior_mean, np.diag(1.0 / np.diag(prior_prec)), 0)

    def _start_online(self, theta: NDArray[np.float64], cov: NDArray[np.float64], n: int) -> None:
        self._theta_online = theta.copy()
        self._P_online = cov.copy()
        self._n_online = n
        self._noise_var_online = 1.0 / channel_precision(
            self.config.force_noise_n, self.config.torque_noise_nm
        )
        self._A_online = design_matrices(np.zeros((1, 3)), self.with_bias)[0]
        self._diag6 = np.diag_indices(6)
        self._batch = None
        self._last_batch = None
        self._estimate = None

    def update(
        self, force_n: ArrayLike, torque_nm: ArrayLike, quat_wxyz: ArrayLike
    ) -> JointPayloadEstimator:
        """Add one quasi-static sample (online use; 25.5 µs, docs/benchmarks.md).

        Parameters
        ----------
        force_n, torque_nm
            The wrench (3,) each, sensor frame, N and N·m.
        quat_wxyz
            Sensor orientation in the world, unit quaternion (w, x, y, z) (4,).

        Returns
        -------
        JointPayloadEstimator
            ``self``; ``estimate_``, ``theta_`` and ``theta_cov_`` now include the sample.

        Raises
        ------
        ShapeError
            If the force or torque is not (3,) or the quaternion not (4,).
        InvalidValueError
            If any of them holds NaN or infinity, or the quaternion is not of unit norm
            (within ``heftkit.spatial.QUATERNION_NORM_TOLERANCE``; an all-zero one included).

        Notes
        -----
        The update is the Kalman (covariance) form of the same Bayesian regression: with the
        innovation ``r = y − A θ`` and its covariance ``S = A P Aᵀ + R``, the Student-t
        weight ``w = (ν + 6)/(ν + Σ_k r_k²/S_kk)`` (the diagonal of S, to save a solve)
        scales the noise R/w, then
        ``K = P Aᵀ S_w⁻¹``, ``θ += K r``, ``P −= K A P``. The noise levels are the
        configured ones; the caller selects quasi-static samples.
        """
        try:
            f = np.asarray(force_n, dtype=float)
            tau = np.asarray(torque_nm, dtype=float)
            q = np.asarray(quat_wxyz, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidValueError(
                f"update needs numeric force, torque and quaternion: {exc}"
            ) from None
        if f.shape != (3,) or tau.shape != (3,) or q.shape != (4,):
            raise ShapeError(
                "update needs force (3,), torque (3,) and quaternion (4,), got shapes "
                f"{f.shape}, {tau.shape} and {q.shape}"
            )
        y = np.concatenate((f, tau))
        if not (np.isfinite(y).all() and np.isfinite(q).all()):
            raise InvalidValueError(
                f"update needs finite force, torque and quaternion, got "
                f"{np.round(y, 6).tolist()} and {q.tolist()}"
            )
        norm = math.sqrt(float(q @ q))
        if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
            raise InvalidValueError(
                f"update needs a unit quaternion (w, x, y, z), got {q.tolist()} of norm "
                f"{norm:.6g} (tolerance {QUATERNION_NORM_TOLERANCE})"
            )
        g_s = gravity_in_sensor(q / norm, self.config.gravity_mps2)
        A = self._A_online
        fill_gravity_entries(A, g_s)
        P = self._P_online
        PAt = P @ A.T
        S = A @ PAt
        r = y - A @ self._theta_online
        R = self._noise_var_online
        diag = self._diag6
        w = 1.0
        if self._n_online > 0:
            d2 = float(np.sum(r * r / (R + S[diag])))
            w = (self.config.robust.student_t_dof + 6.0) / (self.config.robust.student_t_dof + d2)
        S[diag] += R / w
        K = PAt @ np.linalg.inv(S)
        self._theta_online = self._theta_online + K @ r
        self._P_online = P - K @ PAt.T
        self._n_online += 1
        # The estimate now follows the online posterior; built again on the next read.
        if self._batch is not None:
            self._last_batch, self._batch = self._batch, None
        self._estimate = None
        return self

    # ------------------------------------------------------------------ results
    def _require_data(self, name: str) -> None:
        require_fitted(self._n_online or None, self, name, "fit() or update()")

    def _require_batch(self, name: str) -> _BatchResult:
        batch = self._batch if self._batch is not None else self._last_batch
        return require_fitted(batch, self, name, "fit() (it describes a batch fit)")

    @property
    def estimate_(self) -> PayloadEstimate:
        """The current estimate: of the batch fit, or of the online posterior after
        updates (:class:`PayloadEstimate`)."""
        if self._estimate is None:
            self._require_data("estimate_")
            self._estimate = self._build_estimate()
        return self._estimate

    @property
    def theta_(self) -> NDArray[np.float64]:
        """Posterior mean of θ (p,), names in :attr:`parameter_names`."""
        self._require_data("theta_")
        return self._theta_online.copy()

    @property
    def theta_cov_(self) -> NDArray[np.float64]:
        """Posterior covariance of θ (p, p), symmetric."""
        self._require_data("theta_cov_")
        cov = self._P_online if self._batch is None else self._batch.cov
        return np.asarray(0.5 * (cov + cov.T))

    @property
    def n_updates_(self) -> int:
        """Samples absorbed so far (those the batch fit kept, plus online updates)."""
        self._require_data("n_updates_")
        return self._n_online

    @property
    def diagnostics_(self) -> FitDiagnostics:
        """The last batch fit's rejection counts, noise levels and dwells."""
        return self._require_batch("diagnostics_").diagnostics

    @property
    def used_mask_(self) -> NDArray[np.bool_]:
        """The input rows of the last batch fit that entered it (n,)."""
        return self._require_batch("used_mask_").used_mask.copy()

    def _build_estimate(self) -> PayloadEstimate:
        cfg = self.config
        theta = self._theta_online
        events: tuple[EstimateEvent, ...] = ()
        if self._batch is not None:
            cov, n_samples, n_used = self._batch.cov, self._batch.n_samples, self._batch.n_used
            diag: FitDiagnostics | None = self._batch.diagnostics
            events = self._batch.events
        else:
            cov, n_samples, n_used, diag = self._P_online, self._n_online, self._n_online, None
        theta_cov = 0.5 * (cov + cov.T)
        prior_prec = self._prior_prec
        com, com_cov = com_from_params(theta, theta_cov)
        prior_com_var = float(1.0 / prior_prec[1, 1]) / max(theta[0], 1e-9) ** 2
        warnings = observability_warnings(
            com_cov,
            prior_com_var,
            theta_cov=theta_cov,
            prior_prec=prior_prec,
            with_bias=self.with_bias,
            ratio=cfg.poorly_observed_ratio,
            min_std_m=cfg.poorly_observed_std_m,
        )
        if diag is not None:
            if diag.n_outliers:
                warnings.append(
                    f"{diag.n_outliers} quasi-static samples rejected as gross errors "
                    "(kicks, spikes)"
                )
            if diag.n_invalid:
                warnings.append(f"{diag.n_invalid} rows with non-finite values skipped")
            warnings.extend(e.message for e in events)
        return PayloadEstimate(
            mass_kg=float(theta[0]),
            mass_std_kg=float(np.sqrt(theta_cov[0, 0])),
            com_m=com,
            com_cov_m2=com_cov,
            force_bias_n=theta[4:7].copy() if self.with_bias else None,
            torque_bias_nm=theta[7:10].copy() if self.with_bias else None,
            n_samples=n_samples,
            n_used=n_used,
            n_rejected=n_samples - n_used,
            warnings=tuple(warnings),
            gravity_mps2=cfg.gravity_mps2,
            theta=theta.copy(),
            theta_cov=theta_cov,
            diagnostics=diag,
            events=events,
        )


class _BatchResult(NamedTuple):
    """What a batch fit reports until an online update moves the posterior on."""

    cov: NDArray[np.float64]
    """Posterior (sandwich) covariance of θ (p, p)."""
    n_samples: int
    """Rows in the input."""
    n_used: int
    """Rows that entered the fit."""
    diagnostics: FitDiagnostics
    """What the fit did with the samples."""
    used_mask: NDArray[np.bool_]
    """The input rows that entered the fit (n,)."""
    events: tuple[EstimateEvent, ...] = ()
    """What the fit detected in the log."""
