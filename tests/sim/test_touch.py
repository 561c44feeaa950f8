"""The simulated guarded move on a mesh."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from heftkit.behaviour import Toucher
from heftkit.errors import CollisionError, InvalidValueError
from heftkit.sim.objects import get_object
from heftkit.sim.touch import MeshToucher
from heftkit.spatial import Transform


def test_touch_meets_the_box_face_with_its_outward_normal() -> None:
    toucher = MeshToucher(trimesh.creation.box(extents=(0.4, 0.4, 0.4)))
    assert isinstance(toucher, Toucher)
    t = toucher.touch(np.array([0.05, -0.03, -0.5]), np.array([0.0, 0.0, 1.0]), 0.5)
    assert t is not None
    np.testing.assert_allclose(t.point_m, [0.05, -0.03, -0.2], atol=1e-9)
    np.testing.assert_allclose(t.normal, [0.0, 0.0, -1.0], atol=1e-9)
    assert toucher.n_touches == 1


def test_free_paths_and_reach() -> None:
    toucher = MeshToucher(trimesh.creation.box(extents=(0.4, 0.4, 0.4)))
    assert toucher.touch(np.array([0.5, 0.0, -0.5]), np.array([0.0, 0.0, 1.0]), 2.0) is None
    # The face is 0.3 m away: out of a 0.2 m reach.
    assert toucher.touch(np.array([0.0, 0.0, -0.5]), np.array([0.0, 0.0, 1.0]), 0.2) is None
    with pytest.raises(InvalidValueError, match="unit vector"):
        toucher.touch(np.zeros(3), np.array([0.0, 0.0, 2.0]), 1.0)


def test_from_object_places_the_mesh() -> None:
    obj = get_object("box")
    T = Transform(translation_m=np.array([1.0, 2.0, 3.0]))
    toucher = MeshToucher.from_object(obj, T)
    np.testing.assert_allclose(toucher.mesh.bounds, obj.mesh.bounds + np.array([1.0, 2.0, 3.0]))


def test_a_touch_from_inside_is_a_collision_never_a_contact_or_free() -> None:
    # Issue 9 §5: from inside a box the ray met the exit face, normal along the travel.
    toucher = MeshToucher(trimesh.creation.box(extents=(0.4, 0.4, 0.4)))
    with pytest.raises(CollisionError, match="inside"):
        toucher.touch(np.array([0.0, 0.0, 0.1]), np.array([0.0, 0.0, 1.0]), 0.5)
    with pytest.raises(CollisionError, match="inside"):
        toucher.touch(np.array([0.0, 0.0, 0.1]), np.array([0.0, 0.0, 1.0]), 0.01)
    assert toucher.n_touches == 0


def test_a_contact_whose_normal_follows_the_travel_is_rejected() -> None:
    # A mesh with its faces turned inside out: from "outside" the first face met points
    # along the travel, which no real contact does.
    box = trimesh.creation.box(extents=(0.4, 0.4, 0.4))
    flipped = trimesh.Trimesh(box.vertices, box.faces[:, ::-1], process=False)
    toucher = MeshToucher(flipped)
    with pytest.raises(CollisionError, match="inside-out"):
        toucher.touch(np.array([0.0, 0.0, -0.5]), np.array([0.0, 0.0, 1.0]), 0.5)
