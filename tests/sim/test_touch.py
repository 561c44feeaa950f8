"""The simulated guarded move on a mesh."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from heftkit.behaviour import Toucher
from heftkit.errors import InvalidValueError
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
