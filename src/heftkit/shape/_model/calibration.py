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
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["evidence_variance_scale"]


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
