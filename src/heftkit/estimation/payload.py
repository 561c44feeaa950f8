"""Joint Bayesian estimation of mass, COM and F/T sensor bias (the default estimator).

The static wrench is linear in θ = (m, m·c, b_f, b_τ) once the sensor orientation is known
(:mod:`heftkit.estimation.linear_model`), so with a Gaussian prior the posterior is exact.
This goes beyond the paper (Section III), which ignores the sensor offset: an untared
sensor's few newtons of bias would otherwise masquerade as mass and its tenths of N·m as COM.

Batch :meth:`JointPayloadEstimator.fit` runs the pipeline a real log needs: invalid rows
dropped, quasi-static samples kept, a robust start from per-dwell medians, gross errors
(kicks, spikes) rejected and widened in time, then an EM fit of a Student-t likelihood
with the noise levels re-estimated. :meth:`JointPayloadEstimator.update` is the online
form: one sample at a time, fixed noise levels, Student-t weights against the running
estimate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from heftkit.errors import InsufficientDataError, InvalidValueError, NotFittedError
from heftkit.estimation.config import PayloadConfig
from heftkit.estimation.linear_model import (
    N_PARAMS,
    channel_precision,
    com_from_params,
    design_matrices,
    parameter_names,
    spd_inverse,
)
from heftkit.estimation.observability import observability_warnings
from heftkit.estimation.result import PayloadEstimate
from heftkit.estimation.robust import (
    dilate_in_time,
    lag1_autocorrelation,
    quasi_static_mask,
    segments,
    sustained_disturbance_mask,
)
from heftkit.estimation.robust_fit import (
    em_student_t,
    robust_scale,
    sandwich_fit,
    segment_median_start,
)
from heftkit.estimation.samples import WrenchSamples, gravity_in_sensor

__all__ = ["FitDiagnostics", "JointPayloadEstimator"]


@dataclass(frozen=True)
class FitDiagnostics:
    """What the batch fit did with the samples."""

    n_invalid: int
    """Rows with a non-finite field."""
    n_moving: int
    """Valid rows taken while the wrist rotated."""
    n_outliers: int
    """Quasi-static rows rejected as gross errors (kicks, spikes)."""
    n_dwell: int
    """Number of quasi-static dwell segments."""
    force_noise_n: float
    """Estimated force noise σ_f, N."""
    torque_noise_nm: float
    """Estimated torque noise σ_τ, N·m."""
    autocorrelation: float
    """Lag-1 autocorrelation of the residuals (covariance inflated by (1+ρ)/(1−ρ))."""
    iterations: int
    """EM iterations run."""


class JointPayloadEstimator:
    """Bayesian linear regression of mass, COM and sensor bias from wrist F/T samples.

    Parameters
    ----------
    config
        Estimator configuration; ``config.bias == "none"`` drops the bias parameters.

    Attributes
    ----------
    theta_ : ndarray (p,)
        Posterior mean of θ (names in :attr:`parameter_names_`).
    theta_cov_ : ndarray (p, p)
        Posterior covariance of θ.
    estimate_ : PayloadEstimate
        Mass, COM, biases and their uncertainty.
    diagnostics_ : FitDiagnostics
        Batch fits only: rejection counts, noise levels.
    used_mask_ : ndarray of bool (n,)
        Batch fits only: the input samples that entered the fit.
    """

    def __init__(self, config: PayloadConfig | None = None) -> None:
        self.config = config or PayloadConfig()
        self.with_bias = self.config.bias == "estimate"
        self.parameter_names_ = parameter_names(self.with_bias)
        self._reset_online()

    def __getattr__(self, name: str) -> object:
        # Only reached when the attribute does not exist: a fitted one before fitting.
        if name.endswith("_") and not name.startswith("_"):
            raise NotFittedError(
                f"{type(self).__name__}.{name} is not available: call fit() or update() first"
            )
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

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

        Raises
        ------
        InsufficientDataError
            If no valid row, no quasi-static sample, or fewer usable samples than needed.
        """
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
        self.used_mask_ = np.zeros(n_total, dtype=bool)
        self.used_mask_[valid_idx[np.flatnonzero(static)[keep]]] = True
        self.diagnostics_ = FitDiagnostics(
            n_invalid=int(n_total - valid.sum()),
            n_moving=int(len(s) - static.sum()),
            n_outliers=int((~keep).sum()),
            n_dwell=int(labels.max() + 1),
            force_noise_n=sigma_f,
            torque_noise_nm=sigma_t,
            autocorrelation=rho,
            iterations=iterations,
        )
        dwell_quats = _dwell_quaternions(s.quat_world_sensor_wxyz[static][keep], labels[keep])
        self._store(
            theta,
            cov,
            prior_prec,
            n_samples=n_total,
            n_used=int(keep.sum()),
            extras={
                "rejected": {
                    "invalid": self.diagnostics_.n_invalid,
                    "moving": self.diagnostics_.n_moving,
                    "outlier": self.diagnostics_.n_outliers,
                },
                "noise": {
                    "force_std_n": sigma_f,
                    "torque_std_nm": sigma_t,
                    "lag1_autocorrelation": rho,
                },
                "dwell_quats_wxyz": dwell_quats.tolist(),
                "samples_per_dwell": float(keep.sum()) / max(len(dwell_quats), 1),
            },
        )
        # Online updates may continue from the batch posterior.
        self._prior_prec = prior_prec
        self._start_online(theta, spd_inverse(post_prec), int(keep.sum()))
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

    def update(
        self, force_n: ArrayLike, torque_nm: ArrayLike, quat_wxyz: ArrayLike
    ) -> JointPayloadEstimator:
        """Add one quasi-static sample (online use; ≈ 20 µs).

        Parameters
        ----------
        force_n, torque_nm
            The wrench (3,) each, sensor frame, N and N·m.
        quat_wxyz
            Sensor orientation in the world, unit quaternion (w, x, y, z) (4,).

        The update is the Kalman (covariance) form of the same Bayesian regression: with the
        innovation ``r = y − A θ`` and its covariance ``S = A P Aᵀ + R``, the Student-t
        weight ``w = (ν + 6)/(ν + Σ_k r_k²/S_kk)`` (the diagonal of S, to save a solve)
        scales the noise R/w, then
        ``K = P Aᵀ S_w⁻¹``, ``θ += K r``, ``P −= K A P``. The noise levels are the
        configured ones; the caller selects quasi-static samples.
        """
        y = np.empty(6)
        y[:3] = force_n
        y[3:] = torque_nm
        q = np.asarray(quat_wxyz, dtype=float)
        if q.shape != (4,) or not (np.isfinite(y).all() and np.isfinite(q).all()):
            raise InvalidValueError(
                f"update needs finite force (3,), torque (3,) and quaternion (4,), got "
                f"{np.round(y, 6).tolist()} and {np.asarray(quat_wxyz).tolist()}"
            )
        g_s = gravity_in_sensor(q, self.config.gravity_mps2)
        A = self._A_online
        gx, gy, gz = g_s
        A[0:3, 0] = g_s
        A[3, 2], A[3, 3] = gz, -gy
        A[4, 1], A[4, 3] = -gz, gx
        A[5, 1], A[5, 2] = gy, -gx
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
        self._online_dirty = True
        return self

    @property
    def n_updates_(self) -> int:
        """Samples absorbed so far (batch and online)."""
        return self._n_online

    def _finalise_online(self) -> None:
        if self._n_online == 0:
            raise NotFittedError("JointPayloadEstimator has no data: call fit() or update() first")
        self._store(
            self._theta_online,
            self._P_online,
            self._prior_prec,
            n_samples=self._n_online,
            n_used=self._n_online,
            extras={},
        )
        self._online_dirty = False

    # ------------------------------------------------------------------ results
    def _store(
        self,
        theta: NDArray[np.float64],
        cov: NDArray[np.float64],
        prior_prec: NDArray[np.float64],
        *,
        n_samples: int,
        n_used: int,
        extras: dict[str, object],
    ) -> None:
        cfg = self.config
        self.theta_ = theta
        self.theta_cov_ = 0.5 * (cov + cov.T)
        com, com_cov = com_from_params(theta, self.theta_cov_)
        prior_com_var = float(1.0 / prior_prec[1, 1]) / max(theta[0], 1e-9) ** 2
        warnings = observability_warnings(
            com_cov,
            prior_com_var,
            theta_cov=self.theta_cov_,
            prior_prec=prior_prec,
            with_bias=self.with_bias,
            ratio=cfg.poorly_observed_ratio,
            min_std_m=cfg.poorly_observed_std_m,
        )
        diag = getattr(self, "diagnostics_", None)
        if diag is not None and extras:
            if diag.n_outliers:
                warnings.append(
                    f"{diag.n_outliers} quasi-static samples rejected as gross errors "
                    "(kicks, spikes)"
                )
            if diag.n_invalid:
                warnings.append(f"{diag.n_invalid} rows with non-finite values skipped")
        extras = dict(extras)
        extras["posterior"] = {
            "parameter_names": list(self.parameter_names_),
            "mean": theta.tolist(),
            "cov": self.theta_cov_.tolist(),
        }
        self.estimate_ = PayloadEstimate(
            mass_kg=float(theta[0]),
            mass_std_kg=float(np.sqrt(self.theta_cov_[0, 0])),
            com_m=com,
            com_cov_m2=com_cov,
            force_bias_n=theta[4:7].copy() if self.with_bias else None,
            torque_bias_nm=theta[7:10].copy() if self.with_bias else None,
            n_samples=n_samples,
            n_used=n_used,
            n_rejected=n_samples - n_used,
            warnings=tuple(warnings),
            gravity_mps2=cfg.gravity_mps2,
            extras=extras,
        )

    def result(self) -> PayloadEstimate:
        """The current estimate (after ``fit`` and/or ``update``)."""
        if getattr(self, "_online_dirty", False):
            self._finalise_online()
        if not hasattr(self, "estimate_"):
            raise NotFittedError("JointPayloadEstimator has no data: call fit() or update() first")
        return self.estimate_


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
