"""The view's GPIS: a σ-coloured zero level set, fitted once per set of touches."""

from __future__ import annotations

import numpy as np

from heftkit.view.scene import SceneState
from heftkit.view.surface import MIN_VIEW_CONTACTS, SurfaceCache, SurfaceMesh
from surfaces import sample_surface


def test_a_sphere_of_touches_gives_a_mesh_near_it_with_sigma() -> None:
    pts = sample_surface("sphere", 30, seed=2)
    state = SceneState(contacts_m=pts.points_m, normals=pts.normals)
    cache = SurfaceCache(resolution=24)
    mesh = cache.surface(state)
    assert isinstance(mesh, SurfaceMesh)
    r = np.linalg.norm(mesh.vertices_m - pts.points_m.mean(axis=0), axis=1)
    true_r = np.linalg.norm(pts.points_m - pts.points_m.mean(axis=0), axis=1).mean()
    assert abs(np.median(r) - true_r) < 0.1 * true_r
    assert mesh.sigma_m.shape == (len(mesh.vertices_m),) and np.all(mesh.sigma_m >= 0)
    assert cache.surface(state) is mesh  # cached: the same touches are not refitted


def test_too_few_contacts_says_why() -> None:
    state = SceneState(contacts_m=np.zeros((1, 3)), normals=np.array([[0, 0, 1.0]]))
    reason = SurfaceCache().surface(state)
    assert isinstance(reason, str) and f"{MIN_VIEW_CONTACTS} needed" in reason
