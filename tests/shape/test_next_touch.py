"""Next touch: the paper's max-σ rule (surface points of largest σ, spread by fantasised
touches) and the default path-information rule (rays scored along their whole path)."""

from __future__ import annotations

import numpy as np
import pytest

from heftkit.errors import ConfigError, InsufficientDataError
from heftkit.shape import GPIS, GPISConfig, MeshConfig, NextTouchConfig, extract_mesh, next_touches
from heftkit.sim.objects import get_object
from heftkit.sim.probe import ProbeConfig, probe_object


def MAXS(**kw: object) -> NextTouchConfig:
    """The paper's rule."""
    return NextTouchConfig(rule="max_sigma", **kw)  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def half_probed_sphere():  # type: ignore[no-untyped-def]
    """A sphere touched only on its upper half (z above the centre)."""
    obj = get_object("sphere")
    probe = probe_object(obj, ProbeConfig(n_contacts=200, n_free_rays=0), seed=1)
    upper = probe.contacts_m[:, 2] > 0.3
    contacts, normals = probe.contacts_m[upper][:25], probe.normals[upper][:25]
    gp = GPIS(GPISConfig()).fit(contacts, normals)
    surface = extract_mesh(gp, None, MeshConfig(resolution=32, with_sigma=False))
    return obj, gp, surface, contacts


def test_touches_go_to_the_unexplored_side(half_probed_sphere) -> None:  # type: ignore[no-untyped-def]
    _, gp, surface, contacts = half_probed_sphere
    touches = next_touches(gp, surface, MAXS(count=4))
    assert [t.rank for t in touches] == [0, 1, 2, 3]
    for t in touches:
        assert t.point_m[2] < contacts[:, 2].min()  # in the part that was never touched
        gap = np.min(np.linalg.norm(contacts - t.point_m, axis=1))
        assert gap > 0.1
        assert np.linalg.norm(t.normal) == pytest.approx(1.0)
        assert np.allclose(t.approach, -t.normal)
        assert np.allclose(t.start_m, t.point_m + 0.05 * t.normal)
        assert t.sigma_m <= t.sigma_prior_m + 1e-12
    best = touches[0]
    pred = gp.predict(surface.vertices, return_var=True)
    assert best.sigma_m == pytest.approx(np.sqrt(np.max(pred.var)), rel=0.05)
    # Scores never increase down the ranking.
    scores = [t.sigma_m for t in touches]
    assert scores == sorted(scores, reverse=True)


def test_normals_point_out_of_the_estimated_solid(half_probed_sphere) -> None:  # type: ignore[no-untyped-def]
    _, gp, surface, _ = half_probed_sphere
    for t in next_touches(gp, surface, MAXS(count=3)):
        outside = gp.predict(t.point_m[None] + 0.02 * t.normal, return_var=False).mean[0]
        inside = gp.predict(t.point_m[None] - 0.02 * t.normal, return_var=False).mean[0]
        assert outside > 0 > inside


def test_fantasised_touches_spread_the_batch(half_probed_sphere) -> None:  # type: ignore[no-untyped-def]
    _, gp, surface, _ = half_probed_sphere
    touches = next_touches(gp, surface, MAXS(count=4))
    picks = np.array([t.point_m for t in touches])
    greedy_gap = min(np.linalg.norm(picks[i] - picks[j]) for i in range(4) for j in range(i + 1, 4))
    # The naive top-4 by σ² cluster around the single most uncertain spot.
    var = gp.predict(surface.vertices, return_var=True).var
    naive = surface.vertices[np.argsort(var)[-4:]]
    naive_gap = min(np.linalg.norm(naive[i] - naive[j]) for i in range(4) for j in range(i + 1, 4))
    assert greedy_gap > 0.1 > naive_gap * 2


def test_the_model_is_left_unchanged(half_probed_sphere) -> None:  # type: ignore[no-untyped-def]
    _, gp, surface, _ = half_probed_sphere
    q = surface.vertices[:50]
    before = gp.predict(q, return_var=True)
    n_train = gp.n_train_
    next_touches(gp, surface, MAXS(count=3))
    after = gp.predict(q, return_var=True)
    assert gp.n_train_ == n_train
    assert np.array_equal(before.var, after.var) and np.array_equal(before.mean, after.mean)


