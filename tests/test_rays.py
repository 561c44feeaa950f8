"""The simulators' ray casts: exact double-precision hits and inside tests, the same numbers
whether or not trimesh could reach Embree (``embreex``)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from heftkit._rays import contains, first_hits


def test_first_hit_on_a_box_face_is_exact() -> None:
    # a single-precision intersector (Embree) lands ~1e-7 m off the face; the exact one
    # lands on it to rounding
    box = trimesh.creation.box(extents=(0.4, 0.3, 0.2))
    origins = np.array([[-1.0, 0.0123456789, 0.0321], [0.05, 0.07, 2.0]])
    dirs = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    loc, ray, tri = first_hits(box, origins, dirs)
    order = np.argsort(ray)
    np.testing.assert_array_equal(ray[order], [0, 1])
    np.testing.assert_allclose(loc[order][0], [-0.2, 0.0123456789, 0.0321], atol=1e-14)
    np.testing.assert_allclose(loc[order][1], [0.05, 0.07, 0.1], atol=1e-14)
    normals = box.face_normals[tri[order]]
    np.testing.assert_allclose(normals, [[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], atol=1e-12)


def test_rays_that_miss_return_nothing() -> None:
    box = trimesh.creation.box(extents=(0.4, 0.3, 0.2))
    loc, ray, tri = first_hits(box, [[-1.0, 0.5, 0.0]], [[1.0, 0.0, 0.0]])
    assert loc.shape == (0, 3) and ray.shape == (0,) and tri.shape == (0,)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_contains_matches_the_box(seed: int) -> None:
    box = trimesh.creation.box(extents=(0.4, 0.3, 0.2))
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-0.3, 0.3, size=(50, 3))
    # keep off the faces, where parity is a matter of rounding
    margin = np.min(np.abs(np.abs(pts) - [0.2, 0.15, 0.1]), axis=1)
    pts = pts[margin > 1e-6]
    truth = np.all(np.abs(pts) < [0.2, 0.15, 0.1], axis=1)
    np.testing.assert_array_equal(contains(box, pts), truth)


def test_simulators_never_cast_through_trimesh_ray() -> None:
    """Touches, probes and inside tests go through :mod:`heftkit._rays`: ``Trimesh.ray``
    picks Embree when ``embreex`` is installed, and the same sweep then differed from a
    clean install in Table I's last digits."""
    from heftkit.sim.probe import ProbeConfig, probe_mesh
    from heftkit.sim.touch import MeshToucher

    mp = pytest.MonkeyPatch()

    def refuse(self: trimesh.Trimesh) -> None:
        raise AssertionError("Trimesh.ray used")

    box = trimesh.creation.box(extents=(0.4, 0.3, 0.2))
    mp.setattr(trimesh.Trimesh, "ray", property(refuse), raising=False)
    mp.setattr(trimesh.Trimesh, "contains", lambda self, p: refuse(self))
    try:
        touch = MeshToucher(box).touch(np.array([-1.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]), 2.0)
        assert touch is not None
        np.testing.assert_allclose(touch.point_m, [-0.2, 0.0, 0.0], atol=1e-12)
        result = probe_mesh(box, ProbeConfig(n_contacts=5), seed=0)
        assert len(result.contacts_m) == 5
    finally:
        mp.undo()
