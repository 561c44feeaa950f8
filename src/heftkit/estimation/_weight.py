"""The paper's Normal-Gamma weight model (Section III-B).

Weight samples ω_i = ‖f_i‖ are Gaussian with unknown mean μ and precision λ, with the
conjugate prior NG(μ0, κ0, α0, β0) (Murphy, *Conjugate Bayesian analysis of the Gaussian
distribution*, 2007, §3). After n samples with mean ω̄:

    μ_n = (κ0 μ0 + n ω̄)/(κ0 + n),   κ_n = κ0 + n,   α_n = α0 + n/2,
    β_n = β0 + ½ Σ (ω_i − ω̄)² + κ0 n (ω̄ − μ0)² / (2 (κ0 + n))

(the paper prints m_i for ω_i in β_n). The marginal of μ is a Student-t with 2α_n degrees
of freedom, location μ_n and squared scale β_n/(α_n κ_n); its standard deviation is what
we report. Updates are online (Welford's running sums), so ``update`` is O(1).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from heftkit._validation import as_array
from heftkit.errors import InsufficientDataError, InvalidValueError, NotFittedError
from heftkit.estimation._config import NormalGammaConfig

__all__ = ["NormalGammaWeightEstimator"]


class NormalGammaWeightEstimator:
    """Normal-Gamma posterior of the weight from force norms.

    Attributes
    ----------
    mu_n_, kappa_n_, alpha_n_, beta_n_ : float
        Posterior hyper-parameters (N, 1, 1, N²).
    weight_n_, weight_std_n_ : float
        Posterior mean and Student-t marginal std of the weight, N.
    mass_kg_, mass_std_kg_ : float
        The same divided by gravity, kg.
    """

    def __init__(self, config: NormalGammaConfig | None = None) -> None:
        self.config = config or NormalGammaConfig()
        self.reset()

    def reset(self) -> NormalGammaWeightEstimator:
        """Forget all samples."""
        self.n_ = 0
        self._mean = 0.0
        self._m2 = 0.0
        return self

    def update_weight(self, weight_n: float) -> NormalGammaWeightEstimator:
        """Absorb one weight sample ω (N)."""
        w = float(weight_n)
        if not np.isfinite(w):
            raise InvalidValueError(f"weight sample must be finite, got {weight_n!r}")
        self.n_ += 1
        delta = w - self._mean
        self._mean += delta / self.n_
        self._m2 += delta * (w - self._mean)
        return self

    def update(self, force_n: ArrayLike) -> NormalGammaWeightEstimator:
        """Absorb one force sample f (3,), N: ω = ‖f‖."""
        return self.update_weight(float(np.linalg.norm(as_array(force_n, (3,), "force_n"))))

    def fit(self, force_n: ArrayLike) -> NormalGammaWeightEstimator:
        """Reset, then absorb forces (n, 3)."""
        f = as_array(force_n, (None, 3), "force_n")
        if f.shape[0] == 0:
            raise InsufficientDataError("NormalGammaWeightEstimator.fit needs at least one force")
        w = np.linalg.norm(f, axis=1)
        self.n_ = int(w.shape[0])
        self._mean = float(w.mean())
        self._m2 = float(((w - self._mean) ** 2).sum())
        return self

    def _check(self) -> None:
        if self.n_ == 0:
            raise NotFittedError("NormalGammaWeightEstimator has no data: call update() or fit()")

    @property
    def mu_n_(self) -> float:
        self._check()
        c = self.config
        return (c.kappa0 * c.mu0_n + self.n_ * self._mean) / (c.kappa0 + self.n_)

    @property
    def kappa_n_(self) -> float:
        self._check()
        return self.config.kappa0 + self.n_

    @property
    def alpha_n_(self) -> float:
        self._check()
        return self.config.alpha0 + self.n_ / 2.0

    @property
    def beta_n_(self) -> float:
        self._check()
        c = self.config
        return (
            c.beta0_n2
            + 0.5 * self._m2
            + c.kappa0 * self.n_ * (self._mean - c.mu0_n) ** 2 / (2.0 * (c.kappa0 + self.n_))
        )

    @property
    def weight_n_(self) -> float:
        """Posterior mean weight μ_n, N."""
        return self.mu_n_

    @property
    def weight_std_n_(self) -> float:
        """Std of the Student-t marginal of μ (needs α_n > 1), N."""
        a, b, k = self.alpha_n_, self.beta_n_, self.kappa_n_
        if a <= 1.0:
            return float("inf")
        return float(np.sqrt(b / (k * (a - 1.0))))

    @property
    def noise_std_n_(self) -> float:
        """Posterior mean estimate of the per-sample weight noise, sqrt(β_n/α_n), N."""
        return float(np.sqrt(self.beta_n_ / self.alpha_n_))

    @property
    def mass_kg_(self) -> float:
        """Posterior mean mass, kg."""
        return self.weight_n_ / self.config.gravity_mps2

    @property
    def mass_std_kg_(self) -> float:
        """Std of the mass, kg."""
        return self.weight_std_n_ / self.config.gravity_mps2
