"""URDF and YAML exports read back by the tools that consume them."""

import io
from pathlib import Path

import numpy as np
import pytest

from heftkit.errors import DataFormatError, InvalidValueError
from heftkit.estimation import PayloadEstimate
from heftkit.io._estimate import EstimateDocument
from heftkit.io._export import (
    box_inertia,
    mesh_inertia,
    sphere_inertia,
    urdf_text,
    write_urdf,
    yaml_text,
)
from heftkit.spatial import Transform

MASS, COM = 14.5, np.array([0.12, -0.04, 0.31])


def _doc(frame: str = "sensor", g=(0.0, 0.0, -9.80665)) -> EstimateDocument:
    est = PayloadEstimate(
        MASS,
        0.02,
        COM,
        np.diag([1e-6, 2e-6, 3e-6]),
        force_bias_n=np.array([1.0, -2.0, 0.5]),
        torque_bias_nm=np.zeros(3),
    )
    return EstimateDocument(est, np.asarray(g), frame, Transform.identity(), {})


def test_urdf_read_back_by_yourdfpy(tmp_path) -> None:
    yourdfpy = pytest.importorskip("yourdfpy")
    path = tmp_path / "payload.urdf"
    inertia = box_inertia(MASS, np.array([0.4, 0.3, 0.8]))
    write_urdf(path, _doc(), inertia)
    robot = yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=False)
    inertial = robot.robot.links[0].inertial
    assert inertial.mass == pytest.approx(MASS)
    np.testing.assert_allclose(inertial.origin[:3, 3], COM, rtol=1e-8)
    np.testing.assert_allclose(inertial.inertia, inertia.inertia_kg_m2, rtol=1e-8)
    assert "solid box 0.4 × 0.3 × 0.8 m" in path.read_text()


def test_urdf_read_back_by_mujoco(tmp_path) -> None:
    mujoco = pytest.importorskip("mujoco")
    path = tmp_path / "payload.urdf"
    inertia = box_inertia(MASS, np.array([0.4, 0.3, 0.8]))
    write_urdf(path, _doc(), inertia)
    model = mujoco.MjModel.from_xml_path(str(path))
    body = int(np.argmax(model.body_mass))
    assert model.body_mass[body] == pytest.approx(MASS)
    np.testing.assert_allclose(model.body_ipos[body], COM, rtol=1e-8)
    np.testing.assert_allclose(
        np.sort(model.body_inertia[body]), np.sort(np.diag(inertia.inertia_kg_m2)), rtol=1e-8
    )


def test_mesh_inertia_of_a_closed_box_matches_the_box_formula(tmp_path) -> None:
    import trimesh

    path = tmp_path / "box.ply"
    trimesh.creation.box(extents=[0.4, 0.3, 0.8]).apply_translation(COM).export(path)
    from_mesh = mesh_inertia(MASS, path, COM)
    np.testing.assert_allclose(
        from_mesh.inertia_kg_m2,
        box_inertia(MASS, np.array([0.4, 0.3, 0.8])).inertia_kg_m2,
        rtol=1e-6,
        atol=1e-9,
    )  # PLY stores float32
    assert (
        "closed mesh box.ply" in from_mesh.assumption
        and "from the estimated COM" in from_mesh.assumption
    )
    # in a frame rotated 90° about z the tensor is rotated (xx and yy swap)
    T = Transform.from_quat_wxyz([np.sqrt(0.5), 0, 0, np.sqrt(0.5)])
    rotated = mesh_inertia(MASS, path, T.apply(COM), T)
    np.testing.assert_allclose(
        np.diag(rotated.inertia_kg_m2)[[1, 0, 2]], np.diag(from_mesh.inertia_kg_m2), rtol=1e-9
    )
    # an open mesh falls back to its convex hull, and says so
    open_mesh = trimesh.creation.box(extents=[0.4, 0.3, 0.8])
    open_mesh.update_faces(np.arange(len(open_mesh.faces) - 1))
    open_path = tmp_path / "open.obj"
    open_mesh.export(open_path)
    assert "convex hull" in mesh_inertia(MASS, open_path, COM).assumption
    bad = tmp_path / "bad.ply"
    bad.write_bytes(b"not a mesh")
    with pytest.raises(DataFormatError):
        mesh_inertia(MASS, bad, COM)


def test_default_sphere_and_bad_shapes() -> None:
    sph = sphere_inertia(MASS)
    np.testing.assert_allclose(sph.inertia_kg_m2, 0.4 * MASS * 0.05**2 * np.eye(3))
    assert "no shape given" in urdf_text(_doc(), sph)
    with pytest.raises(InvalidValueError):
        box_inertia(MASS, np.array([0.1, 0.0, 0.1]))


def test_yaml_is_the_gravity_compensation_layout() -> None:
    from ruamel.yaml import YAML

    text = yaml_text(_doc(g=(0.0, -9.81, 0.0)), world_frame="base_link", sensor_frame="ft")
    doc = YAML(typ="safe").load(io.StringIO(text))
    params = doc["gravity_compensation"]["ros__parameters"]
    assert params["world_frame"] == "base_link" and params["sensor_frame"] == "ft"
    np.testing.assert_allclose(params["CoG"]["pos"], COM)
    np.testing.assert_allclose(params["CoG"]["force"], [0.0, -9.81 * MASS, 0.0])
    extra = doc["heftkit_payload"]
    assert extra["mass_kg"] == pytest.approx(MASS) and extra["force_bias_n"] == [1.0, -2.0, 0.5]
    np.testing.assert_allclose(extra["com_cov_m2"], np.diag([1e-6, 2e-6, 3e-6]))


def test_yaml_from_a_hand_frame_estimate_needs_the_posterior() -> None:
    with pytest.raises(InvalidValueError, match="--frame sensor"):
        yaml_text(_doc(frame="hand"), world_frame="w", sensor_frame="s")


def test_written_atomically(tmp_path) -> None:
    path = tmp_path / "sub" / "p.urdf"
    write_urdf(path, _doc(), sphere_inertia(MASS))
    assert path.read_text().startswith('<?xml version="1.0"?>') and not list(
        path.parent.glob(".p.urdf*")
    )
    assert Path(path).exists()
