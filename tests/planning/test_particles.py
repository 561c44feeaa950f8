"""Particles uniform in the workspace box, clipped honestly to the surface model's domain."""

from __future__ import annotations

import numpy as np
import pytest
from planning_helpers import SphereSurface
from scipy import stats

from heftkit.errors import InsufficientDataError, InvalidValueError
from heftkit.planning._particles import Workspace, sample_particles
from heftkit.planning._refinement import elite_indices, propose_moves


def test_uniform_in_box() -> None:
    ws = Workspace.from_bounds([-1, 0, 2, 1, 0.5, 3])
    pts, frac = sample_particles(ws, 5000, np.random.default_rng(0))
    assert pts.shape == (5000, 3) and frac == 1.0
    assert np.all(ws.contains(pts))
    for axis in range(3):
        u = (pts[:, axis] - ws.lower_m[axis]) / (ws.upper_m[axis] - ws.lower_m[axis])
        assert stats.kstest(u, "uniform").pvalue > 1e-3


def test_domain_intersection() -> None:
    ws = Workspace.from_bounds([-1, -1, -1, 1, 1, 1])
    model = SphereSurface([0, 0, 0], 0.3, [[0, 0, 0.3]], domain_radius=0.8)
    pts, frac = sample_particles(ws, 3000, np.random.default_rng(1), model)
    assert pts.shape == (3000, 3)
    assert np.all(np.linalg.norm(pts, axis=1) <= 0.8)
    # The ball of radius 0.8 fills 4/3 π 0.8³ / 8 ≈ 26.8 % of the box.
    assert frac == pytest.approx(4 / 3 * np.pi * 0.8**3 / 8, abs=0.02)


def test_disjoint_domain_is_an_error() -> None:
    ws = Workspace.from_bounds([5, 5, 5, 6, 6, 6])
    model = SphereSurface([0, 0, 0], 0.3, [[0, 0, 0.3]], domain_radius=1.0)
    with pytest.raises(InsufficientDataError):
        sample_particles(ws, 100, np.random.default_rng(2), model)


def test_workspace_validation_and_around() -> None:
    with pytest.raises(InvalidValueError):
        Workspace.from_bounds([0, 0, 0, 1, -1, 1])
    ws = Workspace.around([[0, 0, 0], [1, 2, 3]], 0.25)
    np.testing.assert_allclose(ws.lower_m, [-0.25] * 3)
    np.testing.assert_allclose(ws.upper_m, [1.25, 2.25, 3.25])


def test_elites_and_snapped_moves() -> None:
    scores = np.array([0.1, 0.9, 0.5, 0.95, 0.2])
    valid = np.array([True, True, True, False, True])
    np.testing.assert_array_equal(elite_indices(scores, 0.5, valid), [1, 2])
    # A plane z = 0 (μ = z, ∇μ = e_z): linearised snapping lands exactly on it.
    parents = np.array([[0.0, 0.0, 0.02], [0.5, 0.0, -0.01]])

    def moves(**kw: object) -> np.ndarray:
        return propose_moves(
            parents,
            parents[:, 2],
            np.tile([0.0, 0.0, 1.0], (2, 1)),
            [1.0, 1.0],
            200,
            0.01,
            np.random.default_rng(3),
            **kw,
        )

    new = moves(max_snap_m=1.0)
    np.testing.assert_allclose(new[:, 2], 0.0, atol=1e-12)
    assert np.std(new[:, 0]) > 0.005
    unsnapped = moves(snap=False)
    assert np.std(unsnapped[:, 2]) > 0.005
    # Same draws, snap limited to 1 cm: every point moves towards the plane by at most 1 cm.
    limited = moves(max_snap_m=0.01)
    moved = unsnapped[:, 2] - limited[:, 2]
    assert np.all(np.abs(moved) <= 0.01 + 1e-12)
    assert np.all(np.abs(limited[:, 2]) <= np.abs(unsnapped[:, 2]) + 1e-12)
