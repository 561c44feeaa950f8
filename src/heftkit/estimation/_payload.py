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

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from heftkit.errors import InsufficientDataError, InvalidValueError, ShapeError
from heftkit.estimation._config import PayloadConfig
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
from heftkit.estimation._result import FitDiagnostics, PayloadEstimate
from heftkit.estimation._robust import (
    dilate_in_time,
    lag1_autocorrelation,
    quasi_static_mask,
    segments,
    sustained_disturbance_mask,
)
from heftkit.estimation._robust_fit import (
    em_student_t,
    robust_scale,
    sandwich_fit,
    segment_median_start,
)
from heftkit.estimation._samples import WrenchSamples, gravity_in_sensor, require_samples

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
            If no valid row, no quasi-static sample, or fewer usable samples than needed.
        """
        require_samples(samples, "JointPayloadEstimator.fit")
        self._reset_online()  # a fit that fails leaves the estimator unfitted, not stale
        cfg, rob = self.config, self.config.robust
        n_total = len(samples)
        valid = samples.valid_mask
        if not np.any(valid):
            raise InsufficientDataError(f"none of the {n_total} samples is valid (all hold NaN)")
        s = samples.subset(valid).sorted_by_time()
        static = quasi_static_mask(s.t_s, s.quat_world_sensor_wxyz, cfg.quasi_static)
        if int(static.sum()) < 2:
            raise InsufficientDataError(
                f"only {int(static.sum())} of {len(s)} valid samples are quasi-static "
                f"(wrist rate < {cfg.quasi_static.max_angular_rate_rad_s} rad/s for "
                f"{cfg.quasi_static.settle_s} s)"
            )
        t = s.t_s[static]
        y = np.hstack([s.force_n[static], s.torque_nm[static]])
        g_s = cfg.gravity_mps2 * s.gravity_unit_sensor()[static]
        A = design_matrices(g_s, self.with_bias)
        labels = segments(static)[static]

        mass_scale = float(np.median(np.linalg.norm(y[:, :3], axis=1))) / cfg.gravity_mps2
        prior_mean, prior_prec = self._prior(mass_scale)

        theta = segment_median_start(
            A, y, labels, prior_mean, prior_prec, cfg.force_noise_n, cfg.torque_noise_nm
        )
        sigma_f, sigma_t = robust_scale(A, y, theta, rob)
        keep = np.ones(y.shape[0], dtype=bool)
        weights = np.ones(y.shape[0])
        iterations = 0
        for _round in range(2):
            r = y - np.einsum("nkp,p->nk", A, theta)
            zf, zt = r[:, :3] / sigma_f, r[:, 3:] / sigma_t
            z = np.maximum(np.abs(zf).max(axis=1), np.abs(zt).max(axis=1))
            chi2 = (zf**2).sum(axis=1) + (zt**2).sum(axis=1)
            bad = z > rob.reject_sigma
            bad |= sustained_disturbance_mask(
                np.where(bad, 0.0, chi2), t, rob.disturbance_window_s, rob.disturbance_ratio, 6
            )
            keep = ~dilate_in_time(bad, t, rob.reject_dilate_s)
            if int(keep.sum()) < 2:
                raise InsufficientDataError(
                    f"only {int(keep.sum())} samples remain after outlier rejection"
                )
            theta, sigma_f, sigma_t, weights, it = em_student_t(
                A[keep], y[keep], theta, sigma_f, sigma_t, prior_mean, prior_prec, rob
            )
            iterations += it

        r = y[keep] - np.einsum("nkp,p->nk", A[keep], theta)
        z = r / np.array([sigma_f] * 3 + [sigma_t] * 3)
        rho = lag1_autocorrelation(z, labels[keep]) if rob.correct_autocorrelation else 0.0
        rho = min(max(rho, 0.0), 0.99)
        inflation = (1.0 + rho) / (1.0 - rho)
        theta, cov, post_prec = sandwich_fit(
            A[keep],
            y[keep],
            weights,
            sigma_f,
            sigma_t,
            inflation,
            prior_mean,
            prior_prec,
            rob.student_t_dof,
        )

        # Which input rows entered the fit, in the caller's order.
        valid_idx = np.flatnonzero(valid)[np.argsort(samples.t_s[valid], kind="stable")]
        used_mask = np.zeros(n_total, dtype=bool)
        used_mask[valid_idx[np.flatnonzero(static)[keep]]] = True
        dwell_quats = _dwell_quaternions(s.quat_world_sensor_wxyz[static][keep], labels[keep])
        diagnostics = FitDiagnostics(
            n_invalid=int(n_total - valid.sum()),
            n_moving=int(len(s) - static.sum()),
            n_outliers=int((~keep).sum()),
            force_noise_n=sigma_f,
            torque_noise_nm=sigma_t,
            autocorrelation=rho,
            dwell_quats_wxyz=dwell_quats,
            samples_per_dwell=float(keep.sum()) / max(len(dwell_quats), 1),
            iterations=iterations,
        )
        # Online updates may continue from the batch posterior (in information form: the
        # sandwich covariance is what the batch reports, not what updates start from).
        self._prior_prec = prior_prec
        self._start_online(theta, spd_inverse(post_prec), int(keep.sum()))
        self._batch = _BatchResult(cov, n_total, int(keep.sum()), diagnostics, used_mask)
        self._estimate = self._build_estimate()
        return self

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
            If any of them holds NaN or infinity.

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
        g_s = gravity_in_sensor(q, self.config.gravity_mps2)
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
        if self._batch is not None:
            cov, n_samples, n_used = self._batch.cov, self._batch.n_samples, self._batch.n_used
            diag: FitDiagnostics | None = self._batch.diagnostics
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


def _dwell_quaternions(
    quat_wxyz: NDArray[np.float64], labels: NDArray[np.int64]
) -> NDArray[np.float64]:
    """Mean orientation (w, x, y, z) of each dwell segment (k, 4)."""
    out = []
    for k in np.unique(labels[labels >= 0]):
        out.append(
            Rotation.from_quat(quat_wxyz[labels == k], scalar_first=True)
            .mean()
            .as_quat(scalar_first=True)
        )
    return np.asarray(out).reshape(-1, 4)
