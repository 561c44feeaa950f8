"""Analytic surface models and surface samples for the tests (importable from every test).

The analytic models implement :class:`heftkit.surface.SurfaceModel` exactly (signed distances
with a GP-like variance), so they are oracles for planning and meshing, and members of the
surface contract suite in ``tests/test_surface.py``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from numpy.typing import ArrayLike, NDArray

from heftkit.sim.objects import BoxPart, SpherePart, get_object

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Prediction:
    """A prediction of an analytic surface."""

    mean: Array
    var: Array | None
    grad: Array | None


@dataclass(frozen=True)
class SurfacePoints:
    """Points on a surface with outward unit normals (object frame, m)."""

    points_m: Array
    normals: Array


def sample_surface(name: str, n: int, seed: int = 0) -> SurfacePoints:
    """``n`` points uniformly on the catalogue object ``name``'s mesh, with face normals."""
    mesh: trimesh.Trimesh = get_object(name).mesh
    pts, faces = trimesh.sample.sample_surface(mesh, n, seed=seed)
    return SurfacePoints(np.asarray(pts, dtype=float), np.asarray(mesh.face_normals[faces]))


def sphere_contacts(part: SpherePart, n: int, seed: int) -> SurfacePoints:
    """``n`` points on a sphere primitive, directions normal-distributed (seeded)."""
    d = np.random.default_rng(seed).normal(size=(n, 3))
    return sphere_points(part, d)


def sphere_points(part: SpherePart, directions: ArrayLike) -> SurfacePoints:
    """The sphere's points along ``directions`` (k, 3) from its centre, with outward normals."""
    d = np.asarray(directions, dtype=float)
    n = d / np.linalg.norm(d, axis=1, keepdims=True)
    return SurfacePoints(np.asarray(part.center_m) + part.radius_m * n, n)


def box_face_contacts(part: BoxPart, n_per_face: int, seed: int) -> SurfacePoints:
    """``n_per_face`` uniform points on each of a box primitive's six faces (seeded), in the
    order −x, +x, −y, +y, −z, +z, with outward normals."""
    rng = np.random.default_rng(seed)
    half = 0.5 * np.asarray(part.extents_m)
    pts, nrm = [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            p = rng.uniform(-half, half, (n_per_face, 3))
            p[:, axis] = sign * half[axis]
            n = np.zeros((n_per_face, 3))
            n[:, axis] = sign
            pts.append(p + np.asarray(part.center_m))
            nrm.append(n)
    return SurfacePoints(np.vstack(pts), np.vstack(nrm))


class SphereSurface:
    """Signed distance to a sphere; variance grows with the distance to "known" points.

    ``var(x) = var_scale · min_i ‖x − k_i‖²`` over the known points ``k_i`` (zero at the
    data, growing away from it). ``in_domain`` accepts a ball of ``domain_radius``.
    """

    def __init__(
        self,
        center: ArrayLike,
        radius: float,
        known: ArrayLike,
        var_scale: float = 1.0,
        domain_radius: float = 10.0,
    ) -> None:
        self.center = np.asarray(center, dtype=float)
        self.radius = float(radius)
        self.known = np.asarray(known, dtype=float).reshape(-1, 3)
        self.var_scale = var_scale
        self.domain_radius = domain_radius
        self.calls = 0

    def predict(
        self, query_m: ArrayLike, *, return_var: bool = True, return_grad: bool = False
    ) -> Prediction:
        q = np.asarray(query_m, dtype=float)
        self.calls += len(q)
        rel = q - self.center
        dist = np.linalg.norm(rel, axis=1)
        mean = dist - self.radius
        var = None
        if return_var:
            d2 = ((q[:, None, :] - self.known[None, :, :]) ** 2).sum(-1).min(axis=1)
            var = self.var_scale * d2
        grad = rel / np.maximum(dist, 1e-12)[:, None] if return_grad else None
        return Prediction(mean, var, grad)

    def in_domain(self, query_m: ArrayLike) -> NDArray[np.bool_]:
        q = np.asarray(query_m, dtype=float)
        return np.asarray(np.linalg.norm(q - self.center, axis=1) <= self.domain_radius)


class TwoBalls:
    """Exact signed distance to the union of two balls; σ grows linearly with x."""

    def __init__(self, gap: float = 0.3, r: float = 0.1) -> None:
        self.c = np.array([[-gap / 2, 0, 0], [gap / 2, 0, 0]])
        self.r = r
        self.bounds_m_ = np.array(
            [[-gap / 2 - 2 * r, -2 * r, -2 * r], [gap / 2 + 2 * r, 2 * r, 2 * r]]
        )
        self.n_queries = 0

    def in_domain(self, q: ArrayLike) -> NDArray[np.bool_]:
        return np.ones(len(np.asarray(q)), dtype=bool)

    def predict(
        self, q: ArrayLike, return_var: bool = True, return_grad: bool = False
    ) -> Prediction:
        pts = np.asarray(q, dtype=float)
        self.n_queries += len(pts)
        rel = pts[:, None, :] - self.c[None]
        dist = np.linalg.norm(rel, axis=2)
        nearest = np.argmin(dist, axis=1)
        d = dist[np.arange(len(pts)), nearest] - self.r
        var = (0.01 + 0.1 * (pts[:, 0] - self.bounds_m_[0, 0])) ** 2 if return_var else None
        grad = None
        if return_grad:
            r = rel[np.arange(len(pts)), nearest]
            grad = r / np.maximum(np.linalg.norm(r, axis=1), 1e-12)[:, None]
        return Prediction(d, var, grad)
