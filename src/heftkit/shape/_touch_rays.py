"""The ``"path_information"`` next-touch rule: whole probing rays scored along their path.

See :mod:`heftkit.shape._next_touch` for the rule's description and what was measured.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree
from scipy.special import ndtr

from heftkit.errors import InsufficientDataError
from heftkit.shape._touch_config import NextTouchConfig, TouchCandidate
from heftkit.surface import UpdatableSurface

__all__ = ["path_information"]


def _sign_entropy_bits(p: NDArray[np.float64]) -> NDArray[np.float64]:
    """Binary entropy H(p) in bits, elementwise (0 at p = 0 or 1)."""
    q = np.clip(p, 1e-300, 1.0)
    r = np.clip(1.0 - p, 1e-300, 1.0)
    return np.asarray(-(p * np.log2(q) + (1.0 - p) * np.log2(r)), dtype=float)


@dataclass(frozen=True)
class _Rays:
    """Candidate rays and their samples (n rays, m samples each, model frame)."""

    starts: NDArray[np.float64]  # (n, 3) far starts
    dirs: NDArray[np.float64]  # (n, 3) unit directions
    t: NDArray[np.float64]  # (m,) distances of the samples from the start
    points: NDArray[np.float64]  # (k, 3) the scored samples (inside the box and the domain)
    index: NDArray[np.intp]  # (k,) flat index ray * m + sample of each scored sample
    known_free: NDArray[np.bool_]  # (k,) samples next to a free point the model holds
    size_m: float  # bounding-box diagonal of the estimated surface


def _candidate_rays(
    model: UpdatableSurface, verts: NDArray[np.float64], cfg: NextTouchConfig
) -> _Rays:
    """Rays from a sphere round the grown bounding box of ``verts``, aimed into it."""
    rng = np.random.default_rng(cfg.seed)
    lo, hi = verts.min(axis=0), verts.max(axis=0)
    grow = cfg.aim_margin * float(np.linalg.norm(hi - lo))
    lo, hi = lo - grow, hi + grow
    centre = 0.5 * (lo + hi)
    diag = float(np.linalg.norm(hi - lo))
    n_surface = round(cfg.n_rays * cfg.surface_aim_fraction)
    aims = np.vstack(
        [
            verts[rng.integers(len(verts), size=n_surface)],
            rng.uniform(lo, hi, size=(cfg.n_rays - n_surface, 3)),
        ]
    )
    out = rng.normal(size=(cfg.n_rays, 3))
    out /= np.linalg.norm(out, axis=1, keepdims=True)
    starts = centre + cfg.path_radius_factor * 0.5 * diag * out
    dirs = aims - starts
    dirs /= np.maximum(np.linalg.norm(dirs, axis=1, keepdims=True), np.finfo(float).tiny)
    t = np.arange(0.0, cfg.path_radius_factor * diag, cfg.path_spacing_fraction * diag)
    pts = starts[:, None, :] + t[None, :, None] * dirs[:, None, :]
    flat = pts.reshape(-1, 3)
    keep = np.all((flat >= lo) & (flat <= hi), axis=1)
    idx = np.flatnonzero(keep)
    if len(idx):
        idx = idx[model.in_domain(flat[idx])]
    known_free: NDArray[np.bool_] = np.zeros(len(idx), dtype=bool)
    free = getattr(model, "free_points_m_", None)
    size = float(np.linalg.norm(verts.max(axis=0) - verts.min(axis=0)))
    if cfg.free_clearance > 0 and free is not None and len(free) and len(idx):
        clearance = cfg.free_clearance * size
        gap, _ = cKDTree(np.asarray(free, dtype=float)).query(flat[idx])
        known_free = np.asarray(gap < clearance, dtype=bool)
    return _Rays(starts, dirs, t, flat[idx], idx.astype(np.intp), known_free, size)


def _ray_scores(
    model: UpdatableSurface, rays: _Rays, cfg: NextTouchConfig
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Score per ray (n,) (``cfg.path_score``), and μ, σ on the sample grid (n, m); samples
    outside the box or the domain hold μ = inf, σ = 0 (certainly free)."""
    n, m = len(rays.starts), len(rays.t)
    mu_flat = np.full(n * m, np.inf)
    sig_flat = np.zeros(n * m)
    if len(rays.points):
        pred = model.predict(rays.points, return_var=True, return_grad=False)
        mu_flat[rays.index] = np.asarray(pred.mean, dtype=float)
        sig_flat[rays.index] = np.sqrt(np.maximum(np.asarray(pred.var, dtype=float), 0.0))
        free = rays.index[rays.known_free]
        mu_flat[free], sig_flat[free] = np.inf, 0.0  # certainly outside
    mu, sig = mu_flat.reshape(n, m), sig_flat.reshape(n, m)
    certain = sig <= cfg.min_sigma
    with np.errstate(divide="ignore", invalid="ignore"):
        p_out = np.where(certain, (mu > 0).astype(float), ndtr(mu / np.where(certain, 1.0, sig)))
    reach = np.cumprod(np.hstack([np.ones((n, 1)), p_out[:, :-1]]), axis=1)
    if cfg.path_score == "coverage":
        # Known surface points: with mirror symmetry the copies too (a touch of the mirror
        # image of a contact adds little); else the contacts.
        contacts = getattr(model, "surface_points_m_", None)
        if contacts is None:
            contacts = getattr(model, "contacts_m_", None)
        if contacts is not None and len(contacts):
            d = np.full(n * m, 0.0)
            if len(rays.points):
                d[rays.index] = cKDTree(np.asarray(contacts, dtype=float)).query(rays.points)[0]
            if cfg.coverage_cap > 0:
                d = np.minimum(d, cfg.coverage_cap * rays.size_m)
            gain = reach * (1.0 - p_out) * d.reshape(n, m)
            return gain.sum(axis=1), mu, sig
    gain = _sign_entropy_bits(p_out) * reach
    return gain.sum(axis=1), mu, sig


