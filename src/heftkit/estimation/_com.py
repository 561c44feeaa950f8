"""The paper's heteroscedastic COM model (Section III-A), with stochastic precision.

A single wrench gives the projection of the COM onto the plane orthogonal to gravity,
``μ_m = f × τ / ‖f‖²``, with a covariance that is small in that plane and large along
gravity (the direction the wrench cannot see):

    Σ_i = σ⊥² (I − ĝ ĝᵀ) + σ∥² ĝ ĝᵀ,          ĝ = f / ‖f‖.

Because every measurement has its own Σ_i, the Gaussian posterior is written in
information form (the paper's formula is the special case of equal Σ_i):

    Λ_n⁻¹ = Λ0⁻¹ + Σ_i λ_i Σ_i⁻¹,     μ_n = Λ_n (Λ0⁻¹ μ0 + Σ_i λ_i Σ_i⁻¹ μ_m,i).

Stochastic precision (the paper's footnote 1), on unless ``stochastic_precision=False``
(which gives the paper's formula exactly): each measurement carries a precision multiplier
λ_i ~ Gamma(ν/2, ν/2) (a Student-t likelihood), whose expectation given the in-plane
residual against the running estimate down-weights a disturbed measurement; and the
in-plane noise has a scale s with a discounted Gamma posterior (variance discounting, West &
Harrison, *Bayesian Forecasting and Dynamic Models*, 1997, §10.8) fed by the recent
squared residuals. The reported covariance therefore inflates while a kick perturbs the
object and settles once undisturbed data return (paper Fig. 4c). The along-gravity part
σ∥ is a fixed large value, as in the paper, and is not scaled.

Orientation clusters (on unless ``orientation_clusters=False``): a wrench's own force
direction is noisy, so each sample's plane is tilted a little at random, and summing
thousands of such planes (and thousands of σ∥ terms whose measurement along gravity is
always 0) would "learn" the along-gravity COM from noise. Measurements whose force
directions lie within ``direction_resolution_rad`` form one orientation: its plane is that
of its mean force f̄_c (μ_m,i = f̄_c × τ_i / ‖f̄_c‖², linear in τ so kept as sums and
re-projected as f̄_c improves) and its along-gravity term counts once. Information along
gravity then comes only from orientations that really differ.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit._validation import as_array
from heftkit.errors import InsufficientDataError, NotFittedError
from heftkit.estimation._config import HeteroscedasticCOMConfig

__all__ = ["HeteroscedasticCOMEstimator", "com_measurement"]


class _Cluster:
    """One orientation's sums and its current contribution to the posterior."""

    def __init__(self) -> None:
        self.sum_f = np.zeros(3)
        self.sum_ff = np.zeros((3, 3))
        self.sum_tau = np.zeros(3)
        self.sum_tt = np.zeros((3, 3))
        self.n = 0
        self.sum_w = 0.0
        self.sum_w_tau = np.zeros(3)


def com_measurement(force_n: ArrayLike, torque_nm: ArrayLike) -> NDArray[np.float64]:
    """``μ_m = f × τ / ‖f‖²`` (3,) or (n, 3): the COM projected onto the plane ⟂ f."""
    f = np.asarray(force_n, dtype=float)
    tau = np.asarray(torque_nm, dtype=float)
    return np.asarray(np.cross(f, tau) / np.sum(f * f, axis=-1, keepdims=True))