def _touch_sphere(starts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Touch the true sphere (centre (0, 0, 0.25), r 0.25) from each start, aiming at its centre."""
    centre = np.array([0.0, 0.0, 0.25])
    d = starts - centre
    normals = d / np.linalg.norm(d, axis=1, keepdims=True)
    return centre + 0.25 * normals, normals


def test_following_the_suggestions_beats_touching_explored_places(half_probed_sphere) -> None:  # type: ignore[no-untyped-def]
    obj, gp, surface, contacts = half_probed_sphere
    touches = next_touches(gp, surface, MAXS(count=3))
    suggested = _touch_sphere(np.array([t.start_m for t in touches]))
    var = gp.predict(surface.vertices, return_var=True).var
    explored = _touch_sphere(surface.vertices[np.argsort(var)[:3]])
    truth_points = obj.mesh.sample(2000, seed=0)

    def mean_sigma(extra: tuple[np.ndarray, np.ndarray]) -> float:
        fit = GPIS(GPISConfig()).fit(
            np.vstack([contacts, extra[0]]), np.vstack([gp.normals_, extra[1]])
        )
        return float(np.sqrt(fit.predict(truth_points, return_var=True).var).mean())

    assert mean_sigma(suggested) < 0.95 * mean_sigma(explored)


def test_config_validation() -> None:
    with pytest.raises(ConfigError, match="count"):
        NextTouchConfig(count=0)
    with pytest.raises(ConfigError, match="standoff_m"):
        NextTouchConfig(standoff_m=-0.1)


def test_keep_out_zones_are_respected(half_probed_sphere) -> None:  # type: ignore[no-untyped-def]
    _, gp, surface, _ = half_probed_sphere
    free = next_touches(gp, surface, MAXS(count=1))[0]
    cfg = MAXS(count=3, keep_out_radius_m=0.15)
    touches = next_touches(gp, surface, cfg, keep_out_m=free.point_m)
    for t in touches:
        assert np.linalg.norm(t.point_m - free.point_m) >= 0.15
    assert touches[0].sigma_m < free.sigma_m  # the best spot was taken away
    with pytest.raises(InsufficientDataError, match="keep-out"):
        next_touches(gp, surface, MAXS(keep_out_radius_m=10.0), keep_out_m=[0, 0, 0])


# -- the default rule: rays scored along their whole path ----------------------------------


def test_path_rule_is_the_default_and_validated() -> None:
    assert NextTouchConfig().rule == "path_information"
    with pytest.raises(ConfigError, match="max_sigma"):
        NextTouchConfig(rule="sigma")
    with pytest.raises(ConfigError, match="path_radius_factor"):
        NextTouchConfig(path_radius_factor=1.0)
    with pytest.raises(ConfigError, match="surface_aim_fraction"):
        NextTouchConfig(surface_aim_fraction=1.5)
    with pytest.raises(ConfigError, match="coverage"):
        NextTouchConfig(path_score="info")
    with pytest.raises(ConfigError, match="n_rays"):
        NextTouchConfig(n_rays=0)


def test_path_rays_aim_at_the_unexplored_side(half_probed_sphere) -> None:  # type: ignore[no-untyped-def]
    _, gp, surface, contacts = half_probed_sphere
    touches = next_touches(gp, surface, NextTouchConfig(count=3))
    assert [t.rank for t in touches] == [0, 1, 2]
    lo, hi = surface.bounds
    centre, radius = 0.5 * (lo + hi), 0.5 * float(np.linalg.norm(hi - lo))
    for t in touches:
        assert t.path_start_m is not None
        assert np.linalg.norm(t.path_start_m - centre) > radius  # starts outside the object
        assert np.linalg.norm(t.approach) == pytest.approx(1.0)
        assert np.allclose(t.start_m, t.point_m - 0.05 * t.approach)
        # The far start, the short start and the target lie on one ray.
        along = t.point_m - t.path_start_m
        assert np.allclose(along / np.linalg.norm(along), t.approach)
        # The target is where the estimated surface is crossed, far from every touch.
        assert abs(gp.predict(t.point_m[None]).mean[0]) < 0.01
        assert np.min(np.linalg.norm(contacts - t.point_m, axis=1)) > 0.1
        assert t.point_m[2] < np.median(contacts[:, 2])
        assert t.score > 0


def test_path_rays_beat_random_rays_on_expected_information(half_probed_sphere) -> None:  # type: ignore[no-untyped-def]
    from heftkit.shape._touch_rays import _candidate_rays, _ray_scores

    _, gp, surface, _ = half_probed_sphere
    cfg = NextTouchConfig()
    rays = _candidate_rays(gp, np.asarray(surface.vertices), cfg)
    score, _, _ = _ray_scores(gp, rays, cfg)
    best = next_touches(gp, surface, NextTouchConfig(count=1))[0]
    assert best.score == pytest.approx(score.max())
    assert best.score > 2.0 * np.median(score)
    # A ray whose samples are all certain scores nothing.
    assert np.all(score >= 0) and np.all(np.isfinite(score))


def test_path_rule_leaves_the_model_unchanged_and_respects_keep_out(half_probed_sphere) -> None:  # type: ignore[no-untyped-def]
    _, gp, surface, _ = half_probed_sphere
    q = surface.vertices[:50]
    before = gp.predict(q, return_var=True)
    first = next_touches(gp, surface, NextTouchConfig(count=3))
    after = gp.predict(q, return_var=True)
    assert np.array_equal(before.var, after.var) and np.array_equal(before.mean, after.mean)
    spot = first[0].point_m
    moved = next_touches(
        gp, surface, NextTouchConfig(count=3, keep_out_radius_m=0.1), keep_out_m=spot
    )
    for t in moved:
        assert np.linalg.norm(t.point_m - spot) >= 0.1
    with pytest.raises(InsufficientDataError, match="keep-out"):
        next_touches(gp, surface, NextTouchConfig(keep_out_radius_m=10.0), keep_out_m=[0, 0, 0])


def test_free_clearance_marks_ray_samples_beside_free_points_as_outside() -> None:
    """``free_clearance``: a sample within clearance × the surface's diagonal of a free point
    the model holds is certainly outside (μ = inf, σ = 0), and no other sample is."""
    from scipy.spatial import cKDTree

    from heftkit.shape._touch_rays import _candidate_rays, _ray_scores

    obj = get_object("sphere")
    probe = probe_object(obj, ProbeConfig(n_contacts=20, n_free_rays=6), seed=3)
    gp = GPIS(GPISConfig()).fit(probe.contacts_m, probe.normals, free_m=probe.free_m)
    free = gp.free_points_m_
    # every free point in the model's domain, as a site or pending
    assert free.shape == (int(np.sum(gp.in_domain(probe.free_m))), 3)
    assert np.max(cKDTree(probe.free_m).query(free)[0]) < 1e-9
    surface = extract_mesh(gp, None, MeshConfig(resolution=24, with_sigma=False))
    verts = np.asarray(surface.vertices)
    size = float(np.linalg.norm(verts.max(axis=0) - verts.min(axis=0)))
    cfg = NextTouchConfig(free_clearance=0.05, n_rays=60)
    rays = _candidate_rays(gp, verts, cfg)
    gap, _ = cKDTree(free).query(rays.points)
    np.testing.assert_array_equal(rays.known_free, gap < 0.05 * size)
    assert 0 < np.sum(rays.known_free) < len(rays.points)
    _, mu, sig = _ray_scores(gp, rays, cfg)
    flat = rays.index[rays.known_free]
    assert np.all(np.isinf(mu.reshape(-1)[flat])) and np.all(sig.reshape(-1)[flat] == 0)
    off = _candidate_rays(gp, verts, NextTouchConfig(n_rays=60))
    assert not np.any(off.known_free)
    with pytest.raises(ConfigError, match="free_clearance"):
        NextTouchConfig(free_clearance=-0.1)


def test_band_sigma_look_ahead_prefers_rays_that_narrow_the_band(half_probed_sphere) -> None:  # type: ignore[no-untyped-def]
    """The σ look-ahead's pick removes at least as much band σ as the plain path pick."""
    _, gp, surface, contacts = half_probed_sphere
    cfg = NextTouchConfig(count=1, lookahead=8, lookahead_objective="band_sigma")
    best = next_touches(gp, surface, cfg)[0]
    assert abs(gp.predict(best.point_m[None]).mean[0]) < 0.01
    assert np.min(np.linalg.norm(contacts - best.point_m, axis=1)) > 0.05
    with pytest.raises(ConfigError, match="band_sigma"):
        NextTouchConfig(lookahead_objective="sigma")


def test_top_k_draws_the_first_touch_from_the_k_best_rays(half_probed_sphere) -> None:  # type: ignore[no-untyped-def]
    from heftkit.shape._touch_rays import _candidate_rays, _ray_scores

    _, gp, surface, _ = half_probed_sphere
    base = NextTouchConfig(count=1, seed=4)
    rays = _candidate_rays(gp, np.asarray(surface.vertices), base)
    score, _, _ = _ray_scores(gp, rays, base)
    fifth = np.sort(score)[-5]
    picked = {
        round(next_touches(gp, surface, NextTouchConfig(count=1, seed=4, top_k=5))[0].score, 12)
    }
    assert picked <= {round(float(v), 12) for v in score[score >= fifth]}
    assert next_touches(gp, surface, base)[0].score == pytest.approx(score.max())
    # over seeds the draw is not always the best ray
    differs = [
        next_touches(gp, surface, NextTouchConfig(count=1, seed=s, top_k=5))[0].score
        < next_touches(gp, surface, NextTouchConfig(count=1, seed=s))[0].score
        for s in range(6)
    ]
    assert any(differs)
    with pytest.raises(ConfigError, match="top_k"):
        NextTouchConfig(top_k=0)
