"""Free space along probing paths: where on a free segment to place a free-space site.

A probing motion that travelled from a to b without contact says the whole segment is
outside the object. :mod:`.free_space` turns *points* into expectation-propagation sites,
only where the posterior wrongly puts them inside; points drawn at random along the path
(``heftkit.sim.probe``'s approach points) mostly land where the posterior already agrees, and
the mean still crosses zero between them where 15 touches leave it bridging between members
(a hull over a stool's legs; issue 13 §1, docs/benchmarks-shape.md session 7).

:func:`ray_free_points` samples each segment densely and returns, per segment, the one sample
the current posterior most puts inside, ``argmax_t P(φ(a + t(b − a)) <= δ)``, if that
probability exceeds ``GPISConfig.free_inclusion_prob``. The caller adds them as free points
(so they become sites), updates the posterior and asks again, ``GPISConfig.free_ray_rounds``
times: each round opens the next worst crossing.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.special import ndtr

from heftkit.shape._config import GPISConfig
from heftkit.shape._model.posterior import Posterior

__all__ = ["place_on_rays", "ray_free_points", "ray_round", "ray_samples"]

#: Posterior variances below this floor (m²) count as this floor in P(φ <= δ): a point with
#: zero variance is decided by its mean alone.
_MIN_VARIANCE_M2 = 1e-30


def ray_samples(rays: NDArray[np.float64], n_samples: int) -> NDArray[np.float64]:
    """``n_samples`` evenly spaced points (r, n_samples, 3) on each segment ``rays[i]`` =
    (start, end) (r, 2, 3), m: the midpoints of n_samples equal parts."""
    t = (np.arange(n_samples, dtype=np.float64) + 0.5) / n_samples
    a, b = rays[:, 0, :], rays[:, 1, :]
    out: NDArray[np.float64] = a[:, None, :] + t[None, :, None] * (b - a)[:, None, :]
    return out


def ray_free_points(
    samples: NDArray[np.float64],
    predict: Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]],
    in_domain: Callable[[NDArray[np.float64]], NDArray[np.bool_]],
    cfg: GPISConfig,
) -> NDArray[np.float64]:
    """Per segment, the sample the posterior most wrongly puts inside, (k, 3), k <= r.

    Parameters
    ----------
    samples : ndarray, shape (r, s, 3)
        Points along each of r free segments (:func:`ray_samples`), the predictor's frame, m.
    predict : callable
        ``Q (q, 3) -> (μ (q,), σ² (q,))``: the latent posterior (m, m²).
    in_domain : callable
        ``Q (q, 3) -> mask (q,)``: where ``predict`` may be called; other samples are skipped.
    cfg : GPISConfig
        ``free_margin_m`` (δ) and ``free_inclusion_prob``.

    Returns
    -------
    ndarray, shape (k, 3)
        One point for every segment whose worst sample has ``P(φ <= δ) >
        cfg.free_inclusion_prob``, m.
    """
    r, s = samples.shape[:2]
    flat = samples.reshape(-1, 3)
    ok = in_domain(flat)
    p_flat = np.zeros(flat.shape[0])
    if np.any(ok):
        mu, var = predict(flat[ok])
        p_flat[ok] = ndtr((cfg.free_margin_m - mu) / np.sqrt(np.maximum(var, _MIN_VARIANCE_M2)))
    p_in = p_flat.reshape(r, s)
    worst = np.argmax(p_in, axis=1)
    rows = np.arange(r)
    chosen = p_in[rows, worst] > cfg.free_inclusion_prob
    out: NDArray[np.float64] = samples[rows[chosen], worst[chosen]]
    return out


def ray_round(post: Posterior, rays_c: NDArray[np.float64]) -> NDArray[np.float64]:
    """One round of :func:`ray_free_points` on ``post`` for segments (r, 2, 3), centred frame:
    the points (k, 3) to add, centred frame, m."""

    def predict(q_c: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        at = post.at(np.ascontiguousarray(q_c), True, False)
        assert at.var is not None
        return at.mean, at.var

    samples = ray_samples(rays_c, post.config.free_ray_samples)
    return ray_free_points(samples, predict, post.domain.contains, post.config)


def place_on_rays(post: Posterior, rays_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """The free points (k, 3), input frame, that ``config.free_ray_rounds`` rounds place on
    the segments (r, 2, 3) of ``post``; each round's points are absorbed before the next."""
    placed = []
    center = post.domain.center
    for _ in range(post.config.free_ray_rounds):
        points_c = ray_round(post, rays_m - center)
        if points_c.shape[0] == 0:
            break
        post.add_free(points_c)
        placed.append(points_c + center)
    return np.vstack(placed) if placed else np.zeros((0, 3))