def _ray_target(
    rays: _Rays, r: int, mu: NDArray[np.float64], gain: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Target point (3,) of ray ``r``: its first predicted crossing of μ = 0, interpolated
    between samples; else its sample of largest expected gain."""
    row = mu[r]
    below = np.flatnonzero(row <= 0.0)
    if len(below):
        i = int(below[0])
        if i > 0 and np.isfinite(row[i - 1]):
            frac = row[i - 1] / (row[i - 1] - row[i])
            t = rays.t[i - 1] + frac * (rays.t[i] - rays.t[i - 1])
        else:
            t = rays.t[i]
    else:
        t = rays.t[int(np.argmax(gain[r]))]
    return np.asarray(rays.starts[r] + t * rays.dirs[r], dtype=float)


def _look_ahead(
    model: UpdatableSurface,
    rays: _Rays,
    ranked: NDArray[np.float64],
    mu: NDArray[np.float64],
    sig: NDArray[np.float64],
    cfg: NextTouchConfig,
) -> NDArray[np.float64]:
    """``ranked`` (n,) with its ``cfg.lookahead`` best rays raised by the sign entropy that a
    fantasised contact at their target removes from the uncertain region; the rest -inf."""
    top = np.argsort(-ranked)[: cfg.lookahead]
    top = top[np.isfinite(ranked[top])]
    flat_mu, flat_sig = mu.reshape(-1)[rays.index], sig.reshape(-1)[rays.index]
    ok = flat_sig > cfg.min_sigma
    ent = np.zeros(len(flat_mu))
    ent[ok] = _sign_entropy_bits(ndtr(flat_mu[ok] / flat_sig[ok]))
    if cfg.lookahead_objective == "band_sigma":
        in_band = np.flatnonzero(ok & (np.abs(flat_mu) <= _BAND_Z * flat_sig))
        band = in_band[np.argsort(-flat_sig[in_band])[: cfg.band_points]]
    else:
        band = np.argsort(-ent)[: cfg.band_points]
        band = band[ent[band] > 0]
    out = np.full(len(ranked), -np.inf)
    if not len(band):
        out[top] = ranked[top]
        return out
    pts, h0 = rays.points[band], float(ent[band].sum())
    s0 = flat_sig[band]
    for r in top:
        target = _ray_target(rays, int(r), mu, np.zeros_like(mu))
        if not bool(model.in_domain(target[None])[0]):
            continue
        grad = np.asarray(model.predict(target[None], return_grad=True).grad, dtype=float)[0]
        gnorm = float(np.linalg.norm(grad))
        if gnorm <= cfg.min_gradient:
            continue
        trial = copy.deepcopy(model)
        trial.add_contacts(target[None], (grad / gnorm)[None])
        pred = trial.predict(pts, return_var=True)
        s_new = np.sqrt(np.maximum(np.asarray(pred.var, dtype=float), 0.0))
        if cfg.lookahead_objective == "band_sigma":
            out[r] = float(np.sum(s0 - np.minimum(s_new, s0)))
            continue
        m_new = np.asarray(pred.mean, dtype=float)
        good = s_new > cfg.min_sigma
        h1 = float(_sign_entropy_bits(ndtr(m_new[good] / s_new[good])).sum())
        out[r] = ranked[r] + (h0 - h1)
    return out


#: The predicted surface's band: samples with |μ| within this many σ of the zero level.
_BAND_Z = 2.0


def path_information(
    model: UpdatableSurface,
    verts: NDArray[np.float64],
    keep: NDArray[np.float64],
    cfg: NextTouchConfig,
) -> list[TouchCandidate]:
    """Greedy rays of largest expected sign information (module docstring)."""
    rays = _candidate_rays(model, verts, cfg)
    score, mu, sig = _ray_scores(model, rays, cfg)
    n, m = mu.shape
    chosen = np.zeros(n, dtype=bool)
    fantasy = copy.deepcopy(model)
    out: list[TouchCandidate] = []
    keep_tree = cKDTree(keep) if len(keep) else None
    pick_rng = np.random.default_rng([cfg.seed, 1])
    while len(out) < cfg.count:
        ranked = np.where(chosen, -np.inf, score)
        if cfg.lookahead:
            ranked = _look_ahead(fantasy, rays, ranked, mu, sig, cfg)
        r = int(np.argmax(ranked))
        if cfg.top_k > 1 and not out:
            # the first pick: one of the top_k rays at random (diversity across calls)
            top = np.argsort(-ranked)[: cfg.top_k]
            top = top[np.isfinite(ranked[top])]
            if len(top):
                r = int(pick_rng.choice(top))
        if not np.isfinite(ranked[r]):
            break
        chosen[r] = True
        gain_rows = np.zeros((n, m))
        gain_rows[r] = _sign_entropy_bits(
            np.where(sig[r] > cfg.min_sigma, ndtr(mu[r] / np.maximum(sig[r], cfg.min_sigma)), 1.0)
        )
        target = _ray_target(rays, r, mu, gain_rows)
        if keep_tree is not None and keep_tree.query(target)[0] < cfg.keep_out_radius_m:
            continue
        if not bool(model.in_domain(target[None])[0]):
            continue
        pred = fantasy.predict(target[None], return_var=True, return_grad=True)
        grad = np.asarray(pred.grad, dtype=float)[0]
        gnorm = float(np.linalg.norm(grad))
        u = rays.dirs[r]
        normal = grad / gnorm if gnorm > cfg.min_gradient else -u
        var0 = model.predict(target[None], return_var=True).var
        assert var0 is not None and pred.var is not None
        out.append(
            TouchCandidate(
                rank=len(out),
                point_m=target,
                normal=normal,
                approach=u.copy(),
                start_m=target - cfg.standoff_m * u,
                sigma_m=float(np.sqrt(max(float(np.asarray(pred.var)[0]), 0.0))),
                sigma_prior_m=float(np.sqrt(max(float(np.asarray(var0)[0]), 0.0))),
                path_start_m=rays.starts[r].copy(),
                score=float(score[r]),
            )
        )
        if len(out) < cfg.count:
            fantasy.add_contacts(target[None], normal[None])
            score, mu, sig = _ray_scores(fantasy, rays, cfg)
    if not out:
        raise InsufficientDataError(
            "no probing ray reaches the estimated surface outside the keep-out zones"
        )
    return out
