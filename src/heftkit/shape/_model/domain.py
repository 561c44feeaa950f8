"""The valid domain of a GPIS and point-cloud subsampling.

The domain is a ball of radius ρ = R / (2 R_factor): no two points inside it are farther apart
than R / R_factor, so the thin-plate kernel is a valid covariance on any set of training and
query points in it (R_factor >= 1.4, the default: in 3-D the kernel is positive semi-definite
on point sets of diameter <= 3R/4 only, :data:`heftkit.shape._config.PSD_DIAMETER_FRACTION`).
It is built around the padded bounding box of the surface data (contacts, cloud), so the box
(the suggested meshing domain) and the exterior boundary sphere S both lie inside it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from heftkit.errors import KernelRangeError
from heftkit.shape._config import GPISConfig

__all__ = [
    "DOMAIN_RTOL",
    "THIN_FIRST_VOXEL",
    "THIN_VOXEL_GROWTH",
    "Domain",
    "evenly_spaced",
    "make_domain",
    "thin_contacts",
    "voxel_subsample",
]

#: Relative slack on the domain radius, so a point on the ball's surface counts as inside.
DOMAIN_RTOL = 1e-12


@dataclass(frozen=True)
class Domain:
    """Geometry of a fitted GPIS, m (input frame)."""

    center: NDArray[np.float64]
    """Centre of the domain ball and of S (3,)."""
    radius: float
    """Radius ρ of the domain ball."""
    R: float
    """Kernel range, m (= 2 ρ R_factor)."""
    s_radius: float
    """Radius of the exterior boundary sphere S (<= radius)."""
    bounds: NDArray[np.float64]
    """Padded data box (2, 3): [min corner, max corner]."""

    def contains(self, points: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Mask (q,): which points (q, 3), input frame, lie in the domain ball."""
        d = np.linalg.norm(points - self.center, axis=1)
        mask: NDArray[np.bool_] = d <= self.radius * (1.0 + DOMAIN_RTOL)
        return mask

    def check(self, points: NDArray[np.float64], what: str) -> None:
        """Raise :class:`KernelRangeError` naming the farthest of ``points`` (q, 3), input
        frame, if it lies outside the domain ball; ``what`` names the points."""
        if points.shape[0] == 0:
            return
        d = np.linalg.norm(points - self.center, axis=1)
        i = int(np.argmax(d))
        if d[i] > self.radius * (1.0 + DOMAIN_RTOL):
            raise KernelRangeError(
                f"{what} {i} at {points[i].tolist()} lies {d[i]:.6g} m from the GPIS centre "
                f"{self.center.tolist()}, outside the valid domain radius "
                f"{self.radius:.6g} m (kernel range R = {self.R:.6g} m)"
            )


def make_domain(points: NDArray[np.float64], cfg: GPISConfig) -> Domain:
    """Domain around surface points (m, 3) following ``cfg`` (padding, S radius, R)."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    pad = max(cfg.pad_fraction * float(np.linalg.norm(hi - lo)), cfg.min_pad_m)
    bounds = np.vstack([lo - pad, hi + pad])
    center = bounds.mean(axis=0)
    half_diag = 0.5 * float(np.linalg.norm(bounds[1] - bounds[0]))
    s_radius = cfg.boundary_scale * half_diag
    radius = s_radius * (1.0 + cfg.R_margin)
    if cfg.R_m is not None:
        radius = 0.5 * float(cfg.R_m) / cfg.R_factor
        if s_radius > radius:
            need = 2.0 * s_radius * cfg.R_factor
            raise KernelRangeError(
                f"fixed kernel range R_m = {cfg.R_m:.6g} m is too small for the data: the "
                f"boundary sphere has radius {s_radius:.6g} m and needs R >= {need:.6g} m "
                f"(R_factor {cfg.R_factor:.6g})"
            )
    R = 2.0 * radius * cfg.R_factor
    return Domain(center=center, radius=radius, R=R, s_radius=s_radius, bounds=bounds)


def voxel_subsample(
    points: NDArray[np.float64], voxel_m: float, max_points: int
) -> NDArray[np.float64]:
    """One point (the voxel centroid) per occupied voxel; the voxel doubles until <= max.

    Parameters
    ----------
    points : ndarray, shape (p, 3)
        Surface points, m.
    voxel_m : float
        Initial voxel edge, m.
    max_points : int
        Most points returned.

    Returns
    -------
    ndarray, shape (m, 3)
        Voxel centroids, m, m <= max_points.
    """
    voxel = float(voxel_m)
    origin = points.min(axis=0)
    while True:
        keys = np.floor((points - origin) / voxel).astype(np.int64)
        _, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
        if counts.size <= max_points:
            sums = np.zeros((counts.size, 3))
            np.add.at(sums, inverse.ravel(), points)
            return sums / counts[:, None]
        voxel *= 2.0


#: Each step of :func:`thin_contacts` grows the voxel by this factor (fine steps: the count
#: falls by ~GROWTH² per step on a surface, so the result stays close to the bound).
THIN_VOXEL_GROWTH = 1.25
#: The first voxel of :func:`thin_contacts`, as a fraction of the points' bounding-box diagonal.
THIN_FIRST_VOXEL = 1e-3


def evenly_spaced(n: int, limit: int) -> NDArray[np.intp]:
    """Indices of at most ``limit`` of ``n`` items, evenly spaced in input order (the first
    and the last kept); all of them when n <= limit. For sets whose order carries no
    geometry to voxel by (free segments, a subset of contacts to score planes on)."""
    if n <= limit:
        return np.arange(n, dtype=np.intp)
    return np.unique(np.linspace(0, n - 1, limit).round().astype(np.intp))


def thin_contacts(points: NDArray[np.float64], max_points: int) -> NDArray[np.intp]:
    """Indices of at most ``max_points`` of ``points`` (p, 3), m, spread over them evenly.

    One real point per occupied voxel (the one nearest the voxel's centroid, so a contact
    keeps its own measured normal), the voxel growing by :data:`THIN_VOXEL_GROWTH` until at
    most ``max_points`` voxels are occupied. All indices (in order) when p <= max_points.

    Returns
    -------
    ndarray, shape (m,)
        Sorted indices into ``points``, m <= max_points.
    """
    p = points.shape[0]
    if p <= max_points:
        return np.arange(p, dtype=np.intp)
    origin = points.min(axis=0)
    diag = float(np.linalg.norm(np.ptp(points, axis=0)))
    voxel = THIN_FIRST_VOXEL * max(diag, float(np.finfo(np.float64).tiny))
    while True:
        keys = np.floor((points - origin) / voxel).astype(np.int64)
        _, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
        if counts.size <= max_points:
            break
        voxel *= THIN_VOXEL_GROWTH
    inverse = inverse.ravel()
    sums = np.zeros((counts.size, 3))
    np.add.at(sums, inverse, points)
    dist = np.linalg.norm(points - (sums / counts[:, None])[inverse], axis=1)
    order = np.lexsort((dist, inverse))  # by voxel, nearest to its centroid first
    first = np.ones(p, dtype=bool)
    first[1:] = inverse[order][1:] != inverse[order][:-1]
    return np.sort(order[first]).astype(np.intp)
