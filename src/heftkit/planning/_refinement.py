"""The dynamic particle set: cross-entropy refinement of candidate support points.

The paper keeps a fixed particle set and names moving it as future work. Here the set is
refined with the cross-entropy method (Rubinstein; de Boer, Kroese, Mannor & Rubinstein, "A
tutorial on the cross-entropy method", Ann. Oper. Res. 134, 2005) using a non-parametric
sampling family: each iteration keeps the elite fraction of all particles evaluated so far,
draws parents among the elites by low-variance resampling on their heuristic, and moves each
parent by an isotropic Gaussian step whose scale shrinks geometrically. A move may be
snapped back onto the GPIS mean surface with one Newton step linearised at the parent
(``μ(x) ≈ μ_p + ∇μ_pᵀ(x − x_p)``), which costs no extra surface evaluation.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit._validation import as_array
from heftkit.errors import InsufficientDataError
from heftkit.planning._resampling import low_variance_resample

__all__ = ["elite_indices", "propose_moves"]

Array = NDArray[np.float64]


def elite_indices(
    scores: ArrayLike, fraction: float, valid: ArrayLike | None = None
) -> NDArray[np.intp]:
    """Indices of the best ``⌈fraction · n_valid⌉`` particles by ``scores`` (n,), best first."""
    s = as_array(scores, (None,), "scores")
    ok = np.ones(len(s), dtype=bool) if valid is None else np.asarray(valid, dtype=bool)
    candidates = np.flatnonzero(ok)
    if len(candidates) == 0:
        raise InsufficientDataError("no valid particle to refine")
    k = max(1, int(np.ceil(fraction * len(candidates))))
    order = np.argsort(-s[candidates], kind="stable")[:k]
    return candidates[order].astype(np.intp)


def propose_moves(
    points_m: ArrayLike,
    mean: ArrayLike,
    grad: ArrayLike,
    weights: ArrayLike,
    n_out: int,
    scale_m: float,
    rng: np.random.Generator,
    *,
    snap: bool = True,
    max_snap_m: float = 0.05,
    min_gradient: float = 1e-9,
) -> Array:
    """New particles (n_out, 3) drawn around weighted parents.

    Parameters
    ----------
    points_m
        Parent particles (k, 3), m.
    mean, grad
        GPIS mean (k,) and gradient (k, 3) at the parents.
    weights
        Non-negative parent weights (k,) (their heuristics).
    n_out
        Number of new particles.
    scale_m
        Standard deviation of the Gaussian step, m.
    rng
        Random generator.
    snap
        Apply the linearised Newton step onto ``μ = 0``.
    max_snap_m
        Longest snap step, m.
    min_gradient
        Parents with ``‖∇μ‖`` below this are not snapped.
    """
    x = as_array(points_m, (None, 3), "points_m")
    mu = as_array(mean, (len(x),), "mean")
    g = as_array(grad, (len(x), 3), "grad")
    parents = low_variance_resample(weights, n_out, rng)
    step = rng.normal(0.0, scale_m, size=(n_out, 3))
    new = x[parents] + step
    if snap:
        gp = g[parents]
        g2 = np.einsum("ij,ij->i", gp, gp)
        ok = g2 >= min_gradient**2
        mu_lin = mu[parents] + np.einsum("ij,ij->i", gp, step)
        delta = np.zeros_like(new)
        delta[ok] = (mu_lin[ok] / g2[ok])[:, None] * gp[ok]
        length = np.linalg.norm(delta, axis=1)
        too_long = length > max_snap_m
        delta[too_long] *= (max_snap_m / length[too_long])[:, None]
        new = new - delta
    return new
