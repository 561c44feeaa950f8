"""The evidence (maximum-likelihood) scale of the GP's variance.

Multiplying the kernel *and* every noise variance by one factor c leaves the posterior mean
unchanged and multiplies the posterior variance by c. The marginal likelihood of the training
rows under that scaled model, ``−½ rᵀ(cK)⁻¹r − ½ log|cK| + const`` (K the kernel matrix plus
noise, r the targets minus the prior mean), is largest at

    ĉ = rᵀ K⁻¹ r / n = ‖z‖² / n,     z = L⁻¹ r,

which the posterior already keeps, so the per-object amplitude costs O(n). With
``GPISConfig.variance_scale = "evidence"`` the GPIS reports ``ĉ σ²`` (issue 13: the paper's
fixed amplitude makes σ too small on objects with thin members: 62-75 % of true-surface points
in the 2σ band, 83-91 % with ĉ; docs/benchmarks-shape.md).

With ``"loo"`` the scale is instead the leave-one-touch-out cross-validation choice
(Sundararajan & Keerthi 2001; Bachoc 2013 shows cross-validation is the more robust of the two
when the kernel is misspecified, as the thin-plate kernel is on thin members). Leaving the rows
B of one touch out (its point, normal and tangent rows together: leaving a single row out would
be predicted by its own touch's other rows), the GP predicts them with residual
``([K⁻¹]_BB)⁻¹ α_B`` and covariance ``c ([K⁻¹]_BB)⁻¹`` (α = K⁻¹ r), so the pseudo
log-likelihood over touches is largest at

    ĉ_LOO = Σ_B α_Bᵀ ([K⁻¹]_BB)⁻¹ α_B / Σ_B |B|,     [K⁻¹]_BB = (L⁻¹)_{:,B}ᵀ (L⁻¹)_{:,B},

O(n² |B|) per touch from the kept ``L⁻¹``.

ĉ_LOO matches the *mean* of the left-out rows' squared standardised residuals
``z_i² = e_i² / C_ii`` (e = ([K⁻¹]_BB)⁻¹ α_B, C = ([K⁻¹]_BB)⁻¹). On thin members with few
touches they are heavy-tailed: a touch of a member no other touch saw is predicted badly and
most others well, so the mean is met while the tails are not, and 2σ bands hold too few
true-surface points (session 7, docs/benchmarks-shape.md). With
``GPISConfig.variance_quantile = q`` the scale is instead the least c >= ĉ_LOO under which a
share q of the left-out rows lie in their central q band, ``z_i² <= c χ²₁(q)``:

    ĉ_q = max(ĉ_LOO, Q_q(z²) / χ²₁(q)),     χ²₁(q) = Φ⁻¹((1 + q)/2)²,

a cross-validated (split-conformal-like) calibration of the one amplitude, O(n) more.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.special import ndtri

__all__ = [
    "evidence_variance_scale",
    "loo_quantile_variance_scale",
    "loo_residuals",
    "loo_variance_scale",
]


def evidence_variance_scale(z: NDArray[np.float64]) -> float:
    """The maximum-likelihood common scale ĉ = ‖z‖²/n of kernel and noise.

    Parameters
    ----------
    z : ndarray, shape (n,)
        Whitened residuals ``L⁻¹ (y − m(X))`` of the n training rows.

    Returns
    -------
    float
        ĉ (dimensionless, > 0); 1.0 for an empty z.
    """
    n = int(z.shape[0])
    if n == 0:
        return 1.0
    scale = float(z @ z) / n
    # An exactly interpolated zero residual would give 0 and a zero σ: keep the model's.
    return scale if scale > 0.0 else 1.0


def loo_residuals(
    alpha: NDArray[np.float64], inv_L: NDArray[np.float64], groups: NDArray[np.intp]
) -> tuple[NDArray[np.float64], float]:
    """Leave-one-touch-out standardised residuals and the pooled quadratic form.

    Parameters
    ----------
    alpha : ndarray, shape (n,)
        ``K⁻¹ (y − m(X))`` of the n training rows.
    inv_L : ndarray, shape (n, n)
        ``L⁻¹``, the inverse of the lower Cholesky factor of K (so ``K⁻¹ = L⁻ᵀ L⁻¹``).
    groups : ndarray of int, shape (n,)
        The touch each row belongs to; rows with a negative id (boundary, free space) are
        never left out.

    Returns
    -------
    z2 : ndarray, shape (r,)
        ``e_i² / C_ii`` of the r rows that belong to a touch (touch by touch), where e and C
        are the residual and covariance of the touch's rows predicted without them
        (dimensionless).
    total : float
        ``Σ_B α_Bᵀ ([K⁻¹]_BB)⁻¹ α_B = Σ_B eᵀ C⁻¹ e`` over the touches.
    """
    total, z2 = 0.0, []
    for g in np.unique(groups[groups >= 0]):
        B = np.flatnonzero(groups == g)
        cols = inv_L[:, B]
        block = cols.T @ cols  # [K⁻¹]_BB
        resid = np.linalg.solve(block, alpha[B])  # e = ([K⁻¹]_BB)⁻¹ α_B
        cov_diag = np.diag(np.linalg.inv(block))  # C_ii
        total += float(alpha[B] @ resid)
        z2.append(resid**2 / cov_diag)
    out = np.concatenate(z2) if z2 else np.zeros(0)
    return out, total


def loo_variance_scale(
    alpha: NDArray[np.float64], inv_L: NDArray[np.float64], groups: NDArray[np.intp]
) -> float:
    """The leave-one-touch-out scale: mean over touches of α_Bᵀ ([K⁻¹]_BB)⁻¹ α_B / |B|.

    Parameters
    ----------
    alpha, inv_L, groups
        As :func:`loo_residuals`: α (n,), ``L⁻¹`` (n, n), the touch id of each row (n,).

    Returns
    -------
    float
        ĉ_LOO (dimensionless, > 0); 1.0 without any touch rows.
    """
    z2, total = loo_residuals(alpha, inv_L, groups)
    return _positive(total / z2.size if z2.size else 1.0)


def loo_quantile_variance_scale(
    alpha: NDArray[np.float64],
    inv_L: NDArray[np.float64],
    groups: NDArray[np.intp],
    level: float,
) -> float:
    """The least scale >= ĉ_LOO that puts a share ``level`` of the left-out rows in their
    central ``level`` band: ``max(ĉ_LOO, Q_level(z²) / χ²₁(level))``.

    Parameters
    ----------
    alpha, inv_L, groups
        As :func:`loo_residuals`.
    level : float
        The share q in (0, 1) (``GPISConfig.variance_quantile``).

    Returns
    -------
    float
        ĉ_q (dimensionless, > 0); 1.0 without any touch rows.
    """
    z2, total = loo_residuals(alpha, inv_L, groups)
    if z2.size == 0:
        return 1.0
    chi2 = float(ndtri(0.5 * (1.0 + level))) ** 2  # χ²₁ quantile at `level`
    return _positive(max(total / z2.size, float(np.quantile(z2, level)) / chi2))


def _positive(scale: float) -> float:
    """``scale`` if finite and > 0, else 1.0 (an exactly interpolated zero residual would
    give a zero σ: keep the model's)."""
    return scale if scale > 0.0 and np.isfinite(scale) else 1.0
