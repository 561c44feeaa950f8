"""The GPIS the view shows: fitted to a scene's contacts and free space (as the behaviour
fits it), meshed at its zero level set with per-vertex σ, cached by the data it was fitted to
(a replay refits only when a touch adds a contact)."""

from __future__ import annotations

import hashlib
import threading
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from heftkit.errors import HeftkitError
from heftkit.view.scene import SceneState

__all__ = ["MESH_RESOLUTION", "MIN_VIEW_CONTACTS", "SurfaceCache", "SurfaceMesh"]

Array = NDArray[np.float64]

#: Marching-cubes grid of the view's GPIS mesh, nodes per axis (coarse: drawn often).
MESH_RESOLUTION = 40
#: Fewest contacts before the view fits a surface (the GPIS's default ``min_contacts``).
MIN_VIEW_CONTACTS = 4
#: Surfaces kept in the cache (a replay has one per touch).
CACHE_SIZE = 64


@dataclass(frozen=True)
class SurfaceMesh:
    """The GPIS zero level set: vertices, faces and posterior σ of φ at each vertex."""

    vertices_m: Array
    """Vertices (v, 3), EE1, m."""
    faces: NDArray[np.int64]
    """Triangles (f, 3)."""
    sigma_m: Array
    """Posterior σ (v,) of φ at each vertex, m."""


class SurfaceCache:
    """Fits and meshes the GPIS of a scene, once per distinct set of touches (thread-safe)."""

    def __init__(self, resolution: int = MESH_RESOLUTION) -> None:
        self.resolution = resolution
        self._cache: dict[str, SurfaceMesh | str] = {}
        self._lock = threading.Lock()

    @staticmethod
    def _key(state: SceneState) -> str:
        h = hashlib.sha1()
        for arr in (state.contacts_m, state.normals, state.free_m):
            h.update(np.ascontiguousarray(arr, dtype=float).tobytes())
            h.update(b"|")
        return h.hexdigest()

    def surface(self, state: SceneState) -> SurfaceMesh | str:
        """The mesh for ``state``'s touches, or a sentence saying why there is none."""
        if len(state.contacts_m) < MIN_VIEW_CONTACTS:
            return f"GPIS: {len(state.contacts_m)} contact(s) so far, {MIN_VIEW_CONTACTS} needed"
        key = self._key(state)
        with self._lock:
            hit = self._cache.get(key)
        if hit is not None:
            return hit
        result = self._fit(state)
        with self._lock:
            if len(self._cache) >= CACHE_SIZE:
                self._cache.pop(next(iter(self._cache)))
            self._cache[key] = result
        return result

    def _fit(self, state: SceneState) -> SurfaceMesh | str:
        from heftkit.errors import KernelRangeError
        from heftkit.shape import GPIS, MeshConfig, extract_mesh

        free = state.free_m if len(state.free_m) else None
        try:
            try:
                gp = GPIS().fit(state.contacts_m, state.normals, free_m=free)
            except KernelRangeError:  # as the behaviour does: the free points out of range
                gp = GPIS().fit(state.contacts_m, state.normals)
            mesh = extract_mesh(gp, config=MeshConfig(resolution=self.resolution))
        except HeftkitError as exc:
            return f"GPIS: no surface ({type(exc).__name__}: {exc})"
        sigma = np.asarray(mesh.vertex_attributes["sigma"], dtype=float)
        return SurfaceMesh(
            np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces, dtype=np.int64), sigma
        )
