"""Reference estimators to compare the default joint model against.

* :class:`PaperPayloadEstimator`: the paper's Section III as published — the
  heteroscedastic COM model and the Normal-Gamma weight, no sensor bias.
* :class:`LeastSquaresPayloadEstimator`: plain ordinary least squares of the linear static
  model with bias on every finite row, no sample selection and no robustness.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from heftkit._validation import check_positive
from heftkit.errors import InsufficientDataError
from heftkit.estimation._com import HeteroscedasticCOMEstimator
from heftkit.estimation._config import HeteroscedasticCOMConfig, NormalGammaConfig
from heftkit.estimation._fitted import require_fitted
from heftkit.estimation._linear_model import com_from_params, design_matrices
from heftkit.estimation._result import STANDARD_GRAVITY_MPS2, PayloadEstimate
from heftkit.estimation._samples import WrenchSamples, require_samples
from heftkit.estimation._weight import NormalGammaWeightEstimator

__all__ = ["LeastSquaresPayloadEstimator", "PaperPayloadEstimator"]


class PaperPayloadEstimator:
    """The paper's COM and weight models applied to the given (already selected) samples.

    No sample selection, no sensor bias: feed it quasi-static samples of a tared sensor
    (the accuracy benchmark feeds it the samples the joint model kept).

    Parameters
    ----------
    com_config, weight_config
        Configuration of the two component models.

    Attributes
    ----------
    com : HeteroscedasticCOMEstimator
        The COM model (Section III-A); fitted by :meth:`fit`.
    weight : NormalGammaWeightEstimator
        The weight model (Section III-B); fitted by :meth:`fit`.
    estimate_ : PayloadEstimate
        Mass, COM and their uncertainty (no bias, no θ posterior); reading it before
        :meth:`fit` raises :class:`~heftkit.errors.NotFittedError`.
    """

    def __init__(
        self,
        com_config: HeteroscedasticCOMConfig | None = None,
        weight_config: NormalGammaConfig | None = None,
    ) -> None:
        self.com = HeteroscedasticCOMEstimator(com_config)
        self.weight = NormalGammaWeightEstimator(weight_config)
        self._estimate: PayloadEstimate | None = None

    @property
    def estimate_(self) -> PayloadEstimate:
        """The estimate of the last :meth:`fit`."""
        return require_fitted(self._estimate, self, "estimate_")

    def fit(self, samples: WrenchSamples) -> PaperPayloadEstimator:
        """Fit both models on the finite rows of ``samples``.

        Parameters
        ----------
        samples
            Quasi-static samples (n rows); rows holding NaN are skipped and counted.

        Returns
        -------
        PaperPayloadEstimator
            ``self``, with ``estimate_`` set.

        Raises
        ------
        InvalidValueError
            If ``samples`` is not a :class:`WrenchSamples`.
        InsufficientDataError
            If no finite row, or no row with enough force to carry COM information
            (``com_config.min_force_n``).
        """
        require_samples(samples, "PaperPayloadEstimator.fit")
        self._estimate = None
        s = samples.subset(samples.valid_mask)
        if len(s) == 0:
            raise InsufficientDataError("PaperPayloadEstimator.fit: no finite sample")
        self.com.fit(s.force_n, s.torque_nm)
        if self.com.n_ == 0:
            raise InsufficientDataError(
                f"PaperPayloadEstimator.fit: no sample has a force of at least "
                f"{self.com.config.min_force_n} N (min_force_n), so none carries COM information"
            )
        self.weight.fit(s.force_n)
        self._estimate = PayloadEstimate(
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
    """Ordinary least squares of θ = (m, m·c, b_f, b_τ) on every finite row.

    Parameters
    ----------
    gravity_mps2
        Magnitude of gravity, m/s² (world gravity along −z).

    Attributes
    ----------
    theta_ : ndarray (10,)
        Least-squares θ.
    theta_cov_ : ndarray (10, 10)
        Its covariance ``s² (AᵀA)⁻¹`` with one pooled residual variance s².
    estimate_ : PayloadEstimate
        Mass, COM, biases and their uncertainty.

    Reading any of them before :meth:`fit` raises :class:`~heftkit.errors.NotFittedError`.
    """

    def __init__(self, gravity_mps2: float = STANDARD_GRAVITY_MPS2) -> None:
        check_positive(gravity_mps2, "gravity_mps2")
        self.gravity_mps2 = gravity_mps2
        self._fitted: tuple[NDArray[np.float64], NDArray[np.float64], PayloadEstimate] | None = None

    @property
    def theta_(self) -> NDArray[np.float64]:
        """Least-squares θ (10,)."""
        return require_fitted(self._fitted, self, "theta_")[0].copy()

    @property
    def theta_cov_(self) -> NDArray[np.float64]:
        """Covariance of θ (10, 10)."""
        return require_fitted(self._fitted, self, "theta_cov_")[1].copy()

    @property
    def estimate_(self) -> PayloadEstimate:
        """The estimate of the last :meth:`fit`."""
        return require_fitted(self._fitted, self, "estimate_")[2]

    def fit(self, samples: WrenchSamples) -> LeastSquaresPayloadEstimator:
        """Fit; the covariance is s² (AᵀA)⁻¹ with one pooled residual variance s².

        Parameters
        ----------
        samples
            The log (n rows); every finite row enters, moving or not.

        Returns
        -------
        LeastSquaresPayloadEstimator
            ``self``, with ``theta_``, ``theta_cov_`` and ``estimate_`` set.

        Raises
        ------
        InvalidValueError
            If ``samples`` is not a :class:`WrenchSamples`.
        InsufficientDataError
            If fewer than two rows are finite.
        """
        require_samples(samples, "LeastSquaresPayloadEstimator.fit")
        self._fitted = None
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
        estimate = PayloadEstimate(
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
        self._fitted = (np.asarray(theta, dtype=np.float64), np.asarray(cov), estimate)
        return self
