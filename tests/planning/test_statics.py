"""Vectorised statics against the reference Wrench/Transform objects and hand-computed cases."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from heftkit.errors import InvalidValueError, ShapeError
from heftkit.planning._statics import (
    ee2_rotations,
    gravity_wrench,
    remainder_in_ee2,
    remainder_wrench_ee1,
    support_wrench,
    wrench_in_ee2,
    wrench_norms,
)
from heftkit.spatial import Transform, Wrench, transform_wrench

G = np.array([0.0, 0.0, -9.81])


def test_gravity_wrench_matches_point_force() -> None:
    com = np.array([0.1, -0.2, 0.3])
    ref = Wrench.point_force(4.0 * G, com)
    np.testing.assert_allclose(gravity_wrench(4.0, com, G), ref.as_vector())


def test_gravity_wrench_batched() -> None:
    rng = np.random.default_rng(1)
    masses, coms = rng.uniform(1, 5, 4), rng.normal(size=(4, 3))
    w = gravity_wrench(masses, coms, G)
    assert w.shape == (4, 6)
    for k in range(4):
        np.testing.assert_allclose(w[k], Wrench.point_force(masses[k] * G, coms[k]).as_vector())


def test_support_wrench_and_norms_match_reference() -> None:
    rng = np.random.default_rng(2)
    x, f = rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    w = support_wrench(x, f)
    for p in range(5):
        ref = Wrench.point_force(f[p], x[p])
        np.testing.assert_allclose(w[p], ref.as_vector())
        assert wrench_norms(w[p]) == pytest.approx(ref.norm())


def test_support_under_com_carries_the_whole_weight() -> None:
    mass, com = 8.0, np.array([0.2, 0.1, 0.4])
    w_g = gravity_wrench(mass, com, G)
    # Any point on the vertical line through the COM, pushing up with the full weight.
    points = com + np.outer([-0.3, 0.0, 0.25], G / np.linalg.norm(G))
    forces = np.tile(-mass * G, (3, 1))
    w_r1 = remainder_wrench_ee1(w_g, support_wrench(points, forces))
    np.testing.assert_allclose(w_r1, 0.0, atol=1e-12)


def test_support_at_ee1_changes_no_torque() -> None:
    mass, com = 5.0, np.array([0.3, 0.0, 0.1])
    w_g = gravity_wrench(mass, com, G)
    forces = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 20.0], [3.0, -2.0, 7.0]])
    w_r1 = remainder_wrench_ee1(w_g, support_wrench(np.zeros((3, 3)), forces))
    np.testing.assert_allclose(w_r1[:, 3:], np.tile(-w_g[3:], (3, 1)))
    np.testing.assert_allclose(w_r1[0], -w_g)  # no force: nothing changes at all
    np.testing.assert_allclose(w_r1[:, :3], -w_g[:3] - forces)


def test_hand_computed_lever() -> None:
    # 10 kg at 0.5 m along x, g = -z: EE1 carries 98.1 N and 49.05 N·m; a push of half the
    # weight at 1 m along x cancels the torque and halves the force.
    w_g = gravity_wrench(10.0, [0.5, 0, 0], G)
    assert wrench_norms(-w_g) == pytest.approx(98.1 + 49.05)
    w_r1 = remainder_wrench_ee1(w_g, support_wrench([[1.0, 0, 0]], [[0, 0, 49.05]]))
    np.testing.assert_allclose(w_r1[0], [0, 0, 49.05, 0, 0, 0], atol=1e-12)


def test_ee2_rotations_are_frames_with_z_along_normal() -> None:
    rng = np.random.default_rng(3)
    n = rng.normal(size=(50, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    n[0] = [1.0, 0.0, 0.0]
    n[1] = [0.0, 0.0, -1.0]
    R = ee2_rotations(n)
    np.testing.assert_allclose(
        np.einsum("pji,pjk->pik", R, R), np.tile(np.eye(3), (50, 1, 1)), atol=1e-12
    )
    np.testing.assert_allclose(np.linalg.det(R), 1.0)
    np.testing.assert_allclose(R[:, :, 2], n, atol=1e-12)


def test_ee2_rotations_reject_non_unit() -> None:
    with pytest.raises(InvalidValueError):
        ee2_rotations([[0.0, 0.0, 2.0]])


def test_wrench_in_ee2_matches_transform_wrench_and_round_trips() -> None:
    rng = np.random.default_rng(4)
    rots = Rotation.random(6, random_state=5)
    x = rng.normal(size=(6, 3))
    w = rng.normal(size=(6, 6))
    R = rots.as_matrix()
    got = wrench_in_ee2(w, x, R)
    for p in range(6):
        T = Transform(rots[p], x[p])
        ref = transform_wrench(T, Wrench.from_vector(w[p]))
        np.testing.assert_allclose(got[p], ref.as_vector(), atol=1e-12)
        back = transform_wrench(T.inverse(), Wrench.from_vector(got[p]))
        np.testing.assert_allclose(back.as_vector(), w[p], atol=1e-12)
    # Rotating the EE2 frame about its origin leaves both norms unchanged.
    rotated = wrench_in_ee2(w, x, np.tile(np.eye(3), (6, 1, 1)))
    np.testing.assert_allclose(
        np.linalg.norm(got[:, :3], axis=1), np.linalg.norm(rotated[:, :3], axis=1)
    )
    np.testing.assert_allclose(
        np.linalg.norm(got[:, 3:], axis=1), np.linalg.norm(rotated[:, 3:], axis=1)
    )


def test_contact_wrench_in_ee2_has_no_torque() -> None:
    rng = np.random.default_rng(6)
    x = rng.normal(size=(8, 3))
    n = rng.normal(size=(8, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    s = rng.uniform(0, 30, 8)
    w2 = wrench_in_ee2(support_wrench(x, s[:, None] * n), x, ee2_rotations(n))
    np.testing.assert_allclose(w2[:, 3:], 0.0, atol=1e-12)
    np.testing.assert_allclose(w2[:, :3], np.c_[np.zeros((8, 2)), s], atol=1e-12)
    np.testing.assert_allclose(wrench_norms(w2), s)


def test_paper_remainder_at_ee1_origin_is_the_remainder() -> None:
    w_g = gravity_wrench(3.0, [0.1, 0.2, 0.3], G)
    f = np.array([[0.0, 0.0, 10.0]])
    lit = remainder_in_ee2(w_g, np.zeros((1, 3)), f, np.eye(3)[None])
    np.testing.assert_allclose(lit, remainder_wrench_ee1(w_g, support_wrench(np.zeros((1, 3)), f)))


def test_shape_errors() -> None:
    with pytest.raises(ShapeError):
        support_wrench(np.zeros((3, 3)), np.zeros((2, 3)))
    with pytest.raises(ShapeError):
        wrench_norms(np.zeros((4, 5)))
    with pytest.raises(ShapeError):
        gravity_wrench([1.0, 2.0], np.zeros((3, 3)), G)
