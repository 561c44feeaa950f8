"""Zero-level-set meshing: geometry, orientation, σ, the banded grid, export formats."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

from heftkit.errors import ConfigError, InsufficientDataError
from heftkit.shape import (
    GPIS,
    MESH_FORMATS,
    GPISConfig,
    MeshConfig,
    chamfer_distance,
    export_mesh,
    extract_mesh,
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
    back = trimesh.load(path, force="mesh", process=False)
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
