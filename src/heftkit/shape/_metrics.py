"""Shape metrics against a known mesh: symmetric Chamfer distance, volumetric IoU, normal
consistency (the usual trio of Mescheder et al., *Occupancy Networks*, CVPR 2019).

Point-to-surface distances are computed from area-uniform surface samples: a k-d tree
(:class:`scipy.spatial.cKDTree`) over dense samples and the triangle centroids of the
reference surface proposes the nearest candidate triangles, and the exact point-to-triangle
distance
(:func:`trimesh.triangles.closest_point`) to those candidates is taken. Identical meshes thus
give a Chamfer distance of (numerically) zero, not the sampling spacing.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import trimesh
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from heftkit._rays import contains
from heftkit._validation import as_array
from heftkit.errors import ConfigError, InvalidValueError
from heftkit.surface import SurfaceModel

__all__ = [
    "InsideFunction",
    "ShapeScores",
    "SurfaceQuery",
    "chamfer_distance",
    "implicit_inside",
    "normal_consistency",
    "score_shape",
    "volumetric_iou",
]

#: A membership test: points (n, 3) → boolean mask (n,), True inside the solid.
InsideFunction = Callable[[NDArray[np.float64]], NDArray[np.bool_]]

#: Reference samples per query sample used to find candidate triangles.
REFERENCE_OVERSAMPLING = 4
#: Candidate triangles (from the nearest reference samples) checked exactly per query.
CANDIDATES = 8


def _sample(
    mesh: trimesh.Trimesh, n: int, seed: int
) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    if len(mesh.faces) == 0 or mesh.area <= 0:
        raise InvalidValueError("mesh has no surface area to sample")
    points, faces = trimesh.sample.sample_surface(mesh, n, seed=seed)
    return np.asarray(points, dtype=float), np.asarray(faces, dtype=np.intp)


class SurfaceQuery:
    """Nearest points on a mesh's surface, for batches of query points.

    Parameters
    ----------
    mesh
        Reference surface (metres).
    n_reference
        Surface samples indexing the triangles; more gives exact answers more often.
    seed
        Seed of the surface sampling.
    """

    def __init__(self, mesh: trimesh.Trimesh, n_reference: int, seed: int = 0) -> None:
        self.mesh = mesh
        points, faces = _sample(mesh, n_reference, seed)
        # Every triangle's centroid joins the samples, so no triangle goes unindexed.
        self._faces = np.concatenate([faces, np.arange(len(mesh.faces), dtype=np.intp)])
        self._tree = cKDTree(np.concatenate([points, np.asarray(mesh.triangles_center)]))
        self._triangles = np.asarray(mesh.triangles, dtype=float)

    def nearest(
        self, points_m: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.intp]]:
        """Closest surface points (n, 3), distances (n,) and triangle indices (n,)."""
        k = min(CANDIDATES, self._tree.n)
        _, idx = self._tree.query(points_m, k=k)
        cand = self._faces[np.asarray(idx).reshape(len(points_m), k)]
        rep = np.repeat(points_m, k, axis=0)
        closest = trimesh.triangles.closest_point(self._triangles[cand.ravel()], rep)  # type: ignore[no-untyped-call]
        dist = np.linalg.norm(closest - rep, axis=1).reshape(-1, k)
        best = np.argmin(dist, axis=1)
        rows = np.arange(len(points_m))
        return (
            closest.reshape(-1, k, 3)[rows, best],
            dist[rows, best],
            cand[rows, best],
        )


def _check_n(n_samples: int) -> None:
    if int(n_samples) < 1:
        raise ConfigError(f"n_samples must be >= 1, got {n_samples!r}")


def chamfer_distance(
    mesh_a: trimesh.Trimesh, mesh_b: trimesh.Trimesh, *, n_samples: int = 10_000, seed: int = 0
) -> float:
    """Symmetric Chamfer distance ``½ (E_a d(a, B) + E_b d(b, A))``, m.

    ``a`` and ``b`` are ``n_samples`` area-uniform samples of each surface and ``d`` the
    Euclidean distance to the other surface (Chamfer-L1 of Mescheder et al. 2019).
    """
    _check_n(n_samples)
    pa, _ = _sample(mesh_a, n_samples, seed)
    pb, _ = _sample(mesh_b, n_samples, seed + 1)
    qa = SurfaceQuery(mesh_a, REFERENCE_OVERSAMPLING * n_samples, seed + 2)
    qb = SurfaceQuery(mesh_b, REFERENCE_OVERSAMPLING * n_samples, seed + 3)
    return 0.5 * float(np.mean(qb.nearest(pa)[1]) + np.mean(qa.nearest(pb)[1]))


def normal_consistency(
    mesh_a: trimesh.Trimesh, mesh_b: trimesh.Trimesh, *, n_samples: int = 10_000, seed: int = 0
) -> float:
    """Mean ``|n_a · n_b|`` between each sample's face normal and that of its nearest point on
    the other surface, averaged over both directions; 1 for identical surfaces."""
    _check_n(n_samples)
    out = []
    for src, dst, s in ((mesh_a, mesh_b, seed), (mesh_b, mesh_a, seed + 1)):
        points, faces = _sample(src, n_samples, s)
        _, _, tri = SurfaceQuery(dst, REFERENCE_OVERSAMPLING * n_samples, s + 2).nearest(points)
        cos = np.einsum("ij,ij->i", src.face_normals[faces], dst.face_normals[tri])
        out.append(float(np.mean(np.abs(cos))))
    return 0.5 * (out[0] + out[1])


def _inside_function(shape: trimesh.Trimesh | InsideFunction) -> InsideFunction:
    if isinstance(shape, trimesh.Trimesh):
        return lambda p: contains(shape, p)
    return shape


def volumetric_iou(
    truth: trimesh.Trimesh | InsideFunction,
    estimate: trimesh.Trimesh | InsideFunction,
    bounds_m: ArrayLike,
    *,
    n_samples: int = 100_000,
    seed: int = 0,
) -> float:
    """Volumetric intersection over union, by uniform samples in a box.

    Parameters
    ----------
    truth, estimate
        Each a watertight mesh (membership by ``mesh.contains``, slow) or a function
        mapping points (n, 3) to a boolean inside mask (n,), e.g. an exact primitive test or
        the GPIS sign ``lambda p: gp.predict(p, return_var=False).mean < 0``.
    bounds_m
        (2, 3) box [min, max] in metres that holds both solids (e.g. the union of their
        bounding boxes); volume outside it is not counted.
    n_samples
        Number of uniform samples.
    seed
        Seed of the sampler.

    Returns
    -------
    float
        ``|A ∩ B| / |A ∪ B|`` in [0, 1] (1 when both are empty in the box).
    """
    _check_n(n_samples)
    box = as_array(bounds_m, (2, 3), "bounds_m")
    if np.any(box[1] <= box[0]):
        raise InvalidValueError(f"bounds_m must have max > min on every axis, got {box.tolist()}")
    points = np.random.default_rng(seed).uniform(box[0], box[1], size=(int(n_samples), 3))
    a = _inside_function(truth)(points)
    b = _inside_function(estimate)(points)
    union = int(np.count_nonzero(a | b))
    return 1.0 if union == 0 else float(np.count_nonzero(a & b)) / union


@dataclass(frozen=True)
class ShapeScores:
    """All three metrics of an estimate against the truth."""

    chamfer_m: float
    """Symmetric Chamfer distance, m."""
    chamfer_frac: float
    """Chamfer distance divided by the true bounding-box diagonal."""
    iou: float
    """Volumetric IoU in [0, 1]."""
    normal_consistency: float
    """Mean absolute normal cosine in [0, 1]."""


def score_shape(
    truth: trimesh.Trimesh,
    estimate: trimesh.Trimesh,
    *,
    truth_inside: InsideFunction | None = None,
    estimate_inside: InsideFunction | None = None,
    n_samples: int = 10_000,
    n_volume_samples: int = 100_000,
    seed: int = 0,
) -> ShapeScores:
    """Chamfer distance, IoU and normal consistency of ``estimate`` against ``truth``.

    The IoU box is the union of both meshes' bounding boxes; membership uses the given
    functions, else ``mesh.contains`` (slow for large sample counts).
    """
    bounds = np.array(
        [
            np.minimum(truth.bounds[0], estimate.bounds[0]),
            np.maximum(truth.bounds[1], estimate.bounds[1]),
        ]
    )
    chamfer = chamfer_distance(truth, estimate, n_samples=n_samples, seed=seed)
    return ShapeScores(
        chamfer_m=chamfer,
        chamfer_frac=chamfer / float(np.linalg.norm(np.ptp(truth.bounds, axis=0))),
        iou=volumetric_iou(
            truth_inside or truth,
            estimate_inside or estimate,
            bounds,
            n_samples=n_volume_samples,
            seed=seed,
        ),
        normal_consistency=normal_consistency(truth, estimate, n_samples=n_samples, seed=seed),
    )


def implicit_inside(model: SurfaceModel) -> InsideFunction:
    """Membership by the sign of an implicit model's mean: inside where ``μ < 0``.

    Points outside the model's valid domain (``in_domain``) count as outside (a GPIS's domain
    encloses all the data with a margin).
    """

    def inside(points: NDArray[np.float64]) -> NDArray[np.bool_]:
        mask = np.zeros(len(points), dtype=bool)
        ok = np.asarray(model.in_domain(points), dtype=bool)
        if np.any(ok):
            mask[ok] = np.asarray(model.predict(points[ok], return_var=False).mean) < 0
        return mask

    return inside
