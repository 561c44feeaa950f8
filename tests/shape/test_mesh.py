"""Zero-level-set meshing: geometry, orientation, σ, the banded grid, export formats."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

from heftkit.errors import ConfigError, DataFormatError, InsufficientDataError, InvalidValueError
from heftkit.shape import (
    GPIS,
    MESH_FORMATS,
    R_GLTF_FRAME,
    SIGMA_COLOUR_MAX_M,
    GPISConfig,
    MeshConfig,
    chamfer_distance,
    export_mesh,
    extract_mesh,
    read_mesh,
    sigma_colours,
)
from heftkit.sim.objects import get_object
from heftkit.sim.probe import ProbeConfig, probe_object
from surfaces import TwoBalls


def test_two_balls_are_meshed_accurately_and_outward() -> None:
    model = TwoBalls()
    mesh = extract_mesh(model, config=MeshConfig(resolution=48))
    assert mesh.is_watertight
    assert len(mesh.split(only_watertight=False)) == 2
    assert mesh.volume == pytest.approx(2 * 4 / 3 * np.pi * 0.1**3, rel=0.01)  # > 0: outward
    truth = trimesh.util.concatenate(
        [trimesh.creation.icosphere(5, 0.1).apply_translation(c) for c in model.c]
    )
    assert chamfer_distance(mesh, truth) < 5e-4
    # Outward normals point away from the nearest ball centre.
    nearest = model.c[
        np.argmin(np.linalg.norm(mesh.vertices[:, None] - model.c[None], axis=2), axis=1)
    ]
    assert np.all(np.einsum("ij,ij->i", mesh.vertex_normals, mesh.vertices - nearest) > 0)


def test_sigma_is_evaluated_at_the_vertices_and_coloured() -> None:
    model = TwoBalls()
    mesh = extract_mesh(model, config=MeshConfig(resolution=32))
    sigma = mesh.vertex_attributes["sigma"]
    expected = 0.01 + 0.1 * (mesh.vertices[:, 0] - model.bounds_m_[0, 0])
    assert np.allclose(sigma, expected)
    colours = np.asarray(mesh.visual.vertex_colors)
    lo, hi = np.argmin(sigma), np.argmax(sigma)
    assert not np.array_equal(colours[lo], colours[hi])
    plain = extract_mesh(model, config=MeshConfig(resolution=32, with_sigma=False))
    assert "sigma" not in plain.vertex_attributes
    assert np.allclose(plain.vertices, mesh.vertices)


@pytest.mark.parametrize("step", [2, 3, 4, 7])
def test_banded_grid_gives_the_dense_mesh_with_fewer_queries(step: int) -> None:
    dense_model, band_model = TwoBalls(), TwoBalls()
    dense = extract_mesh(
        dense_model, config=MeshConfig(resolution=41, coarse_step=1, with_sigma=False)
    )
    band = extract_mesh(
        band_model, config=MeshConfig(resolution=41, coarse_step=step, with_sigma=False)
    )
    assert np.array_equal(dense.faces, band.faces)
    assert np.allclose(dense.vertices, band.vertices, atol=1e-12)
    if step <= 4:  # with coarser steps the dilated band covers this small grid entirely
        assert band_model.n_queries < 0.8 * dense_model.n_queries


def test_explicit_bounds_and_frame_are_respected() -> None:
    model = TwoBalls()
    shift = np.array([5.0, -2.0, 1.0])

    class Shifted(TwoBalls):
        def predict(self, q, return_var=True, return_grad=False):  # type: ignore[no-untyped-def]
            return super().predict(q - shift, return_var, return_grad)

    moved = extract_mesh(
        Shifted(), bounds_m=model.bounds_m_ + shift, config=MeshConfig(resolution=32)
    )
    base = extract_mesh(model, config=MeshConfig(resolution=32))
    moved.apply_translation(-shift)
    assert len(moved.faces) == len(base.faces)
    gap, _ = cKDTree(base.vertices).query(moved.vertices)
    assert np.max(gap) < 1e-9


def test_the_suggested_box_grows_until_the_solid_is_closed() -> None:
    model = TwoBalls()
    model.bounds_m_ = np.array([[-0.3, -0.2, -0.05], [0.3, 0.2, 0.2]])  # cuts both balls
    cut = extract_mesh(model, bounds_m=model.bounds_m_, config=MeshConfig(resolution=40))
    assert cut.bounds[0, 2] == pytest.approx(-0.05) and not cut.is_watertight
    closed = extract_mesh(model, config=MeshConfig(resolution=40))
    assert closed.is_watertight
    assert closed.bounds[0, 2] == pytest.approx(-0.1, abs=0.01)
    never = extract_mesh(model, config=MeshConfig(resolution=40, max_grow=0))
    assert np.allclose(never.bounds, cut.bounds)


def test_no_zero_crossing_is_a_clear_error() -> None:
    model = TwoBalls()
    with pytest.raises(InsufficientDataError, match="no zero crossing"):
        extract_mesh(model, bounds_m=[[1.0, 1.0, 1.0], [2.0, 2.0, 2.0]])  # all outside
    with pytest.raises(InsufficientDataError, match="no zero crossing"):
        extract_mesh(model, bounds_m=[[-0.16, -0.01, -0.01], [-0.14, 0.01, 0.01]])  # all inside


def test_config_is_validated() -> None:
    with pytest.raises(ConfigError, match="resolution"):
        MeshConfig(resolution=2)
    with pytest.raises(ConfigError, match="coarse_step"):
        MeshConfig(coarse_step=0)
    with pytest.raises(ConfigError, match="colormap"):
        MeshConfig(colormap="no-such-map")


@pytest.mark.parametrize("suffix", MESH_FORMATS)
def test_export_round_trips_each_format(tmp_path: Path, suffix: str) -> None:
    mesh = extract_mesh(TwoBalls(), config=MeshConfig(resolution=24))
    path = tmp_path / f"mesh{suffix}"
    export_mesh(mesh, path)
    back = read_mesh(path)
    assert len(back.faces) == len(mesh.faces)
    assert np.allclose(np.sort(back.vertices, axis=0), np.sort(mesh.vertices, axis=0), atol=1e-5)
    assert back.visual.kind == "vertex"
    assert [p.name for p in tmp_path.iterdir()] == [path.name]
    if suffix == ".ply":
        assert b"property double sigma" in path.read_bytes()[:1000]


def test_unknown_extension_lists_the_valid_ones(tmp_path: Path) -> None:
    mesh = extract_mesh(TwoBalls(), config=MeshConfig(resolution=16))
    with pytest.raises(ConfigError, match=r"'\.stl'.*valid: \.ply, \.obj, \.glb"):
        export_mesh(mesh, tmp_path / "m.stl")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(("name", "tolerance"), [("sphere", 0.01), ("box", 0.015)])
def test_gpis_mesh_recovers_simple_shapes(name: str, tolerance: float) -> None:
    obj = get_object(name)
    probe = probe_object(obj, ProbeConfig(n_contacts=60, n_free_rays=10), seed=0)
    gp = GPIS(GPISConfig()).fit(probe.contacts_m, probe.normals, free_m=probe.free_m)
    mesh = extract_mesh(gp, gp.bounds_m_, MeshConfig(resolution=48))
    assert mesh.is_watertight
    assert chamfer_distance(obj.mesh, mesh, n_samples=4000) < tolerance * obj.bbox_diagonal_m
    # σ on the surface is smallest near the contacts.
    sigma = mesh.vertex_attributes["sigma"]
    d = np.min(np.linalg.norm(mesh.vertices[:, None] - probe.contacts_m[None], axis=2), axis=1)
    assert np.corrcoef(d, sigma)[0, 1] > 0.5


@pytest.mark.parametrize("name", ["chair", "truss"])
def test_banded_grid_matches_dense_on_gpis_of_thin_shapes(name: str) -> None:
    obj = get_object(name)
    probe = probe_object(obj, ProbeConfig(n_contacts=40, n_free_rays=10), seed=0)
    gp = GPIS(GPISConfig()).fit(probe.contacts_m, probe.normals, free_m=probe.free_m)
    dense = extract_mesh(
        gp, gp.bounds_m_, MeshConfig(resolution=48, coarse_step=1, with_sigma=False)
    )
    band = extract_mesh(gp, gp.bounds_m_, MeshConfig(resolution=48, with_sigma=False))
    assert np.array_equal(dense.faces, band.faces)
    assert np.allclose(dense.vertices, band.vertices, atol=1e-12)


def _tall_box() -> trimesh.Trimesh:
    """A box 0.1 × 0.2 × 0.6 m standing on z = 0.1 (z-up, like heftkit's frames)."""
    box = trimesh.creation.box((0.1, 0.2, 0.6))
    box.apply_translation([0.3, 0.05, 0.4])
    return box


def test_glb_is_written_y_up_and_read_back_in_the_frame(tmp_path: Path) -> None:
    """glTF is y-up: a z-up object's height must be the GLB's y, or viewers lay it down."""
    box = _tall_box()
    before = box.vertices.copy()
    export_mesh(box, tmp_path / "b.glb")
    assert np.array_equal(box.vertices, before)  # the caller's mesh is not turned
    raw = trimesh.load(tmp_path / "b.glb", force="mesh", process=False)
    assert np.allclose(raw.extents, [0.1, 0.6, 0.2])  # height (z, 0.6 m) is now y
    assert np.allclose(raw.vertices, before @ R_GLTF_FRAME.T, atol=1e-6)
    assert np.allclose(raw.bounds[:, 1], box.bounds[:, 2]) and raw.volume > 0  # not mirrored
    assert np.allclose(R_GLTF_FRAME @ [0, 0, 1], [0, 1, 0])  # z → y
    assert np.allclose(R_GLTF_FRAME @ [0, 1, 0], [0, 0, -1])  # y → −z
    assert np.linalg.det(R_GLTF_FRAME) == pytest.approx(1.0)
    assert np.allclose(read_mesh(tmp_path / "b.glb").vertices, before, atol=1e-6)
    for suffix in (".ply", ".obj"):  # these stay in the mesh's own frame
        export_mesh(box, tmp_path / f"b{suffix}")
        raw = trimesh.load(tmp_path / f"b{suffix}", force="mesh", process=False)
        assert np.allclose(raw.bounds, box.bounds, atol=1e-6)


def test_read_mesh_refuses_what_is_not_a_mesh(tmp_path: Path) -> None:
    path = tmp_path / "x.ply"
    path.write_text("not a mesh")
    with pytest.raises(DataFormatError, match=r"x\.ply"):
        read_mesh(path)


def test_sigma_colours_are_on_one_fixed_scale() -> None:
    """Two meshes' colours compare: the same σ is the same colour whatever else is on them."""
    a = sigma_colours([0.0, 0.005, 0.01])
    b = sigma_colours([0.005, 0.02, 0.05])
    assert np.array_equal(a[1], b[0])  # 5 mm is 5 mm on both
    assert a.shape == (3, 4) and a.dtype == np.uint8
    top = sigma_colours([SIGMA_COLOUR_MAX_M, 1.0])
    assert np.array_equal(top[0], top[1])  # clipped at the top of the scale
    assert not np.array_equal(a[0], top[0])
    assert SIGMA_COLOUR_MAX_M == MeshConfig().sigma_color_max_m == 0.03
    assert np.array_equal(sigma_colours([0.01], 0.02), sigma_colours([0.015], 0.03))
    with pytest.raises(InvalidValueError, match="nan"):
        sigma_colours([0.01, np.nan])
    with pytest.raises(InvalidValueError, match=r"-0\.1"):
        sigma_colours([-0.1])
    with pytest.raises(InvalidValueError, match="sigma_max_m"):
        sigma_colours([0.1], 0.0)
    with pytest.raises(ConfigError, match="no-such-map"):
        sigma_colours([0.1], colormap="no-such-map")


def test_mesh_colours_use_the_fixed_scale_unless_told_otherwise() -> None:
    model = TwoBalls()
    mesh = extract_mesh(model, config=MeshConfig(resolution=24))
    sigma = mesh.vertex_attributes["sigma"]
    assert np.array_equal(np.asarray(mesh.visual.vertex_colors), sigma_colours(sigma))
    relative = extract_mesh(model, config=MeshConfig(resolution=24, sigma_color_max_m=None))
    assert np.array_equal(
        np.asarray(relative.visual.vertex_colors), sigma_colours(sigma, float(sigma.max()))
    )
