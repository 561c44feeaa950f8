"""Ray casts on triangle meshes that give the same numbers wherever heftkit runs.

``trimesh.Trimesh.ray`` (and ``Trimesh.contains``, which casts through it) picks Intel
Embree when the optional ``embreex`` package happens to be installed, and trimesh's own
double-precision ray–triangle test otherwise. Embree works in single precision, so the
same touch or grasp ray then lands up to ~1e-7 m elsewhere, and a sweep run in a
development environment that has ``embreex`` (pulled in by other tools) differed from a
clean ``pip install .`` in the last digits of Table I (the truss row, 55.4 vs 55.5 %).
Every ray cast of the simulators and the shape metrics goes through this module, which
always uses trimesh's exact intersector.
"""

from __future__ import annotations

import numpy as np
import trimesh
from numpy.typing import ArrayLike, NDArray
from trimesh.ray.ray_triangle import RayMeshIntersector

__all__ = ["contains", "first_hits"]


def first_hits(
    mesh: trimesh.Trimesh, origins_m: ArrayLike, directions: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    """The first hit of each ray on ``mesh``.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        The surface, in the rays' frame.
    origins_m : array-like, shape (n, 3)
        Ray origins, m.
    directions : array-like, shape (n, 3)
        Ray directions (unit vectors).

    Returns
    -------
    locations_m : ndarray, shape (k, 3)
        Hit points of the k rays that hit, m.
    ray_index : ndarray, shape (k,)
        Which ray each hit belongs to.
    triangle_index : ndarray, shape (k,)
        The face each ray hit.
    """
    caster = RayMeshIntersector(mesh)  # type: ignore[no-untyped-call]
    loc, ray_idx, tri_idx = caster.intersects_location(  # type: ignore[no-untyped-call]
        np.asarray(origins_m, dtype=float),
        np.asarray(directions, dtype=float),
        multiple_hits=False,
    )
    return (
        np.asarray(loc, dtype=float).reshape(-1, 3),
        np.asarray(ray_idx, dtype=np.int64),
        np.asarray(tri_idx, dtype=np.int64),
    )


def contains(mesh: trimesh.Trimesh, points_m: ArrayLike) -> NDArray[np.bool_]:
    """Mask (n,) of the points (n, 3) (mesh frame, m) inside the watertight ``mesh``, by
    ray parity with trimesh's exact intersector."""
    caster = RayMeshIntersector(mesh)  # type: ignore[no-untyped-call]
    inside = caster.contains_points(np.asarray(points_m, dtype=float))  # type: ignore[no-untyped-call]
    return np.asarray(inside, dtype=bool)
