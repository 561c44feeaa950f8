"""Low-variance (systematic) resampling with replacement (paper Sec. V-D).

Thrun, Burgard & Fox, *Probabilistic Robotics*, 2005, Table 4.4: one random offset
``r ~ U(0, 1/M)``, then the M equally spaced pointers ``r + (m − 1)/M`` walk the cumulative
weights. Each particle is drawn ``⌊M wᵢ⌋`` or ``⌈M wᵢ⌉`` times, so the multiplicity follows
the weight with the smallest possible spread.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit._validation import as_array
from heftkit.errors import InvalidValueError

__all__ = ["low_variance_resample"]


def low_variance_resample(
    weights: ArrayLike, n_out: int | None = None, rng: np.random.Generator | None = None
) -> NDArray[np.intp]:
    """Indices (n_out,) drawn with replacement in proportion to ``weights`` (n,).

    Parameters
    ----------
    weights
        Non-negative, finite weights (n,), not all zero; they need not sum to 1.
    n_out
        Number of draws, default ``n``.
    rng
        Random generator for the single offset (default: seeded with 0).

    Raises
    ------
    InvalidValueError
        If a weight is negative or non-finite, all are zero, or ``n_out < 1``.
    """
    w = as_array(weights, (None,), "weights")
    if len(w) == 0 or np.any(w < 0) or not np.any(w > 0):
        raise InvalidValueError("weights must be non-negative and not all zero")
    m = len(w) if n_out is None else int(n_out)
    if m < 1:
        raise InvalidValueError(f"n_out must be >= 1, got {n_out!r}")
    gen = rng if rng is not None else np.random.default_rng(0)
    cumulative = np.cumsum(w / w.sum())
    pointers = gen.uniform(0.0, 1.0 / m) + np.arange(m) / m
    idx = np.searchsorted(cumulative, pointers, side="right")
    return np.minimum(idx, len(w) - 1).astype(np.intp)
