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
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["evidence_variance_scale", "loo_variance_scale"]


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


def loo_variance_scale(
    alpha: NDArray[np.float64], inv_L: NDArray[np.float64], groups: NDArray[np.intp]
) -> float:
    """The leave-one-touch-out scale: mean over touches of α_Bᵀ ([K⁻¹]_BB)⁻¹ α_B / |B|.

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
    float
        ĉ_LOO (dimensionless, > 0); 1.0 without any touch rows.
    """
    total, rows = 0.0, 0
    for g in np.unique(groups[groups >= 0]):
        B = np.flatnonzero(groups == g)
        cols = inv_L[:, B]
        block = cols.T @ cols  # [K⁻¹]_BB
        total += float(alpha[B] @ np.linalg.solve(block, alpha[B]))
        rows += B.size
    if rows == 0:
        return 1.0
    scale = total / rows
    return scale if scale > 0.0 and np.isfinite(scale) else 1.0
