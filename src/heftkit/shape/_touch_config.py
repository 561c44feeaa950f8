"""Settings and results of :func:`heftkit.shape.next_touches` (one module per concept: the
rules themselves are in :mod:`heftkit.shape._next_touch` and :mod:`heftkit.shape._touch_rays`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from heftkit.errors import ConfigError

__all__ = [
    "LOOKAHEAD_OBJECTIVES",
    "NEXT_TOUCH_RULES",
    "PATH_SCORES",
    "NextTouchConfig",
    "TouchCandidate",
]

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
    top_k: int = 1
    """``"path_information"``: the best touch is drawn at random (seeded by ``seed``) from
    the ``top_k`` best-scoring rays instead of being the best one; 1 (default) = the best."""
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
        for name in ("count", "max_candidates", "n_rays", "band_points", "top_k"):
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
