"""Greedy mirror-plane acceptance (heftkit.shape._model.symmetry_greedy, GPISConfig.
symmetry_acceptance)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from heftkit.errors import ConfigError
from heftkit.shape import GPIS, GPISConfig, MeshConfig, chamfer_distance, extract_mesh
from heftkit.shape._model.build import build_posterior, mirrored_posterior, scored_candidates
from heftkit.shape._model.symmetry import MirrorPlane, choose_planes, plane_accepted
from heftkit.shape._model.symmetry_greedy import greedy_planes
from heftkit.sim.probe import ProbeConfig, ProbeResult, probe_object
from heftkit.sim.shapes import generated_object

GREEDY = GPISConfig(symmetry="detect")
AT_ONCE = replace(GREEDY, symmetry_acceptance="at_once")


def _bench_probe() -> tuple[object, ProbeResult]:
    """Bench-32 of the generated set (mirror-symmetric about x = 0 and y = 0), probed 15
    times, seed 1: the at-once test accepts only its left-right plane."""
    obj = generated_object(32)
    return obj, probe_object(obj, ProbeConfig(n_contacts=15, approach_free_points=12), seed=1)


def _chamfer_pct(obj: object, gp: GPIS) -> float:
    mesh = extract_mesh(gp, None, MeshConfig(resolution=40, with_sigma=False))
    truth = obj.mesh  # type: ignore[attr-defined]
    diag = obj.bbox_diagonal_m  # type: ignore[attr-defined]
    return 100.0 * chamfer_distance(truth, mesh, n_samples=2000, seed=0) / diag


def test_greedy_adds_the_plane_the_real_evidence_alone_refuses() -> None:
    """With the left-right plane's copies in the model, the front-back plane x = 0 passes;
    the mirrored model is much closer to the truth (measured 4.2 -> 2.3 %)."""
    obj, p = _bench_probe()
    at_once = GPIS(AT_ONCE).fit(p.contacts_m, p.normals, free_m=p.free_m)
    greedy = GPIS(GREEDY).fit(p.contacts_m, p.normals, free_m=p.free_m)
    first = at_once.symmetry_planes_
    assert first.shape == (1, 4) and abs(first[0, 1]) > 0.999  # y: left-right
    planes = greedy.symmetry_planes_
    assert planes.shape == (2, 4)
    np.testing.assert_allclose(planes[0], first[0], atol=1e-12)  # the first plane is kept
    assert abs(planes[1, 0]) > 0.999 and abs(planes[1, 3]) < 0.03  # x = 0: front-back
    assert _chamfer_pct(obj, greedy) < 0.7 * _chamfer_pct(obj, at_once)


def test_each_added_plane_passes_the_tests_of_the_model_with_the_earlier_ones() -> None:
    """greedy_planes re-scores with mirrored_posterior: the plane it adds is a candidate of
    that model that plane_accepted passes, and none is left that also passes."""
    _, p = _bench_probe()
    x, n = np.asarray(p.contacts_m), np.asarray(p.normals)
    free = np.asarray(p.free_m)
    cloud = np.zeros((0, 3))
    real = build_posterior(x, n, free, cloud, GREEDY)
    cands = scored_candidates(real, x, n)
    first = choose_planes(cands, GREEDY)[0].shifted(-real.domain.center)
    kept = greedy_planes(first, x, n, free, cloud, GREEDY)
    assert len(kept) == 2
    _, _, post = mirrored_posterior(x, n, free, cloud, [first], GREEDY)
    rescored = [c.shifted(-post.domain.center) for c in scored_candidates(post, x, n)]
    added = max(rescored, key=lambda c: abs(float(c.normal @ kept[1].normal)))
    assert plane_accepted(added, GREEDY)
    assert abs(float(added.normal @ first.normal)) < 0.1
    # with two kept, no third orthogonal candidate passes (else it would have been kept)
    _, _, post2 = mirrored_posterior(x, n, free, cloud, kept, GREEDY)
    third = [
        c
        for c in scored_candidates(post2, x, n)
        if all(abs(float(c.normal @ q.normal)) < 0.1 for q in kept)
    ]
    assert not any(plane_accepted(c, GREEDY) for c in third)


def test_one_plane_at_most_is_the_at_once_first_plane() -> None:
    _, p = _bench_probe()
    one = replace(GREEDY, symmetry_max_planes=1)
    got = GPIS(one).fit(p.contacts_m, p.normals, free_m=p.free_m).symmetry_planes_
    want = GPIS(AT_ONCE).fit(p.contacts_m, p.normals, free_m=p.free_m).symmetry_planes_
    np.testing.assert_allclose(got, want[:1], atol=1e-12)


def test_no_plane_at_once_means_no_plane_greedy() -> None:
    """Greedy starts from the at-once detector's first plane: with the fallback off and a
    score bound nothing meets, neither form accepts a plane."""
    _, p = _bench_probe()
    strict = replace(GREEDY, symmetry_max_score=1e-9, symmetry_fallback_score=0.0)
    gp = GPIS(strict).fit(p.contacts_m, p.normals, free_m=p.free_m)
    assert gp.symmetry_planes_.shape == (0, 4)
    assert len(gp.symmetry_candidates_) >= 3


def test_kept_planes_are_orthonormal() -> None:
    """The kept planes generate commuting reflections: unit normals, pairwise orthogonal."""
    obj = generated_object(6)  # a barrel: greedy keeps three planes on this draw
    p = probe_object(obj, ProbeConfig(n_contacts=15, approach_free_points=12), seed=1)
    planes = GPIS(GREEDY).fit(p.contacts_m, p.normals, free_m=p.free_m).symmetry_planes_
    assert planes.shape[0] == 3
    u = planes[:, :3]
    np.testing.assert_allclose(u @ u.T, np.eye(3), atol=1e-9)


def test_mirrored_posterior_holds_every_copy_and_trusts_copies_less() -> None:
    x = np.array([[0.3, 0.1, 0.0], [0.1, 0.3, 0.05], [0.2, -0.1, 0.1], [0.25, 0.2, -0.1]])
    n = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0], [0, 0, -1.0]])
    planes = [
        MirrorPlane(np.array([1.0, 0, 0]), 0.0, 0.0, 0.0),
        MirrorPlane(np.array([0, 1.0, 0]), 0.0, 0.0, 0.0),
    ]
    kept, _, post = mirrored_posterior(x, n, np.zeros((0, 3)), np.zeros((0, 3)), planes, GREEDY)
    assert kept.shape == (4, 3)
    assert len(post.contacts) == 16  # 2^2 copies of 4 contacts, originals first
    center = post.domain.center
    np.testing.assert_allclose(post.contacts[0].point + center, x[0], atol=1e-12)
    np.testing.assert_allclose(post.contacts[4].point + center, [-0.3, 0.1, 0.0], atol=1e-12)
    np.testing.assert_allclose(post.contacts[8].point + center, [0.3, -0.1, 0.0], atol=1e-12)
    rows = post.training
    real = rows.noise[rows.contact == 0]
    assert real.size >= 3  # the contact and its two normal points at least
    for j in range(4, 16):
        np.testing.assert_allclose(
            rows.noise[rows.contact == j], GREEDY.symmetry_noise_scale * real, rtol=1e-12
        )
    for j in range(1, 4):
        np.testing.assert_allclose(rows.noise[rows.contact == j], real, rtol=1e-12)


def test_unknown_acceptance_is_refused_with_the_choices() -> None:
    with pytest.raises(ConfigError, match=r"greedy, at_once.*'joint'"):
        GPISConfig(symmetry_acceptance="joint")  # type: ignore[arg-type]
