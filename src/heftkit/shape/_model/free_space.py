"""Free-space evidence: the points known to be outside that become EP sites, one at a time.

Assumed-density filtering (Minka 2001) over the pending free points: the point the posterior
most wrongly puts inside goes first; its Gaussian site (:func:`.prior.free_space_site`) is
appended to the model, which updates the posterior at every other pending point through their
cached ``L⁻¹K(X, F)``; points the posterior now gets right are skipped. A few sweeps.

:func:`free_space_sites` is a generator: it yields one site row at a time and the model
appends it (and so updates the cache of pending points) before asking for the next. The
generator never calls back into the model; it reads the cache, which the append has brought
up to date, and drops the used points between sweeps.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
from scipy.special import ndtr

from heftkit.shape._config import GPISConfig
from heftkit.shape._model.cache import QueryCache
from heftkit.shape._model.prior import free_space_site
from heftkit.shape._model.training import NO_CONTACT, RowBlock, RowKind

__all__ = ["free_space_sites"]

#: Free points with a posterior variance below this fraction of k(0) are already pinned.
_MIN_RELATIVE_VARIANCE = 1e-14


def free_space_sites(cache: QueryCache, cfg: GPISConfig, n_sites: int) -> Iterator[RowBlock]:
    """The EP sites for the pending free points in ``cache`` that the posterior gets wrong.

    Parameters
    ----------
    cache : QueryCache
        Posterior at the pending free points (centred frame). The consumer must append each
        yielded row to the model, which extends this cache, before taking the next one; the
        points used for sites are dropped from it at the end of each sweep.
    cfg : GPISConfig
        ``free_*`` settings and ``noise_contact`` (the least site noise).
    n_sites : int
        Sites already in the model (at most ``cfg.free_max_sites`` in all).

    Yields
    ------
    RowBlock
        One row of kind :attr:`RowKind.FREE`: the site's input (1, 3), pseudo-value (1,) and
        noise (1,).
    """
    added = 0
    floor = _MIN_RELATIVE_VARIANCE * cache.k0
    for _ in range(cfg.free_sweeps):
        if cache.n_query == 0:
            return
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
            yield RowBlock(
                X=cache.Q[j : j + 1].copy(),
                y=value,
                noise=np.maximum(noise, cfg.noise_contact),
                kind=np.array([RowKind.FREE], dtype=np.int8),
                contact=np.array([NO_CONTACT], dtype=np.intp),
            )
            used[j] = True
            added += 1
        if not used.any():
            return
        cache.drop(used)
