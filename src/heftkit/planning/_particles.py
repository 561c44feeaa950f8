"""The particle set: candidate EE2 contact points spread uniformly through a workspace box.

Paper Sec. V: "a set of particles is distributed uniformly throughout the workspace". The
workspace is an axis-aligned box in the EE1 frame; where the surface model only predicts
validly inside a smaller domain (a GPIS's ``in_domain``), particles are drawn uniformly in
the intersection by rejection, and an empty intersection is an error, not a silent shrink.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit._validation import as_array, check_positive
from heftkit.errors import InsufficientDataError, InvalidValueError
from heftkit.surface import SurfaceModel

__all__ = ["Workspace", "sample_particles"]

Array = NDArray[np.float64]

#: Rejection rounds before giving up on filling the particle set inside the domain.
_MAX_REJECTION_ROUNDS = 50


@dataclass(frozen=True)
class Workspace:
    """An axis-aligned box of reachable EE2 contact points in the EE1 frame."""

    lower_m: Array
    """Lower corner (3,), m."""
    upper_m: Array
    """Upper corner (3,), m; strictly above ``lower_m`` on every axis."""

    def __post_init__(self) -> None:
        lo = as_array(self.lower_m, (3,), "workspace lower corner")
        hi = as_array(self.upper_m, (3,), "workspace upper corner")
        if np.any(hi <= lo):
            raise InvalidValueError(
                f"workspace upper corner {hi.tolist()} must exceed lower corner {lo.tolist()} "
                "on every axis"
            )
        object.__setattr__(self, "lower_m", lo)
        object.__setattr__(self, "upper_m", hi)

    @classmethod
    def from_bounds(cls, bounds: ArrayLike) -> Workspace:
        """From ``(xmin, ymin, zmin, xmax, ymax, zmax)``, m."""
        b = as_array(bounds, (6,), "workspace")
        return cls(b[:3].copy(), b[3:].copy())

    @classmethod
    def around(cls, points_m: ArrayLike, margin_m: float) -> Workspace:
        """The bounding box of ``points_m`` (n, 3) grown by ``margin_m`` > 0 on every side."""
        p = as_array(points_m, (None, 3), "points_m")
        if len(p) == 0:
            raise InsufficientDataError("cannot bound an empty point set")
        check_positive(margin_m, "margin_m")
        return cls(p.min(axis=0) - margin_m, p.max(axis=0) + margin_m)

    @property
    def volume_m3(self) -> float:
        """Box volume, m³."""
        return float(np.prod(self.upper_m - self.lower_m))

    def contains(self, points_m: ArrayLike) -> NDArray[np.bool_]:
        """Mask (n,) of points (n, 3) inside the box (boundary included)."""
        p = as_array(points_m, (None, 3), "points_m")
        return np.asarray(np.all((p >= self.lower_m) & (p <= self.upper_m), axis=1), dtype=bool)

    def clip(self, points_m: Array) -> Array:
        """Points (n, 3) clipped into the box."""
        return np.clip(points_m, self.lower_m, self.upper_m)


def sample_particles(
    workspace: Workspace,
    n: int,
    rng: np.random.Generator,
    domain: SurfaceModel | None = None,
) -> tuple[Array, float]:
    """``n`` particles (n, 3) uniform in the workspace (∩ the model's domain, if it has one).

    Parameters
    ----------
    workspace
        Box to fill.
    n
        Number of particles, ≥ 1.
    rng
        Random generator.
    domain
        Optional surface model; only points its ``in_domain`` accepts are kept.

    Returns
    -------
    particles, kept_fraction
        The particles and the fraction of box samples inside the domain (1 without one).

    Raises
    ------
    InsufficientDataError
        If the box and the domain (almost) do not overlap.
    """
    if n < 1:
        raise InvalidValueError(f"n must be >= 1, got {n}")
    span = workspace.upper_m - workspace.lower_m
    if domain is None:
        return workspace.lower_m + rng.random((n, 3)) * span, 1.0
    kept: list[Array] = []
    total, accepted = 0, 0
    batch = n
    for _ in range(_MAX_REJECTION_ROUNDS):
        pts = workspace.lower_m + rng.random((batch, 3)) * span
        mask = np.asarray(domain.in_domain(pts), dtype=bool)
        total += batch
        accepted += int(mask.sum())
        kept.append(pts[mask])
        if accepted >= n:
            break
        fraction = max(accepted / total, 1.0 / total)
        batch = int(min(20 * n, np.ceil(1.2 * (n - accepted) / fraction) + 16))
    if accepted < n:
        raise InsufficientDataError(
            f"the workspace {workspace.lower_m.tolist()}..{workspace.upper_m.tolist()} barely "
            f"overlaps the surface model's valid domain ({accepted} of {total} samples inside)"
        )
    return np.vstack(kept)[:n], accepted / total
