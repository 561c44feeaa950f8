"""Reference estimators to compare the default joint model against.

* :class:`PaperPayloadEstimator`: the paper's Section III as published — the
  heteroscedastic COM model and the Normal-Gamma weight, no sensor bias.
* :class:`LeastSquaresPayloadEstimator`: plain ordinary least squares of the linear static
  model with bias on every finite row, no sample selection and no robustness.
"""

from __future__ import annotations

import numpy as np

from heftkit.errors import InsufficientDataError
from heftkit.estimation.com import HeteroscedasticCOMEstimator
from heftkit.estimation.config import HeteroscedasticCOMConfig, NormalGammaConfig
from heftkit.estimation.linear_model import com_from_params, design_matrices
from heftkit.estimation.result import STANDARD_GRAVITY_MPS2, PayloadEstimate
from heftkit.estimation.samples import WrenchSamples
from heftkit.estimation.weight import NormalGammaWeightEstimator

__all__ = ["LeastSquaresPayloadEstimator", "PaperPayloadEstimator"]


class PaperPayloadEstimator:
    """The paper's COM and weight models applied to the given (already selected) samples."""

    def __init__(
        self,
        com_config: HeteroscedasticCOMConfig | None = None,
        weight_config: NormalGammaConfig | None = None,
    ) -> None:
        self.com = HeteroscedasticCOMEstimator(com_config)
        self.weight = NormalGammaWeightEstimator(weight_config)

    def fit(self, samples: WrenchSamples) -> PaperPayloadEstimator:
        """Fit both models on the finite rows of ``samples``."""
        s = samples.subset(samples.valid_mask)
        if len(s) == 0:
            raise InsufficientDataError("PaperPayloadEstimator.fit: no finite sample")
        self.com.fit(s.force_n, s.torque_nm)
        self.weight.fit(s.force_n)
        self.estimate_ = PayloadEstimate(
            mass_kg=self.weight.mass_kg_,
            mass_std_kg=self.weight.mass_std_kg_,
            com_m=self.com.com_m_,
            com_cov_m2=self.com.com_cov_m2_,
            n_samples=len(samples),
            n_used=len(s),
            n_rejected=len(samples) - len(s),
            gravity_mps2=self.weight.config.gravity_mps2,
        )
        return self


class LeastSquaresPayloadEstimator:
    """Ordinary least squares of (m, m·c, b_f, b_τ) on every finite row."""

    def __init__(self, gravity_mps2: float = STANDARD_GRAVITY_MPS2) -> None:
        self.gravity_mps2 = gravity_mps2

    def fit(self, samples: WrenchSamples) -> LeastSquaresPayloadEstimator:
        """Fit; the covariance is s² (AᵀA)⁻¹ with one pooled residual variance s²."""
        s = samples.subset(samples.valid_mask)
        if len(s) < 2:
            raise InsufficientDataError(f"least squares needs >= 2 finite samples, got {len(s)}")
        A = design_matrices(self.gravity_mps2 * s.gravity_unit_sensor(), True).reshape(-1, 10)
        y = np.hstack([s.force_n, s.torque_nm]).ravel()
        theta, *_ = np.linalg.lstsq(A, y, rcond=None)
        r = y - A @ theta
        dof = max(y.shape[0] - 10, 1)
        cov = float(r @ r) / dof * np.linalg.pinv(A.T @ A)
        com, com_cov = com_from_params(theta, cov)
        self.theta_ = theta
        self.estimate_ = PayloadEstimate(
            mass_kg=float(theta[0]),
            mass_std_kg=float(np.sqrt(cov[0, 0])),
            com_m=com,
            com_cov_m2=com_cov,
            force_bias_n=np.asarray(theta[4:7], dtype=np.float64),
            torque_bias_nm=np.asarray(theta[7:10], dtype=np.float64),
            n_samples=len(samples),
            n_used=len(s),
            n_rejected=len(samples) - len(s),
            gravity_mps2=self.gravity_mps2,
        )
        return self
