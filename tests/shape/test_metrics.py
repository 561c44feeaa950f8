"""Shape metrics on cases with known answers."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from scipy.integrate import quad

from heftkit.errors import ConfigError, InvalidValueError
from heftkit.shape._metrics import (
    SurfaceQuery,
    chamfer_distance,
    normal_consistency,
    score_shape,
    volumetric_iou,
)

R = 0.25


def _sphere(shift: float = 0.0) -> trimesh.Trimesh:
    return trimesh.creation.icosphere(subdivisions=5, radius=R).apply_translation([shift, 0, 0])


def _ball(center: float):  # type: ignore[no-untyped-def]
    return lambda p: np.linalg.norm(p - [center, 0, 0], axis=1) <= R


def test_identical_meshes_score_perfectly() -> None:
    box = trimesh.creation.box((0.4, 0.3, 0.2))
    assert chamfer_distance(box, box.copy()) < 1e-6
    assert normal_consistency(box, box.copy()) == pytest.approx(1.0, abs=1e-3)
    assert chamfer_distance(_sphere(), _sphere()) < 1e-6
    assert volumetric_iou(_ball(0), _ball(0), [[-0.3] * 3, [0.3] * 3]) == 1.0


def test_shifted_sphere_has_the_analytic_chamfer_distance() -> None:
    d = 0.05
    # d(p, B) = | |p - c_B| - r | for p = r u on A; cos(angle) is uniform on [-1, 1].
    expected = quad(lambda t: 0.5 * abs(np.sqrt(R**2 + d**2 - 2 * R * d * t) - R), -1, 1)[0]
    got = chamfer_distance(_sphere(), _sphere(d), n_samples=20_000)
    assert got == pytest.approx(expected, rel=0.01)
    assert chamfer_distance(_sphere(d), _sphere()) == pytest.approx(expected, rel=0.01)


def test_concentric_spheres_chamfer_is_the_radius_gap() -> None:
    small = trimesh.creation.icosphere(5, 0.2)
    assert chamfer_distance(small, _sphere()) == pytest.approx(0.05, rel=0.005)


def test_shifted_sphere_iou_matches_the_lens_volume() -> None:
    d = 0.1
    lens = np.pi * (4 * R + d) * (2 * R - d) ** 2 / 12
    ball = 4 / 3 * np.pi * R**3
    expected = lens / (2 * ball - lens)
    bounds = [[-R, -R, -R], [R + d, R, R]]
    got = volumetric_iou(_ball(0), _ball(d), bounds, n_samples=200_000, seed=1)
    assert got == pytest.approx(expected, abs=0.005)
    assert volumetric_iou(_ball(0), _ball(3.0), bounds) == 0.0
    # A mesh works as a membership test too (slow: ray parity, so a coarse sphere here).
    coarse = trimesh.creation.icosphere(subdivisions=2, radius=R)
    inscribed = coarse.volume / ball  # the icosphere lies inside the ball: IoU = volume ratio
    got = volumetric_iou(coarse, _ball(0), bounds, n_samples=2_000)
    assert got == pytest.approx(inscribed, abs=0.015)


def test_normal_consistency_drops_for_a_rotated_box() -> None:
    box = trimesh.creation.box((0.4, 0.4, 0.4))
    turned = box.copy().apply_transform(
        trimesh.transformations.rotation_matrix(np.pi / 4, [0, 0, 1])
    )
    nc = normal_consistency(box, turned)
    assert 0.7 < nc < 0.95
    assert normal_consistency(box, box.copy()) > nc


def test_surface_query_finds_exact_nearest_points() -> None:
    box = trimesh.creation.box((1.0, 1.0, 1.0))
    q = SurfaceQuery(box, 2000)
    pts = np.array([[2.0, 0.1, 0.2], [0.0, 0.0, 0.4], [1.0, 1.0, 1.0]])
    closest, dist, _ = q.nearest(pts)
    assert np.allclose(closest, [[0.5, 0.1, 0.2], [0, 0, 0.5], [0.5, 0.5, 0.5]], atol=1e-9)
    assert np.allclose(dist, [1.5, 0.1, np.sqrt(3) / 2])


def test_score_shape_bundles_the_metrics() -> None:
    s = score_shape(_sphere(), _sphere(0.05), truth_inside=_ball(0), estimate_inside=_ball(0.05))
    assert s.chamfer_frac == pytest.approx(s.chamfer_m / np.linalg.norm(_sphere().extents))
    assert 0.5 < s.iou < 0.9 and 0.9 < s.normal_consistency < 1.0


def test_bad_arguments() -> None:
    with pytest.raises(ConfigError, match="n_samples"):
        chamfer_distance(_sphere(), _sphere(), n_samples=0)
    with pytest.raises(InvalidValueError, match="bounds_m"):
        volumetric_iou(_ball(0), _ball(0), [[0, 0, 0], [0, 1, 1]])
    with pytest.raises(InvalidValueError, match="no surface"):
        chamfer_distance(trimesh.Trimesh(), _sphere())
