"""OBJ.json files: the loader returns a catalogue-like object and names every bad field."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import trimesh

from heftkit.errors import DataFormatError
from heftkit.sim.object_file import load_object_file
from heftkit.sim.objects import SimObject
from heftkit.sim.statics import StaticsRobot


def _write(tmp_path: Path, **changes: Any) -> Path:
    mesh = trimesh.creation.box(extents=(0.6, 0.4, 0.3))
    mesh.apply_translation([0.0, 0.0, 0.15])
    mesh.export(tmp_path / "crate.stl")
    data: dict[str, Any] = {
        "name": "crate",
        "mesh": "crate.stl",
        "mass_kg": 12.0,
        "com_m": [0.1, 0.0, 0.1],
        "grasps": [
            {"point_m": [0.3, 0.0, 0.15], "approach": [-1.0, 0.0, 0.0]},
            {"point_m": [0.0, 0.2, 0.15], "approach": [0.0, -1.0, 0.0], "label": "long side"},
            {"point_m": [-0.2, 0.0, 0.3], "approach": [0.0, 0.0, -1.0]},
            {"point_m": [-0.3, 0.0, 0.1], "approach": [1.0, 0.0, 0.0]},
        ],
    }
    data.update(changes)
    data = {k: v for k, v in data.items() if v is not ...}
    path = tmp_path / "crate.json"
    path.write_text(json.dumps(data))
    return path


def test_a_good_file_loads_as_a_sim_object_that_a_robot_can_hold(tmp_path: Path) -> None:
    obj = load_object_file(_write(tmp_path))
    assert isinstance(obj, SimObject)
    assert obj.name == "crate" and obj.mass_kg == 12.0
    np.testing.assert_allclose(obj.com_m, [0.1, 0.0, 0.1])
    assert len(obj.grasps) == 4 and obj.grasps[1].label == "long side"
    assert obj.contains(np.array([[0.0, 0.0, 0.1], [0.0, 0.0, 0.5]])).tolist() == [True, False]
    robot = StaticsRobot(obj, 0, seed=0)
    f = np.nanmean(robot.read_wrenches(0.5).ee1.force_n, axis=0)
    assert np.linalg.norm(f) == pytest.approx(12.0 * 9.81, abs=4.0)  # bias ≤ 2 N per axis


def test_no_com_means_uniform_density(tmp_path: Path) -> None:
    obj = load_object_file(_write(tmp_path, com_m=...))
    np.testing.assert_allclose(obj.com_m, [0.0, 0.0, 0.15], atol=1e-9)


@pytest.mark.parametrize(
    ("changes", "field", "problem"),
    [
        ({"mesh": "nothere.stl"}, "mesh", "not found"),
        ({"mesh": "crate.step"}, "mesh", "must be one of"),
        ({"mass_kg": 0}, "mass_kg", "> 0"),
        ({"mass_kg": "heavy"}, "mass_kg", "number"),
        ({"name": ...}, "name", "missing"),
        ({"com_m": [1.0, 0.0, 0.1]}, "com_m", "outside the mesh's bounding box"),
        ({"com_m": [0.0, 0.0]}, "com_m", "3 finite numbers"),
        ({"grasps": []}, "grasps", "non-empty"),
        (
            {"grasps": [{"point_m": [0.32, 0.0, 0.15], "approach": [-1.0, 0.0, 0.0]}]},
            "grasps[0].point_m",
            "from the surface",
        ),
        (
            {"grasps": [{"point_m": [0.3, 0.0, 0.15], "approach": [1.0, 0.0, 0.0]}]},
            "grasps[0].approach",
            "does not point into the object",
        ),
        ({"colour": "red"}, "colour", "unknown field"),
    ],
)
def test_bad_fields_are_named(
    tmp_path: Path, changes: dict[str, Any], field: str, problem: str
) -> None:
    path = _write(tmp_path, **changes)
    with pytest.raises(DataFormatError) as err:
        load_object_file(path)
    msg = str(err.value)
    assert str(path) in msg and repr(field) in msg and problem in msg


def test_an_open_mesh_is_refused(tmp_path: Path) -> None:
    path = _write(tmp_path)
    box = trimesh.creation.box(extents=(0.6, 0.4, 0.3))
    open_box = trimesh.Trimesh(box.vertices, box.faces[:-2], process=False)
    open_box.export(tmp_path / "crate.stl")
    with pytest.raises(DataFormatError, match=r"'mesh'.*not watertight"):
        load_object_file(path)


def test_a_file_that_is_not_json_is_refused(tmp_path: Path) -> None:
    bad = tmp_path / "x.json"
    bad.write_text("{nope")
    with pytest.raises(DataFormatError, match="not valid JSON"):
        load_object_file(bad)
    with pytest.raises(DataFormatError, match="not found"):
        load_object_file(tmp_path / "missing.json")
