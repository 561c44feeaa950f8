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

import itertools
import math
from collections.abc import Callable, Iterable
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import special

from heftkit.errors import (
    HeftkitError,
    ImplausibleEstimateError,
    InsufficientDataError,
    InvalidValueError,
    ShapeError,
)
from heftkit.estimation._change import find_payload_changes
from heftkit.estimation._checks import check_plausible, clipped_mask, log_variants
from heftkit.estimation._config import PayloadConfig, PlausibilityConfig
from heftkit.estimation._dwell import (
    compact_labels,
    dwell_bounds,
    reject_within_dwell,
    summarise_dwells,
)
from heftkit.estimation._dwell_model import fit_dwell_model, payload_columns
from heftkit.estimation._fit_input import (
    Undo,
    dwell_quaternions,
    gravity_sensor,
    sorted_chunks,
    subtract_prediction,
    undo_chunks,
)
from heftkit.estimation._fitted import require_fitted
from heftkit.estimation._linear_model import (
    N_PARAMS,
    channel_precision,
    com_from_params,
    design_matrices,
    fill_gravity_entries,
    parameter_names,
    spd_inverse,
)
from heftkit.estimation._observability import observability_warnings
from heftkit.estimation._result import EstimateEvent, FitDiagnostics, PayloadEstimate
from heftkit.estimation._robust_fit import segment_median_start
from heftkit.estimation._samples import (
    WrenchSamples,
    gravity_in_sensor,
    require_samples,
)
from heftkit.estimation._select import StaticSamples, StaticSelector, UnsortedLogError
from heftkit.estimation._step import split_dwells_at_steps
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
    def _prior(self, mass_scale_kg: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Prior mean θ0 (p,) and precision Λ0⁻¹ (p, p); the mass×COM prior scales with
        ``mass_scale_kg``."""
        pr = self.config.prior
        p = N_PARAMS[self.with_bias]
        mean = np.zeros(p)
        mean[0] = pr.mass_mean_kg
        std = np.empty(p)
        std[0] = pr.mass_std_kg
        std[1:4] = pr.com_std_m * max(mass_scale_kg, 1e-3)
        if self.with_bias:
            std[4:7] = pr.force_bias_std_n
            std[7:10] = pr.torque_bias_std_nm
        return mean, np.diag(1.0 / std**2)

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
        result = self._fit_log(select(None))
        limits = self.config.plausibility
        if limits.check:
            problem = _plausibility(result, limits)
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
                alt = self._fit_log(select(undo))
            except HeftkitError:
                continue
            if _plausibility(alt, limits) is None:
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

    def _fit_log(self, sel: StaticSamples) -> _LogFit:
        """The batch pipeline on the selected samples (consumed), without the plausibility
        check."""
        cfg, rob = self.config, self.config.robust
        n_total = sel.n_total
        if sel.n_valid == 0:
            raise InsufficientDataError(f"none of the {n_total} samples is valid (all hold NaN)")
        n_static = int(sel.t_s.shape[0])
        if n_static < 2:
            raise InsufficientDataError(
                f"only {n_static} of {sel.n_valid} valid samples are quasi-static "
                f"(wrist rate < {cfg.quasi_static.max_angular_rate_rad_s} rad/s for "
                f"{cfg.quasi_static.settle_s} s)"
            )
        t, y, quats, rows, labels = sel.t_s, sel.wrench, sel.quat_wxyz, sel.rows, sel.labels
        events: list[EstimateEvent] = []
        clipped, notes = clipped_mask(t, y, cfg)
        n_clipped = int(clipped.sum())
        if n_clipped:
            events.append(
                EstimateEvent(
                    "saturation",
                    float(t[clipped][0]),
                    f"{n_clipped} quasi-static samples clipped at the sensor's range "
                    f"({'; '.join(notes)}) left out",
                    {"n_samples": n_clipped},
                )
            )
        if n_static - n_clipped < 2:
            raise InsufficientDataError(
                f"only {n_static - n_clipped} of {n_static} quasi-static samples are "
                f"not clipped at the sensor's range ({'; '.join(notes)})"
            )
        if n_clipped:
            ok = ~clipped
            t, rows, labels = t[ok], rows[ok], labels[ok]
            y = np.ascontiguousarray(y.T[:, ok]).T  # channel-major, like the selection's
            quats = np.ascontiguousarray(quats.T[:, ok]).T
        labels, k_all = compact_labels(labels)
        labels, k_all, _ = split_dwells_at_steps(y, labels, k_all, rob, cfg.gravity_mps2)
        bounds = dwell_bounds(labels, k_all)
        g_s = gravity_sensor(quats, cfg.gravity_mps2)
        mass_scale = float(np.median(np.linalg.norm(y[:, :3], axis=1))) / cfg.gravity_mps2
        prior_mean, prior_prec = self._prior(mass_scale)
        g_med = np.stack([np.median(g_s[a:b], axis=0) for a, b in itertools.pairwise(bounds)])
        y_med = np.stack([np.median(y[a:b], axis=0) for a, b in itertools.pairwise(bounds)])
        theta0 = segment_median_start(
            design_matrices(g_med, self.with_bias),
            y_med,
            np.diff(bounds),
            prior_mean,
            prior_prec,
            cfg.force_noise_n,
            cfg.torque_noise_nm,
        )
        r0 = y  # the residuals overwrite the wrenches (the selection is consumed)
        subtract_prediction(r0, g_s, theta0, self.with_bias)
        keep = reject_within_dwell(r0, labels, k_all, t, rob)
        if int(keep.sum()) < 2:
            raise InsufficientDataError(
                f"only {int(keep.sum())} samples remain after outlier rejection"
            )
        kept = np.flatnonzero(keep)
        kept_labels, k = compact_labels(labels[kept])
        m = int(kept.shape[0])
        for arr in (r0, g_s):  # compacted in place, column by column (kept is increasing)
            for j in range(arr.shape[1]):
                col = arr[:, j]
                col[:m] = col[kept]
        summary = summarise_dwells(g_s[:m], r0[:m], theta0, kept_labels, k, rob, self.with_bias)
        del r0, g_s
        kept_bounds = dwell_bounds(kept_labels, k)
        t_kept = t[kept]
        t_first = t_kept[kept_bounds[:-1]]
        t_last = t_kept[kept_bounds[1:] - 1]

        # A payload change: only searched when the dwells disagree beyond the noise.
        blocks: NDArray[np.int64] | None = None
        sel_block = 0
        fit0 = fit_dwell_model(
            summary.A, summary.y, summary.noise_var, prior_mean, prior_prec, random_effect=False
        )
        if k >= 2 and _disagree(fit0.chi2_noise, fit0.dof, rob.dwell_disagreement_p):
            changes = find_payload_changes(
                summary.A, summary.y, summary.noise_var, prior_mean, prior_prec, rob
            )
            if changes:
                cuts = [0, *(c.first_dwell for c in changes), k]
                spans = list(itertools.pairwise(cuts))
                sizes = [int(summary.counts[a:b].sum()) for a, b in spans]
                pick = {"first": 0, "last": len(spans) - 1, "longest": int(np.argmax(sizes))}
                sel_block = pick[cfg.segment]
                lo, hi = spans[sel_block]
                blocks = np.searchsorted(cuts[1:-1], np.arange(k), side="right")
                for c in changes:
                    t_c = 0.5 * (t_last[c.first_dwell - 1] + t_first[c.first_dwell])
                    msg = (
                        f"payload changed at t = {t_c:.2f} s (mass {c.mass_before_kg:.3f} → "
                        f"{c.mass_after_kg:.3f} kg); the estimate is of the {cfg.segment} "
                        f"segment (t = {t_first[lo]:.2f}–{t_last[hi - 1]:.2f} s)"
                    )
                    events.append(
                        EstimateEvent(
                            "payload_change",
                            t_c,
                            msg,
                            {
                                "mass_before_kg": c.mass_before_kg,
                                "mass_after_kg": c.mass_after_kg,
                                "log_odds": c.log_odds,
                                "segment_start_s": float(t_first[lo]),
                                "segment_end_s": float(t_last[hi - 1]),
                            },
                        )
                    )
        # The final fit: every dwell (after a change each payload has its own mass and COM,
        # the sensor's bias is shared), the selected payload reported.
        dwell_args = (summary.A, summary.y, summary.noise_var, prior_mean, prior_prec)
        fit = fit_dwell_model(*dwell_args, random_effect=False, payload_of_dwell=blocks)
        disagree = _disagree(fit.chi2_noise, fit.dof, rob.dwell_disagreement_p)
        if disagree and rob.dwell_random_effect:
            # Only dwells that disagree beyond the noise get a random effect: with agreeing
            # dwells its variance would be fitted to chance and inflate a clean posterior.
            fit = fit_dwell_model(*dwell_args, random_effect=True, payload_of_dwell=blocks)
        p = prior_mean.shape[0]
        cols = np.r_[np.arange(fit.theta.shape[0])[payload_columns(p, sel_block)], 4:p]
        theta, cov = fit.theta[cols], fit.cov[np.ix_(cols, cols)]
        information = spd_inverse(spd_inverse(fit.information)[np.ix_(cols, cols)])
        dwell_sel = np.ones(k, dtype=bool) if blocks is None else blocks == sel_block
        spread = np.sqrt(fit.psi)
        if disagree:
            worst = int(np.argmax(np.abs(fit.residual_z).max(axis=1)))
            t_worst = float(t_first[worst])
            msg = (
                f"dwells disagree beyond the noise (χ² {fit.chi2_noise:.4g} on "
                f"{fit.dof:.3g} dof, most at t = {t_worst:.2f} s): as if each pose's "
                f"orientation were off by {np.degrees(spread[0]):.2g}° and the bias wandered "
                f"{spread[1]:.2g} N / {spread[2]:.2g} N·m between dwells (calibration, "
                "drift); the covariance includes that spread"
                if rob.dwell_random_effect
                else f"dwells disagree beyond the noise (χ² {fit.chi2_noise:.4g} on "
                f"{fit.dof:.3g} dof, most at t = {t_worst:.2f} s); the covariance does not "
                "include it (RobustConfig.dwell_random_effect is off)"
            )
            events.append(
                EstimateEvent(
                    "dwell_disagreement",
                    t_worst,
                    msg,
                    {
                        "chi2": fit.chi2_noise,
                        "dof": fit.dof,
                        "orientation_std_rad": float(spread[0]),
                        "force_bias_std_n": float(spread[1]),
                        "torque_bias_std_nm": float(spread[2]),
                    },
                )
            )
        in_segment = dwell_sel[kept_labels]
        used = kept[in_segment]
        used_mask = np.zeros(n_total, dtype=bool)
        used_mask[rows[used]] = True
        n_used = int(used.shape[0])
        dwell_quats = dwell_quaternions(quats, used, kept_labels[in_segment])
        sigma = summary.sigma
        diagnostics = FitDiagnostics(
            n_invalid=int(n_total - sel.n_valid),
            n_moving=sel.n_moving,
            n_outliers=int((~keep).sum()),
            force_noise_n=float(np.sqrt(np.mean(sigma[:3] ** 2))),
            torque_noise_nm=float(np.sqrt(np.mean(sigma[3:] ** 2))),
            autocorrelation=summary.autocorrelation,
            dwell_quats_wxyz=dwell_quats,
            samples_per_dwell=float(n_used) / max(len(dwell_quats), 1),
            iterations=None,
            n_saturated=n_clipped,
            n_other_segment=int((~in_segment).sum()),
            noise_std_per_axis=sigma,
            dwell_spread=spread,
        )
        return _LogFit(
            theta,
            cov,
            information,
            prior_prec,
            n_total,
            n_used,
            diagnostics,
            used_mask,
            tuple(events),
        )

    # ------------------------------------------------------------------ online
    def _reset_online(self) -> None:
        prior_mean, prior_prec = self._prior(self.config.prior.mass_mean_kg)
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


class _LogFit(NamedTuple):
    """What the batch pipeline found, before the plausibility check."""

    theta: NDArray[np.float64]
    cov: NDArray[np.float64]
    information: NDArray[np.float64]
    prior_prec: NDArray[np.float64]
    n_samples: int
    n_used: int
    diagnostics: FitDiagnostics
    used_mask: NDArray[np.bool_]
    events: tuple[EstimateEvent, ...]


def _disagree(chi2: float, dof: float, p_value: float) -> bool:
    """Whether a χ² on ``dof`` degrees of freedom is significant at ``p_value``."""
    return dof >= 1.0 and float(special.chdtrc(dof, chi2)) < p_value


def _plausibility(fit: _LogFit, limits: PlausibilityConfig) -> str | None:
    theta, cov = fit.theta, fit.cov
    com, _ = com_from_params(theta, cov)
    spread = fit.diagnostics.dwell_spread
    return check_plausible(
        float(theta[0]),
        float(np.sqrt(cov[0, 0])),
        com,
        np.zeros(3) if spread is None else spread,
        limits,
    ).problem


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
