"""The probing simulator: hits on the surface with outward normals, free points outside."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from heftkit.errors import ConfigError, InsufficientDataError
from heftkit.io._contacts import read_contacts
from heftkit.sim.objects import get_object
from heftkit.sim.probe import ProbeConfig, probe_mesh, probe_object, write_probe_set
from heftkit.spatial import Transform


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), name=st.sampled_from(["box", "chair", "l_bracket"]))
def test_contacts_lie_on_the_surface_with_outward_normals(seed: int, name: str) -> None:
    obj = get_object(name)
    r = probe_object(obj, ProbeConfig(n_contacts=20, n_free_rays=5), seed=seed)
    assert r.contacts_m.shape == (20, 3) and r.normals.shape == (20, 3)
    _, dist, _ = obj.mesh.nearest.on_surface(r.contacts_m)
    assert np.max(dist) < 1e-6
    assert np.allclose(np.linalg.norm(r.normals, axis=1), 1.0)
    assert not np.any(obj.contains(r.contacts_m + 2e-3 * r.normals))
    assert np.all(obj.contains(r.contacts_m - 2e-3 * r.normals))
    # Each contact is the first hit of its ray, approached against the normal.
    hits_dirs = r.ray_directions[:20]
    assert np.all(np.einsum("ij,ij->i", hits_dirs, r.normals) < 0)
    # Free points are outside the solid.
    assert r.free_m.shape == (5 * 4, 3)
    assert not np.any(obj.contains(r.free_m))


def test_free_points_along_the_approach_stay_outside_and_short_of_the_contact() -> None:
    obj = get_object("stool")
    cfg = ProbeConfig(n_contacts=30, n_free_rays=0, approach_free_points=3)
    r = probe_object(obj, cfg, seed=3)
    assert r.free_m.shape == (90, 3)
    assert not np.any(obj.contains(r.free_m))
    origins = np.repeat(r.ray_origins_m[:30], 3, axis=0)
    contacts = np.repeat(r.contacts_m, 3, axis=0)
    assert np.all(
        np.linalg.norm(r.free_m - origins, axis=1)
        <= np.linalg.norm(contacts - origins, axis=1) - cfg.approach_standoff_m + 1e-12
    )


def test_probing_is_deterministic_by_seed() -> None:
    mesh = get_object("pallet").mesh
    a = probe_mesh(mesh, seed=7)
    b = probe_mesh(mesh, seed=7)
    c = probe_mesh(mesh, seed=8)
    assert np.array_equal(a.contacts_m, b.contacts_m) and np.array_equal(a.free_m, b.free_m)
    assert not np.array_equal(a.contacts_m, c.contacts_m)


def test_probes_come_from_all_directions() -> None:
    r = probe_mesh(trimesh.creation.icosphere(3, 0.3), ProbeConfig(n_contacts=200), seed=0)
    # Normals of a sphere's contacts spread over the whole sphere: mean resultant small.
    assert np.linalg.norm(r.normals.mean(axis=0)) < 0.2
    octants = {tuple(s) for s in (np.sign(r.normals) > 0).astype(int)}
    assert len(octants) == 8


def test_noise_moves_points_and_tilts_normals_by_the_asked_amount() -> None:
    mesh = trimesh.creation.box((0.5, 0.5, 0.5))
    clean = probe_mesh(mesh, ProbeConfig(n_contacts=400), seed=2)
    noisy = probe_mesh(
        mesh, ProbeConfig(n_contacts=400, position_noise_m=0.003, normal_noise_rad=0.05), seed=2
    )
    assert np.array_equal(clean.free_m, noisy.free_m)
    shift = noisy.contacts_m - clean.contacts_m
    assert np.std(shift) == pytest.approx(0.003, rel=0.1)
    angle = np.arccos(np.clip(np.einsum("ij,ij->i", clean.normals, noisy.normals), -1, 1))
    # |Gaussian tilt| has RMS = sigma.
    assert np.sqrt(np.mean(angle**2)) == pytest.approx(0.05, rel=0.15)
    assert np.allclose(np.linalg.norm(noisy.normals, axis=1), 1.0)


def test_transform_into_another_frame() -> None:
    obj = get_object("l_bracket")
    T = Transform(Rotation.from_euler("xyz", [0.3, -0.2, 1.0]), np.array([0.1, -0.5, 0.2]))
    local = probe_object(obj, seed=4)
    moved = probe_object(obj, seed=4, T_frame_object=T)
    assert np.allclose(moved.contacts_m, T.apply(local.contacts_m))
    assert np.allclose(moved.normals, T.rotation.apply(local.normals))
    assert np.allclose(moved.free_m, T.apply(local.free_m))
    back = T.inverse().apply(moved.contacts_m)
    assert np.allclose(back, local.contacts_m)


def test_write_probe_set_round_trips_and_records_truth(tmp_path) -> None:  # type: ignore[no-untyped-def]
    obj = get_object("chair")
    T = Transform(Rotation.from_euler("z", 0.5), np.array([0.0, 0.0, -0.3]))
    cfg = ProbeConfig(n_contacts=15, n_free_rays=3)
    r = probe_object(obj, cfg, seed=5, T_frame_object=T)
    csv_path, truth_path, mesh_path = tmp_path / "c.csv", tmp_path / "t.json", tmp_path / "t.ply"
    write_probe_set(
        r, csv_path, truth_path, obj=obj, T_frame_object=T, mesh_path=mesh_path, seed=5, config=cfg
    )
    data = read_contacts(csv_path)
    assert np.array_equal(data.contacts_m, r.contacts_m)
    assert np.array_equal(data.normals, r.normals)
    assert np.array_equal(data.free_m, r.free_m)
    assert np.array_equal(data.free_segments_m, r.free_segments_m) and data.n_free_segments > 0
    truth = json.loads(truth_path.read_text())
    assert truth["shape"] == "chair" and truth["mass_kg"] == 25.0 and truth["seed"] == 5
    assert truth["n_contacts"] == 15 and truth["n_free"] == 12
    assert truth["n_free_segments"] == data.n_free_segments
    assert np.allclose(truth["T_frame_object"], T.as_matrix())
    true_mesh = trimesh.load(mesh_path, force="mesh")
    _, dist, _ = true_mesh.nearest.on_surface(data.contacts_m)
    assert np.max(dist) < 1e-5  # the exported mesh is in the CSV's frame


def test_bad_settings_and_impossible_requests() -> None:
    with pytest.raises(ConfigError, match="n_contacts"):
        ProbeConfig(n_contacts=0)
    with pytest.raises(ConfigError, match="position_noise_m"):
        ProbeConfig(position_noise_m=-1.0)
    with pytest.raises(ConfigError, match="origin_radius_factor"):
        ProbeConfig(origin_radius_factor=0.5)
    # A zero aim margin still misses sometimes, but so few rays cannot give 50 misses.
    with pytest.raises(InsufficientDataError, match="max_rays"):
        probe_mesh(trimesh.creation.box(), ProbeConfig(n_free_rays=50, max_rays=20), seed=0)


def test_mesh_is_written_without_a_truth_file(tmp_path: Path) -> None:
    """``simulate-probe OBJ --mesh TRUE.ply`` used to write nothing unless --truth was given."""
    from heftkit.cli import main

    mesh_path, csv_path = tmp_path / "true.ply", tmp_path / "c.csv"
    rc = main(["simulate-probe", "box", "--contacts", "5", "--out", str(csv_path),
               "--mesh", str(mesh_path)])  # fmt: skip
    assert rc == 0 and csv_path.exists()
    mesh = trimesh.load(mesh_path)
    assert len(mesh.faces) > 0 and mesh.is_watertight


def test_mesh_path_without_an_object_is_a_config_error(tmp_path: Path) -> None:
    result = probe_object(get_object("box"), ProbeConfig(n_contacts=3), seed=0)
    with pytest.raises(ConfigError, match="needs obj"):
        write_probe_set(result, tmp_path / "c.csv", mesh_path=tmp_path / "m.ply")


def test_free_segments_stay_outside_and_stop_short_of_their_contacts() -> None:
    obj = get_object("stool")
    cfg = ProbeConfig(n_contacts=20, n_free_rays=5)
    r = probe_object(obj, cfg, seed=2)
    seg = r.free_segments_m
    assert seg.ndim == 3 and seg.shape[1:] == (2, 3) and 20 <= len(seg) <= 25
    t = np.linspace(0.0, 1.0, 50)[None, :, None]
    samples = (seg[:, :1] + t * (seg[:, 1:] - seg[:, :1])).reshape(-1, 3)
    assert not np.any(obj.contains(samples))  # every segment is free space
    # a hit's segment ends approach_standoff_m before its contact, on the probe's line
    end, contact = seg[:20, 1], r.contacts_m
    assert np.allclose(np.linalg.norm(contact - end, axis=1), cfg.approach_standoff_m)
    d = r.ray_directions[:20]
    assert np.allclose(np.einsum("ij,ij->i", contact - end, d), cfg.approach_standoff_m)
    assert r.as_contact_set().n_free_segments == len(seg)


def test_free_segments_move_with_the_frame() -> None:
    obj = get_object("l_bracket")
    T = Transform(Rotation.from_euler("xyz", [0.3, -0.2, 1.0]), np.array([0.1, -0.5, 0.2]))
    local = probe_object(obj, seed=4)
    moved = probe_object(obj, seed=4, T_frame_object=T)
    assert moved.free_segments_m.shape == local.free_segments_m.shape
    assert np.allclose(
        moved.free_segments_m, T.apply(local.free_segments_m.reshape(-1, 3)).reshape(-1, 2, 3)
    )
