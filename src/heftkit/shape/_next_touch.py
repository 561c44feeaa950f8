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
Opt-in refinements (all off by default): ``free_clearance`` treats ray samples next to the
model's free points (``free_points_m_``) as outside, ``coverage_cap`` caps the coverage
distance, ``top_k`` draws the best touch from the k best rays, ``lookahead_objective=
"band_sigma"`` scores the look-ahead by the σ removed over the predicted band.

Measured (docs/benchmarks-shape.md, rounds 2-4): under the same model the path rule needs
fewer probes than random probing that pays for its misses (0.81× on the generated dev set)
but more than random *hits* whose misses are free (1.48×), and far fewer than max-σ; none of
the refinements, nor the look-ahead, changes that beyond the object-to-object spread.
"""

from __future__ import annotations

import copy

import numpy as np
import trimesh
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from heftkit._validation import as_array
from heftkit.errors import InsufficientDataError
from heftkit.shape._touch_config import (
    LOOKAHEAD_OBJECTIVES,
    NEXT_TOUCH_RULES,
    PATH_SCORES,
    NextTouchConfig,
    TouchCandidate,
)
from heftkit.shape._touch_rays import path_information
from heftkit.surface import UpdatableSurface

__all__ = [
    "LOOKAHEAD_OBJECTIVES",
    "NEXT_TOUCH_RULES",
    "PATH_SCORES",
    "NextTouchConfig",
    "TouchCandidate",
    "next_touches",
]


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
        return path_information(model, verts, keep, cfg)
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
