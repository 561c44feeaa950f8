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
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit._validation import as_array
from heftkit.errors import InsufficientDataError, NotFittedError
from heftkit.estimation._config import HeteroscedasticCOMConfig

__all__ = ["HeteroscedasticCOMEstimator", "com_measurement"]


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
        self._mean = np.asarray(cfg.prior_mean_m, dtype=float).copy()
        self._alpha = cfg.scale_prior_shape
        self._beta = cfg.scale_prior_shape  # E[scale] = 1 a priori: σ⊥ is right
        self.n_ = 0
        self.history_: list[tuple[NDArray[np.float64], NDArray[np.float64]]] = []
        self.weights_: list[float] = []
        return self

    def _precision(self) -> NDArray[np.float64]:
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
        g_hat = f / np.sqrt(f2)
        mu_m = np.cross(f, tau) / f2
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
        self._info_perp += w * P_perp / cfg.sigma_perp_m**2
        self._vec_perp += w * P_perp @ mu_m / cfg.sigma_perp_m**2
        self._info_par += w * P_par / cfg.sigma_par_m**2
        scale = self.precision_scale_
        self._mean = np.linalg.solve(self._precision(), self._prior_vec + self._vec_perp / scale)
        self.n_ += 1
        self.weights_.append(w)
        if self.keep_history:
            self.history_.append((self._mean.copy(), self.com_cov_m2_))
        return self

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