class HeteroscedasticCOMEstimator:
    """Online/batch COM estimator of the paper with per-measurement covariance.

    Attributes
    ----------
    com_m_ : ndarray (3,)
        Posterior mean μ_n, m.
    com_cov_m2_ : ndarray (3, 3)
        Posterior covariance including the estimated precision scale, m².
    n_ : int
        Measurements absorbed.
    history_ : list of (com (3,), cov (3, 3))
        The posterior after each update (for plots such as Fig. 4c) when
        ``keep_history`` is set.
    """

    def __init__(
        self, config: HeteroscedasticCOMConfig | None = None, *, keep_history: bool = False
    ) -> None:
        self.config = config or HeteroscedasticCOMConfig()
        self.keep_history = keep_history
        self.reset()

    def reset(self) -> HeteroscedasticCOMEstimator:
        """Forget all measurements."""
        cfg = self.config
        self._prior_prec = np.eye(3) / cfg.prior_std_m**2
        self._prior_vec = self._prior_prec @ np.asarray(cfg.prior_mean_m, dtype=float)
        self._info_perp = np.zeros((3, 3))
        self._vec_perp = np.zeros(3)
        self._info_par = np.zeros((3, 3))
        # Orientation clusters: Σf, Σw, Σwτ and the cluster's current contribution
        # (info ⟂, vec ⟂, info ∥) to the totals above.
        self._clusters: list[_Cluster] = []
        self._mean = np.asarray(cfg.prior_mean_m, dtype=float).copy()
        self._alpha = cfg.scale_prior_shape
        self._beta = cfg.scale_prior_shape  # E[scale] = 1 a priori: σ⊥ is right
        self.n_ = 0
        self.history_: list[tuple[NDArray[np.float64], NDArray[np.float64]]] = []
        self.weights_: list[float] = []
        return self

    def _precision(self) -> NDArray[np.float64]:
        if self.config.orientation_clusters:  # the scale is inside each cluster's variance
            return self._prior_prec + self._info_perp + self._info_par
        return self._prior_prec + self._info_perp / self.precision_scale_ + self._info_par

    def update(self, force_n: ArrayLike, torque_nm: ArrayLike) -> HeteroscedasticCOMEstimator:
        """Absorb one wrench (f (3,) N, τ (3,) N·m, sensor frame).

        A wrench with ``‖f‖ < min_force_n`` carries no COM information and is skipped.
        """
        f = as_array(force_n, (3,), "force_n")
        tau = as_array(torque_nm, (3,), "torque_nm")
        cfg = self.config
        f2 = float(f @ f)
        if f2 < cfg.min_force_n**2:
            return self
        cluster = self._cluster_of(f) if cfg.orientation_clusters else None
        f_ref = f if cluster is None else (cluster.sum_f + f) / (cluster.n + 1)
        f2_ref = float(f_ref @ f_ref)
        g_hat = f_ref / np.sqrt(f2_ref)
        mu_m = np.cross(f_ref, tau) / f2_ref
        P_par = np.outer(g_hat, g_hat)
        P_perp = np.eye(3) - P_par
        w = 1.0
        if cfg.stochastic_precision and self.n_ > 0:
            # In-plane residual against the running estimate, over its predictive variance.
            e = P_perp @ (mu_m - self._mean)
            scale = self.precision_scale_
            cov = np.linalg.inv(self._precision())
            pred_var = cfg.sigma_perp_m**2 * scale + float(np.trace(P_perp @ cov @ P_perp)) / 2.0
            d2 = float(e @ e) / pred_var
            w = (cfg.student_t_dof + 2.0) / (cfg.student_t_dof + d2)
            # Discounted Gamma posterior of the scale: recent disagreement inflates it.
            self._alpha = cfg.scale_discount * self._alpha + 1.0  # two in-plane dimensions
            # The residual over its full predictive variance, in units of the current scale,
            # so a mean that is merely uncertain (just after a rotation) does not count as noise.
            self._beta = cfg.scale_discount * self._beta + 0.5 * d2 * 2.0 * scale / 2.0
        if cluster is None:
            self._info_perp += w * P_perp / cfg.sigma_perp_m**2
            self._vec_perp += w * P_perp @ mu_m / cfg.sigma_perp_m**2
            self._info_par += w * P_par / cfg.sigma_par_m**2
        else:
            self._absorb(cluster, f, tau, w)
        scale = 1.0 if cluster is not None else self.precision_scale_
        self._mean = np.linalg.solve(self._precision(), self._prior_vec + self._vec_perp / scale)
        self.n_ += 1
        self.weights_.append(w)
        if self.keep_history:
            self.history_.append((self._mean.copy(), self.com_cov_m2_))
        return self

    def _cluster_of(self, f: NDArray[np.float64]) -> _Cluster:
        """The orientation cluster of force f (the nearest within the resolution, the most
        recent first), or a new, empty one."""
        f_hat = f / np.linalg.norm(f)
        cos_res = np.cos(self.config.direction_resolution_rad)
        best, best_cos = None, cos_res
        for c in reversed(self._clusters):
            cos = float(f_hat @ c.sum_f) / float(np.linalg.norm(c.sum_f))
            if cos >= best_cos:
                best, best_cos = c, cos
                if c is self._clusters[-1]:
                    break
        if best is None:
            best = _Cluster()
            self._clusters.append(best)
        return best

    def _absorb(
        self, c: _Cluster, f: NDArray[np.float64], tau: NDArray[np.float64], w: float
    ) -> None:
        """Add a weighted sample to its cluster and assemble the posterior again.

        Each cluster is one measurement ``μ_c = f̄_c × τ̄_w / ‖f̄_c‖²`` (τ̄_w the weighted mean
        torque) of the COM's projection onto its plane, with in-plane variance
        ``max(σ⊥² s, σ_τ²/‖f̄_c‖²) / Σw + σ_f² L² / (n ‖f̄_c‖²)``: the noise of the mean (the
        discounted scale, or the torque scatter σ_τ² pooled over clusters, whichever is
        larger), and the error of the plane itself: the mean force's direction and length
        are off by ~σ_f/(‖f̄‖√n), which moves the projection by that times the COM's
        distance L from the sensor origin, ``L² = ‖μ‖² + tr Λ`` (Λ the current posterior).
        σ_f² is pooled from the clusters' force scatter. The along-gravity σ∥ counts once.
        """
        cfg = self.config
        c.sum_f += f
        c.sum_ff += np.outer(f, f)
        c.sum_tau += tau
        c.sum_tt += np.outer(tau, tau)
        c.n += 1
        c.sum_w += w
        c.sum_w_tau += w * tau
        cov_prev = np.linalg.inv(self._precision())
        scatter = sum(
            float(np.trace(k.sum_ff - np.outer(k.sum_f, k.sum_f) / k.n)) for k in self._clusters
        )
        dof = sum(k.n - 1 for k in self._clusters)
        var_f = scatter / (3 * dof) if dof > 0 else 0.0
        scatter_t = sum(
            float(np.trace(k.sum_tt - np.outer(k.sum_tau, k.sum_tau) / k.n)) for k in self._clusters
        )
        var_t = scatter_t / (3 * dof) if dof > 0 else 0.0
        info_perp = np.zeros((3, 3))
        vec_perp = np.zeros(3)
        info_par = np.zeros((3, 3))
        scale = self.precision_scale_
        for k in self._clusters:
            f_bar = k.sum_f / k.n
            f2 = float(f_bar @ f_bar)
            g_hat = f_bar / np.sqrt(f2)
            P_par = np.outer(g_hat, g_hat)
            extent2 = float(self._mean @ self._mean) + float(np.trace(cov_prev))
            noise = max(cfg.sigma_perp_m**2 * scale, var_t / f2) / k.sum_w
            v = noise + var_f * extent2 / (k.n * f2)
            info_perp += (np.eye(3) - P_par) / v
            vec_perp += np.cross(f_bar, k.sum_w_tau / k.sum_w) / f2 / v
            info_par += P_par / cfg.sigma_par_m**2
        # Stored so that _precision() adds them unscaled (the scale is already inside v).
        self._info_perp, self._vec_perp, self._info_par = info_perp, vec_perp, info_par

    def fit(self, force_n: ArrayLike, torque_nm: ArrayLike) -> HeteroscedasticCOMEstimator:
        """Reset, then absorb wrenches f (n, 3), τ (n, 3) in order."""
        f = as_array(force_n, (None, 3), "force_n")
        tau = as_array(torque_nm, (f.shape[0], 3), "torque_nm")
        if f.shape[0] == 0:
            raise InsufficientDataError("HeteroscedasticCOMEstimator.fit needs at least one wrench")
        self.reset()
        for fi, ti in zip(f, tau, strict=True):
            self.update(fi, ti)
        return self

    def _check(self) -> None:
        if self.n_ == 0:
            raise NotFittedError("HeteroscedasticCOMEstimator has no data: call update() or fit()")

    @property
    def com_m_(self) -> NDArray[np.float64]:
        """Posterior mean COM (3,), m."""
        self._check()
        return self._mean.copy()

    @property
    def com_cov_m2_(self) -> NDArray[np.float64]:
        """Posterior covariance (3, 3), m², with the in-plane noise scaled by β/α."""
        self._check()
        cov = np.linalg.inv(self._precision())
        return np.asarray(0.5 * (cov + cov.T))

    @property
    def precision_scale_(self) -> float:
        """Current estimate β/α of the in-plane variance scale (1 = σ⊥ is right)."""
        if not self.config.stochastic_precision:
            return 1.0
        return self._beta / self._alpha
