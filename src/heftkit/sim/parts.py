"""The solid primitives simulated objects are made of: boxes, cylinders and spheres.

Each part has a pose in its object's frame (metres), a relative density, a watertight
surface mesh (:meth:`mesh`) and an exact point-membership test (:meth:`contains`, on the
analytic solid, much faster than ray parity on the mesh). :class:`heftkit.sim.objects.SimObject`
is their union.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from numpy.typing import NDArray

__all__ = [
    "CYLINDER_SECTIONS",
    "SPHERE_SUBDIVISIONS",
    "BoxPart",
    "CylinderPart",
    "Part",
    "SpherePart",
]

#: Facets around a cylinder's circumference in the generated meshes.
CYLINDER_SECTIONS = 32
#: Subdivisions of the icosphere used for spheres.
SPHERE_SUBDIVISIONS = 3


@dataclass(frozen=True)
class BoxPart:
    """An axis-aligned solid box."""

    center_m: tuple[float, float, float]
    """Box centre in the object frame, m."""
    extents_m: tuple[float, float, float]
    """Full side lengths along x, y, z, m."""
    relative_density: float = 1.0
    """Density relative to the object's other parts (dimensionless, default 1)."""

    @property
    def volume_m3(self) -> float:
        """Analytic volume, m³."""
        return float(np.prod(self.extents_m))

    @property
    def centroid_m(self) -> NDArray[np.float64]:
        """Analytic centroid (3,), m."""
        return np.asarray(self.center_m, dtype=float)

    def mesh(self) -> trimesh.Trimesh:
        """The box surface as a watertight triangle mesh."""
        mesh: trimesh.Trimesh = trimesh.creation.box(extents=self.extents_m)
        mesh.apply_translation(self.center_m)
        return mesh

    def contains(self, points_m: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Mask (n,) of the points (n, 3) inside or on the box."""
        half = 0.5 * np.asarray(self.extents_m)
        mask: NDArray[np.bool_] = np.all(
            np.abs(points_m - np.asarray(self.center_m)) <= half, axis=1
        )
        return mask


@dataclass(frozen=True)
class CylinderPart:
    """A solid circular cylinder between two end-cap centres."""

    start_m: tuple[float, float, float]
    """Centre of one end cap in the object frame, m."""
    end_m: tuple[float, float, float]
    """Centre of the other end cap, m."""
    radius_m: float
    """Radius, m."""
    relative_density: float = 1.0
    """Density relative to the object's other parts (dimensionless, default 1)."""

    @property
    def volume_m3(self) -> float:
        """Analytic volume, m³."""
        length = float(np.linalg.norm(np.subtract(self.end_m, self.start_m)))
        return float(np.pi * self.radius_m**2 * length)

    @property
    def centroid_m(self) -> NDArray[np.float64]:
        """Analytic centroid (3,), m."""
        mid: NDArray[np.float64] = 0.5 * (np.add(self.start_m, self.end_m, dtype=float))
        return mid

    def mesh(self) -> trimesh.Trimesh:
        """The cylinder surface as a watertight triangle mesh."""
        mesh: trimesh.Trimesh = trimesh.creation.cylinder(
            radius=self.radius_m, segment=[self.start_m, self.end_m], sections=CYLINDER_SECTIONS
        )
        return mesh

    def contains(self, points_m: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Mask (n,) of the points (n, 3) inside or on the cylinder."""
        a = np.asarray(self.start_m)
        axis = np.asarray(self.end_m) - a
        length = float(np.linalg.norm(axis))
        axis = axis / length
        rel = points_m - a
        t = rel @ axis
        radial = np.linalg.norm(rel - np.outer(t, axis), axis=1)
        mask: NDArray[np.bool_] = (t >= 0.0) & (t <= length) & (radial <= self.radius_m)
        return mask


@dataclass(frozen=True)
class SpherePart:
    """A solid sphere."""

    center_m: tuple[float, float, float]
    """Centre in the object frame, m."""
    radius_m: float
    """Radius, m."""
    relative_density: float = 1.0
    """Density relative to the object's other parts (dimensionless, default 1)."""

    @property
    def volume_m3(self) -> float:
        """Analytic volume, m³."""
        return float(4.0 / 3.0 * np.pi * self.radius_m**3)

    @property
    def centroid_m(self) -> NDArray[np.float64]:
        """Analytic centroid (3,), m."""
        return np.asarray(self.center_m, dtype=float)

    def mesh(self) -> trimesh.Trimesh:
        """The sphere surface as a watertight icosphere mesh."""
        sphere: trimesh.Trimesh = trimesh.creation.icosphere(
            subdivisions=SPHERE_SUBDIVISIONS, radius=self.radius_m
        )
        sphere.apply_translation(self.center_m)
        return sphere

    def contains(self, points_m: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Mask (n,) of the points (n, 3) inside or on the sphere."""
        mask: NDArray[np.bool_] = (
            np.linalg.norm(points_m - np.asarray(self.center_m), axis=1) <= self.radius_m
        )
        return mask


Part = BoxPart | CylinderPart | SpherePart
