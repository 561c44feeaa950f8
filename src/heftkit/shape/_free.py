"""Free-space evidence: turning points known to be outside into EP sites, one at a time.

Assumed-density filtering (Minka 2001) over the pending free points: the point the posterior
most wrongly puts inside goes first; its Gaussian site (:func:`._prior.free_space_site`) is
appended to the model, which updates the posterior at every other pending point through their
cached ``L⁻¹K(X, F)``; points the posterior now gets right are skipped. A few sweeps.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.special import ndtr

from heftkit.shape._prior import free_space_site
from heftkit.shape._watch import QueryCache
from heftkit.shape.config import GPISConfig

__all__ = ["absorb_free"]

#: Free points with a posterior variance below this fraction of k(0) are already pinned.
_MIN_RELATIVE_VARIANCE = 1e-14

AppendSite = Callable[[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]], None]


def absorb_free(cache: QueryCache, cfg: GPISConfig, n_sites: int, append_site: AppendSite) -> int:
    """Add EP sites for the pending free points in ``cache`` that the posterior gets wrong.

    Parameters
    ----------
    cache : QueryCache
        Posterior at the pending free points (centred frame); used points are dropped.
    cfg : GPISConfig
        ``free_*`` settings and ``noise_contact`` (the least site noise).
    n_sites : int
        Sites already in the model (at most ``cfg.free_max_sites`` in all).
    append_site : callable
        ``append_site(point (1, 3), value (1,), noise (1,))`` appends one training row and
        updates ``cache``.

    Returns
    -------
    int
        Number of sites added.
    """
    added = 0
    floor = _MIN_RELATIVE_VARIANCE * cache.k0
    for _ in range(cfg.free_sweeps):
        if cache.n_query == 0:
            break
        s = np.sqrt(np.maximum(cache.variance(), floor))
        p_in = ndtr((cfg.free_margin_m - cache.mean) / s)
        order = np.argsort(-p_in)
        used = np.zeros(cache.n_query, dtype=bool)
        for j in order[p_in[order] > cfg.free_inclusion_prob]:
            if n_sites + added >= cfg.free_max_sites:
                break
            mu_j = cache.mean[j : j + 1]
            var_j = cache.variance_at(j)  # current: earlier sites of this sweep included
            if var_j[0] <= floor:
                continue
            if ndtr((cfg.free_margin_m - mu_j[0]) / np.sqrt(var_j[0])) <= cfg.free_inclusion_prob:
                continue
            value, noise, rel = free_space_site(mu_j, var_j, cfg.free_margin_m)
            if rel[0] < cfg.free_min_precision:
                continue
            append_site(cache.Q[j : j + 1].copy(), value, np.maximum(noise, cfg.noise_contact))
            used[j] = True
            added += 1
        if not used.any():
            break
        cache.drop(used)
    return added
