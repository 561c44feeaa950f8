"""Payload hypotheses: the COM and weight posterior as weighted points for expected wrench norms.

The posterior of (COM, mass) from :class:`heftkit.estimation.PayloadEstimate` is
Gaussian with the COM covariance ``Λ`` (3, 3) and the mass variance, taken independent. Its
push-forward through the (non-linear) wrench norms is approximated either by the unscented
transform (Julier & Uhlmann, "A new extension of the Kalman filter to nonlinear systems",
1997: 2n+1 sigma points for n = 4) or by Monte Carlo draws.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from heftkit._validation import as_array
from heftkit.errors import InvalidValueError
from heftkit.estimation import PayloadEstimate
from heftkit.planning._config import UncertaintyConfig

__all__ = ["PayloadHypotheses", "payload_hypotheses"]

Array = NDArray[np.float64]

#: Dimension of the propagated state (COM x, y, z and mass).
_STATE_DIM = 4


@dataclass(frozen=True)
class PayloadHypotheses:
    """Weighted (mass, COM) hypotheses whose weighted mean is the posterior mean."""

    masses_kg: Array
    """Masses (k,), kg, each ≥ 0."""
    coms_m: Array
    """COMs (k, 3) in the EE1 frame, m."""
    weights: Array
    """Non-negative weights (k,) summing to 1."""

    def __post_init__(self) -> None:
        m = as_array(self.masses_kg, (None,), "masses_kg")
        c = as_array(self.coms_m, (len(m), 3), "coms_m")
        w = as_array(self.weights, (len(m),), "weights")
        if len(m) == 0 or np.any(w < 0) or not np.isclose(w.sum(), 1.0):
            raise InvalidValueError(f"weights must be non-negative and sum to 1, got {w}")
        if np.any(m < 0):
            raise InvalidValueError(f"masses_kg must be >= 0, got {m}")
        object.__setattr__(self, "masses_kg", m)
        object.__setattr__(self, "coms_m", c)
        object.__setattr__(self, "weights", w)

    def __len__(self) -> int:
        return len(self.masses_kg)


def _sqrt_psd(cov: Array) -> Array:
    """A matrix square root ``S`` with ``S Sᵀ = cov`` for a symmetric PSD ``cov`` (eigh)."""
    vals, vecs = np.linalg.eigh(0.5 * (cov + cov.T))
    if np.any(vals < -1e-12 * max(1.0, float(np.max(np.abs(vals))))):
        raise InvalidValueError(f"covariance is not positive semi-definite: eigenvalues {vals}")
    return np.asarray(vecs * np.sqrt(np.clip(vals, 0.0, None)), dtype=np.float64)


def payload_hypotheses(
    estimate: PayloadEstimate,
    config: UncertaintyConfig | None = None,
    rng: np.random.Generator | None = None,
) -> PayloadHypotheses:
    """Weighted (mass, COM) hypotheses of the estimate's posterior.

    Parameters
    ----------
    estimate
        Payload posterior (mass mean/std in kg, COM mean (3,) and covariance (3, 3) in EE1).
    config
        Propagation mode; default :class:`UncertaintyConfig`.
    rng
        Random generator for ``mode == "samples"`` (default: seeded with 0).

    Returns
    -------
    PayloadHypotheses
        One hypothesis (the mean) for ``"none"``; 9 sigma points with weights
        ``κ/(n+κ)`` and ``1/(2(n+κ))`` for ``"unscented"``; equal-weight draws for
        ``"samples"``. Masses below zero (a very uncertain weight) are clipped to 0.
    """
    cfg = config or UncertaintyConfig()
    mean = np.concatenate([estimate.com_m, [estimate.mass_kg]])
    cov = np.zeros((_STATE_DIM, _STATE_DIM))
    cov[:3, :3] = estimate.com_cov_m2
    cov[3, 3] = estimate.mass_std_kg**2
    if cfg.mode == "none":
        points = mean[None, :]
        weights = np.ones(1)
    elif cfg.mode == "unscented":
        n = _STATE_DIM
        spread = _sqrt_psd((n + cfg.kappa) * cov)
        points = np.vstack([mean, mean + spread.T, mean - spread.T])
        weights = np.full(2 * n + 1, 1.0 / (2.0 * (n + cfg.kappa)))
        weights[0] = cfg.kappa / (n + cfg.kappa)
    else:
        gen = rng if rng is not None else np.random.default_rng(0)
        draws = gen.standard_normal((cfg.n_samples, _STATE_DIM))
        points = mean[None, :] + draws @ _sqrt_psd(cov).T
        weights = np.full(cfg.n_samples, 1.0 / cfg.n_samples)
    return PayloadHypotheses(
        masses_kg=np.clip(points[:, 3], 0.0, None), coms_m=points[:, :3], weights=weights
    )
