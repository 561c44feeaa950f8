"""The viser server's scene state: every element of a scene under its node name, elements a
scene lacks removed, the timeline's state stepping; 127.0.0.1 by default."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("viser", reason="the view is the optional [view] extra")

from heftkit.view.replay import load_trial
from heftkit.view.scene import SceneState
from heftkit.view.server import DEFAULT_HOST, NODES, ViewServer
from surfaces import sample_surface


@pytest.fixture
def server() -> Iterator[ViewServer]:
    s = ViewServer(port=0)
    try:
        yield s
    finally:
        s.close()


def _full_scene() -> SceneState:
    pts = sample_surface("sphere", 20, seed=4)
    return SceneState(
        contacts_m=pts.points_m, normals=pts.normals, free_m=pts.points_m * 1.5,
        com_m=np.zeros(3), com_cov_m2=np.eye(3) * 1e-4, gravity_ee1_mps2=np.array([0, 0, -9.81]),
        support_point_m=pts.points_m[0], support_force_n=np.array([0, 0, 50.0]),
        particles_m=pts.points_m * 1.1, particle_scores=np.linspace(0, 1, 20),
        ee2_position_m=pts.points_m[0], ee2_wxyz=np.array([1.0, 0, 0, 0]),
        f1_n=np.array([0, 0, -100.0]), tau1_nm=np.array([1.0, 0, 0]), f2_n=np.array([0, 0, 50.0]),
        tau2_nm=np.zeros(3), true_vertices_m=pts.points_m, true_faces=np.array([[0, 1, 2]]),
    )  # fmt: skip


def test_binds_to_localhost_by_default(server: ViewServer) -> None:
    assert server.host == DEFAULT_HOST == "127.0.0.1"
    assert server.url == f"http://127.0.0.1:{server.port}/" and server.port > 0


def test_a_full_scene_draws_every_node_and_a_bare_one_removes_them(server: ViewServer) -> None:
    server.show(_full_scene())
    assert set(server.nodes()) == set(NODES.values())
    server.show(SceneState())
    assert server.nodes() == [NODES["ee1"]]  # the holding hand's frame is always there


def test_the_timeline_steps_through_behaviour_states(server: ViewServer, trial_dir: Path) -> None:
    replay = load_trial(trial_dir)
    server.set_timeline(replay.frames)
    assert server.shown is replay.frames[0]
    i = server.next_state_index(0)
    assert replay.frames[i].state != replay.frames[0].state
    assert all(f.state == replay.frames[0].state for f in replay.frames[:i])
    assert server.next_state_index(len(replay.frames) - 1) == len(replay.frames) - 1
    server.seek(10**6)  # clipped to the last frame
    assert server.shown is replay.frames[-1]


def test_the_gpis_is_coloured_on_the_shared_fixed_sigma_scale() -> None:
    """The view and the mesh files colour σ with one function on one scale (issue 15): the
    same σ is the same colour whatever range the rest of the surface spans."""
    from heftkit.shape import SIGMA_COLOUR_MAX_M, sigma_colours
    from heftkit.view.server import _sigma_trimesh, sigma_legend
    from heftkit.view.surface import SurfaceMesh

    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
    faces = np.array([[0, 1, 2]])
    narrow = _sigma_trimesh(SurfaceMesh(vertices, faces, np.array([0.001, 0.002, 0.005])))
    wide = _sigma_trimesh(SurfaceMesh(vertices, faces, np.array([0.005, 0.02, 0.1])))
    c_narrow = np.asarray(narrow.visual.vertex_colors)
    c_wide = np.asarray(wide.visual.vertex_colors)
    assert np.array_equal(c_narrow[2], c_wide[0])  # 5 mm is one colour in both
    assert np.array_equal(c_wide, sigma_colours([0.005, 0.02, 0.1]))
    assert f"{1000 * SIGMA_COLOUR_MAX_M:g} mm" in sigma_legend()
