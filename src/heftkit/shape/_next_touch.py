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
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any

import numpy as np
import trimesh
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from heftkit._validation import as_array
from heftkit.errors import ConfigError, InsufficientDataError
from heftkit.surface import UpdatableSurface

__all__ = ["NextTouchConfig", "TouchCandidate", "next_touches"]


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

    def __post_init__(self) -> None:
        for name in ("count", "max_candidates"):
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
    """Unit approach direction (3,) of the probe, = −normal."""
    start_m: NDArray[np.float64]
    """Start of the probing ray (3,): ``point_m + standoff · normal``, m."""
    sigma_m: float
    """Posterior σ of φ at the point, m, given the higher-ranked touches (the score)."""
    sigma_prior_m: float
    """Posterior σ at the point given only the real data, m."""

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
    if keep_out_m is not None:
        keep = as_array(np.atleast_2d(np.asarray(keep_out_m, dtype=float)), (None, 3), "keep_out_m")
        if len(keep) and len(verts):
            gap, _ = cKDTree(keep).query(verts)
            verts = verts[gap >= cfg.keep_out_radius_m]
    if len(verts) == 0:
        raise InsufficientDataError(
            "the estimated surface has no vertices to touch (outside the keep-out zones)"
        )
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
            )
        )
        if rank + 1 < min(cfg.count, len(verts)):
            fantasy.add_contacts(verts[i : i + 1], n[None, :])
            new = fantasy.predict(verts, return_var=True, return_grad=False)
            var = np.maximum(np.asarray(new.var, dtype=float), 0.0)
    return out
