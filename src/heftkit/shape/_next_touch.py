"""Where to touch next: probes at the most uncertain part of the estimated surface.

The paper's shape probe (Sec. V-E) sends the second hand to "the most uncertain portions of
the GPIS". Candidates are points of the *estimated* surface (the zero-level-set mesh); each
is scored by the posterior variance σ² of φ there, which for a Gaussian process is what a
touch would remove: the information a noisy observation y = φ(x) + e brings is
½ log(1 + σ²(x) / σ_e²), increasing in σ². Picking the K best one by one, each pick is
*fantasised* as a touch (a contact with the estimated normal, added to a copy of the model)
before the next is scored, so the variance reduction of earlier picks discounts the
candidates around them. The GP variance does not depend on the observed values, so this
greedy batch is exact for the variance and gives spread-out, jointly informative touches
(greedy mutual-information batch selection: Krause, Singh & Guestrin, JMLR 2008; Contal et
al., ECML 2013).

Each candidate comes with a probing ray: it starts ``standoff_m`` outside the surface along
the estimated outward normal (the normalised gradient of μ) and approaches along −normal.

That is the paper's rule, ``NextTouchConfig(rule="max_sigma")``. Measured on generated
furniture-like objects (``benchmarks/bench_shape_hard.py``) it adds little: a probe 5 cm
outside an estimated surface hits the true one beside the earlier touches. The default,
``rule="path_information"``, scores whole **rays** instead: straight probes from a sphere
around the estimated object (``path_radius_factor`` × its bounding radius) through it,
aimed at estimated-surface points and at random points of its grown bounding box. Along a
ray, each sample s_i has probability p_i = Φ(μ_i / σ_i) of being outside; the probe reaches
s_i with probability ∏_{j<i} p_j (samples treated as independent) and makes its contact
there with probability (1 − p_i) ∏_{j<i} p_j. Two scores (``path_score``):

* ``"coverage"`` (default): Σ_i (1 − p_i) ∏_{j<i} p_j · d_i, the expected distance from the
  contact to the nearest existing one (d_i from ``model.surface_points_m_`` -- the contacts
  and their mirror copies -- or ``model.contacts_m_`` when the model has one, else the
  entropy score): touches go where surface is likely *and* unexplored;
* ``"entropy"``: Σ_i H(p_i) ∏_{j<i} p_j, the expected number of sign bits the probe resolves
  (the free space a miss adds along the whole approach as well as the contact).

The best ray's target is its first predicted crossing of μ = 0 (else its most uncertain
sample); a batch is spread by fantasising that contact, as above, and ``lookahead`` > 0
re-scores the best rays by the sign entropy their contact removes from the whole uncertain
region. ``start_m`` stays ``standoff_m`` before the target along the ray (so a short guarded
move still works); ``path_start_m`` is the far start, from which the whole path is evidence.
Measured: neither score, nor the look-ahead, needs fewer touches than random probing to
reach 3 % Chamfer on the generated set (docs/benchmarks-shape.md); both beat max-σ.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any

import numpy as np
import trimesh
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree
from scipy.special import ndtr

from heftkit._validation import as_array
from heftkit.errors import ConfigError, InsufficientDataError
from heftkit.surface import UpdatableSurface

__all__ = ["NEXT_TOUCH_RULES", "NextTouchConfig", "TouchCandidate", "next_touches"]

#: Valid values of :attr:`NextTouchConfig.rule`.
NEXT_TOUCH_RULES = ("path_information", "max_sigma")
#: Valid values of :attr:`NextTouchConfig.path_score`.
PATH_SCORES = ("coverage", "entropy")
#: Valid values of :attr:`NextTouchConfig.lookahead_objective`.
LOOKAHEAD_OBJECTIVES = ("entropy", "band_sigma")


@dataclass(frozen=True)
class NextTouchConfig:
    """Settings of :func:`next_touches`."""

    count: int = 5
    """Number of ranked touches returned; default 5."""
    max_candidates: int = 2000
    """Surface points scored (mesh vertices, subsampled evenly at random); default 2000."""
    standoff_m: float = 0.05
    """The probe ray starts this far outside the surface along the normal, m; default 0.05."""
    keep_out_radius_m: float = 0.1
    """Candidates closer than this to a keep-out point (e.g. where the first hand holds the
    object) are dropped, m; default 0.1."""
    min_gradient: float = 1e-9
    """Candidates where ‖∇μ‖ is below this have no usable normal and are dropped; 1e-9."""
    seed: int = 0
    """Seed of the candidate subsampling; default 0."""
    rule: str = "path_information"
    """``"path_information"`` (default: rays scored by the expected sign information along
    their whole path) or ``"max_sigma"`` (the paper's rule: surface points of largest σ,
    approached along −normal from ``standoff_m``)."""
    n_rays: int = 400
    """Rays scored by ``"path_information"``; default 400."""
    surface_aim_fraction: float = 0.5
    """Share of those rays aimed at estimated-surface points (the rest at uniform points of
    the grown bounding box); default 0.5."""
    aim_margin: float = 0.4
    """Box aim points lie in the estimated surface's bounding box grown by this fraction of
    its diagonal on every side (members the estimate misses may lie outside it); default 0.4."""
    path_radius_factor: float = 1.5
    """Rays start on a sphere of this many bounding radii of the grown box; default 1.5
    (> 1, so the start is outside the estimated object)."""
    path_spacing_fraction: float = 0.02
    """Spacing of the samples along a ray, as a fraction of the grown box's diagonal;
    default 0.02."""
    min_sigma: float = 1e-9
    """σ below this counts as certain (sign entropy 0), m; default 1e-9."""
    path_score: str = "coverage"
    """How ``"path_information"`` scores a ray: ``"coverage"`` (default: the expected distance
    from the probe's contact to the nearest existing contact, Σ_i P(first contact at s_i)
    d(s_i), so touches go where the surface is likely and unexplored) or ``"entropy"`` (the
    expected resolved sign entropy Σ_i H(p_i) ∏_{j<i} p_j)."""
    lookahead: int = 0
    """``"path_information"``: this many best rays by path score are re-scored with the
    sign entropy their predicted contact would remove over the whole uncertain region
    (a fantasised touch each); 0 = path score only; default 16."""
    free_clearance: float = 0.0
    """``"path_information"``: ray samples within this fraction of the estimated surface's
    bounding-box diagonal of a free-space point the model holds (``free_points_m_``: the
    approach paths and misses so far) count as certainly outside, whatever μ says -- a thin
    GP cannot carve the narrow tunnel a missed probe leaves, and rays beside it would miss
    again. 0 (default) uses μ, σ only."""
    coverage_cap: float = 0.0
    """``path_score="coverage"``: the distance from a possible contact to the nearest known
    surface point counts up to this fraction of the estimated surface's bounding-box
    diagonal (0, default: uncapped). A cap stops the far, never-touched parts of a hull
    that bridges thin members -- where a probe passes through and misses -- from always
    outscoring likely contacts nearer the touched ones."""
    lookahead_objective: str = "entropy"
    """What the look-ahead measures: ``"entropy"`` (the path score plus the sign entropy a
    fantasised contact removes from the uncertain region) or ``"band_sigma"`` (the σ it
    removes, Σ (σ − σ'), over the samples within 2σ of the predicted zero level: the
    expected narrowing of the surface's band). Default "entropy"."""
    band_points: int = 1500
    """Samples of the uncertain region (ray samples of largest sign entropy) used by the
    look-ahead; default 1500."""

    def __post_init__(self) -> None:
        if self.rule not in NEXT_TOUCH_RULES:
            raise ConfigError(
                f"NextTouchConfig.rule must be one of {NEXT_TOUCH_RULES}, got {self.rule!r}"
            )
        if self.lookahead_objective not in LOOKAHEAD_OBJECTIVES:
            raise ConfigError(
                f"NextTouchConfig.lookahead_objective must be one of {LOOKAHEAD_OBJECTIVES}, "
                f"got {self.lookahead_objective!r}"
            )
        if self.path_score not in PATH_SCORES:
            raise ConfigError(
                f"NextTouchConfig.path_score must be one of {PATH_SCORES}, got {self.path_score!r}"
            )
        for name in ("surface_aim_fraction",):
            value = float(getattr(self, name))
            if not 0.0 <= value <= 1.0:
                raise ConfigError(f"NextTouchConfig.{name} must be in [0, 1], got {value!r}")
        if not np.isfinite(self.path_radius_factor) or self.path_radius_factor <= 1.0:
            raise ConfigError(
                f"NextTouchConfig.path_radius_factor must be > 1, got {self.path_radius_factor!r}"
            )
        value = float(self.path_spacing_fraction)
        if not np.isfinite(value) or not 0.0 < value <= 1.0:
            raise ConfigError(
                f"NextTouchConfig.path_spacing_fraction must be in (0, 1], got {value!r}"
            )
        for name in ("aim_margin", "min_sigma", "free_clearance", "coverage_cap"):
            value = float(getattr(self, name))
            if not np.isfinite(value) or value < 0:
                raise ConfigError(f"NextTouchConfig.{name} must be finite and >= 0, got {value!r}")
        for name in ("lookahead",):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
                raise ConfigError(f"NextTouchConfig.{name} must be an integer >= 0, got {value!r}")
        for name in ("count", "max_candidates", "n_rays", "band_points"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
                raise ConfigError(f"NextTouchConfig.{name} must be an integer >= 1, got {value!r}")
        for name in ("standoff_m", "keep_out_radius_m", "min_gradient"):
            value = float(getattr(self, name))
            if not np.isfinite(value) or value < 0:
                raise ConfigError(f"NextTouchConfig.{name} must be finite and >= 0, got {value!r}")


@dataclass(frozen=True)
class TouchCandidate:
    """One suggested probe (model frame, metres)."""

    rank: int
    """0 for the best touch."""
    point_m: NDArray[np.float64]
    """Target point (3,) on the estimated surface, m."""
    normal: NDArray[np.float64]
    """Estimated outward unit normal (3,) there (normalised ∇μ)."""
    approach: NDArray[np.float64]
    """Unit approach direction (3,) of the probe: −normal for ``"max_sigma"``, the scored
    ray's direction for ``"path_information"``."""
    start_m: NDArray[np.float64]
    """Start of a short probe (3,): ``point_m − standoff · approach``, m."""
    sigma_m: float
    """Posterior σ of φ at the point, m, given the higher-ranked touches (the score)."""
    sigma_prior_m: float
    """Posterior σ at the point given only the real data, m."""
    path_start_m: NDArray[np.float64] | None = None
    """``"path_information"`` only: the far start (3,) of the scored ray, on the sphere
    around the estimated object, m; probing from here makes the whole path evidence. None
    for ``"max_sigma"``."""
    score: float = 0.0
    """The rule's score: σ² for ``"max_sigma"``, m²; the expected resolved sign entropy of
    the ray (given the higher-ranked touches), bits, for ``"path_information"``."""

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready fields."""
        return {
            "rank": self.rank,
            "point_m": self.point_m.tolist(),
            "normal": self.normal.tolist(),
            "approach": self.approach.tolist(),
            "start_m": self.start_m.tolist(),
            "sigma_m": self.sigma_m,
            "sigma_prior_m": self.sigma_prior_m,
            "path_start_m": None if self.path_start_m is None else self.path_start_m.tolist(),
            "score": self.score,
        }


def next_touches(
    model: UpdatableSurface,
    surface: trimesh.Trimesh,
    config: NextTouchConfig | None = None,
    *,
    keep_out_m: ArrayLike | None = None,
) -> list[TouchCandidate]:
    """Rank probing touches on the estimated ``surface`` by greedy variance reduction.

    Parameters
    ----------
    model
        The fitted shape model (e.g. :class:`heftkit.shape.GPIS`); it is not modified (the
        fantasised touches go into a deep copy).
    surface
        The estimated surface, e.g. from :func:`heftkit.shape.extract_mesh` (model
        frame, m); its vertices are the candidates.
    config
        Count, candidate budget, stand-off (:class:`NextTouchConfig` defaults when None).
    keep_out_m
        Points (k, 3) or (3,) in the model frame, m, around which no touch is proposed
        (within ``config.keep_out_radius_m``), e.g. the first hand's grasp point.

    Returns
    -------
    list of TouchCandidate
        ``min(count, candidates)`` touches, best first.

    Raises
    ------
    InsufficientDataError
        If the surface has no vertex with a usable normal outside the keep-out zones.
    """
    cfg = config or NextTouchConfig()
    verts = np.asarray(surface.vertices, dtype=float)
    keep = np.zeros((0, 3))
    if keep_out_m is not None:
        keep = as_array(np.atleast_2d(np.asarray(keep_out_m, dtype=float)), (None, 3), "keep_out_m")
        if len(keep) and len(verts):
            gap, _ = cKDTree(keep).query(verts)
            verts = verts[gap >= cfg.keep_out_radius_m]
    if len(verts) == 0:
        raise InsufficientDataError(
            "the estimated surface has no vertices to touch (outside the keep-out zones)"
        )
    if cfg.rule == "path_information":
        return _path_information(model, verts, keep, cfg)
    return _max_sigma(model, verts, cfg)


def _max_sigma(
    model: UpdatableSurface, verts: NDArray[np.float64], cfg: NextTouchConfig
) -> list[TouchCandidate]:
    """The paper's rule: greedy largest σ² over the surface points ``verts`` (v, 3)."""
    if len(verts) > cfg.max_candidates:
        pick = np.random.default_rng(cfg.seed).choice(len(verts), cfg.max_candidates, replace=False)
        verts = verts[np.sort(pick)]
    pred = model.predict(verts, return_var=True, return_grad=True)
    grad = np.asarray(pred.grad, dtype=float)
    gnorm = np.linalg.norm(grad, axis=1)
    usable = gnorm > cfg.min_gradient
    if not np.any(usable):
        raise InsufficientDataError("no candidate surface point has a usable normal (∇μ ≈ 0)")
    verts, normals = verts[usable], grad[usable] / gnorm[usable, None]
    var0 = np.maximum(np.asarray(pred.var, dtype=float)[usable], 0.0)
    var = var0.copy()
    fantasy = copy.deepcopy(model)
    out: list[TouchCandidate] = []
    chosen = np.zeros(len(verts), dtype=bool)
    for rank in range(min(cfg.count, len(verts))):
        score = np.where(chosen, -np.inf, var)
        i = int(np.argmax(score))
        chosen[i] = True
        n = normals[i]
        out.append(
            TouchCandidate(
                rank=rank,
                point_m=verts[i].copy(),
                normal=n.copy(),
                approach=-n,
                start_m=verts[i] + cfg.standoff_m * n,
                sigma_m=float(np.sqrt(var[i])),
                sigma_prior_m=float(np.sqrt(var0[i])),
                score=float(var[i]),
            )
        )
        if rank + 1 < min(cfg.count, len(verts)):
            fantasy.add_contacts(verts[i : i + 1], n[None, :])
            new = fantasy.predict(verts, return_var=True, return_grad=False)
            var = np.maximum(np.asarray(new.var, dtype=float), 0.0)
    return out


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


def _path_information(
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
    while len(out) < cfg.count:
        ranked = np.where(chosen, -np.inf, score)
        if cfg.lookahead:
            ranked = _look_ahead(fantasy, rays, ranked, mu, sig, cfg)
        r = int(np.argmax(ranked))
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
