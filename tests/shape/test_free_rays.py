"""Free segments of probing paths (heftkit.shape._model.free_rays, GPIS free_rays_m)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import ndtr

from heftkit.errors import ConfigError, ShapeError
from heftkit.shape import GPIS, GPISConfig
from heftkit.shape._model.free_rays import ray_free_points, ray_samples


@settings(max_examples=25, deadline=None)
@given(st.integers(1, 40), st.integers(0, 2**31 - 1))
def test_samples_are_the_midpoints_of_equal_parts(n: int, seed: int) -> None:
    rays = np.random.default_rng(seed).uniform(-1, 1, (3, 2, 3))
    pts = ray_samples(rays, n)
    assert pts.shape == (3, n, 3)
    step = (rays[:, 1] - rays[:, 0]) / n
    np.testing.assert_allclose(pts[:, 0], rays[:, 0] + 0.5 * step, atol=1e-12)
    np.testing.assert_allclose(np.diff(pts, axis=1), np.repeat(step[:, None], n - 1, 1), atol=1e-12)


def test_each_segment_gives_its_most_likely_inside_sample_or_nothing() -> None:
    """μ = x (m), σ = 0.1 m: a segment crossing x < 0 gives its smallest-x sample in the domain;
    one that stays at x >= 0.5 (P(inside) <= 0.0013 < 0.05) gives none."""
    rays = np.array(
        [
            [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]],  # crosses; x < -0.8 lies outside the domain
            [[0.5, 0.0, 0.0], [1.0, 0.0, 0.0]],  # stays outside with confidence
            [[0.3, 1.0, 0.0], [-0.2, 1.0, 0.0]],  # ends a little inside
        ]
    )
    samples = ray_samples(rays, 20)

    def predict(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return q[:, 0].copy(), np.full(q.shape[0], 0.01)

    def in_domain(q: np.ndarray) -> np.ndarray:
        return np.asarray(q[:, 0] > -0.8)

    got = ray_free_points(samples, predict, in_domain, GPISConfig())
    assert got.shape == (2, 3)
    inside_first = samples[0][samples[0][:, 0] > -0.8]
    np.testing.assert_allclose(got[0], inside_first[np.argmin(inside_first[:, 0])])
    np.testing.assert_allclose(got[1], samples[2][-1])
    assert ndtr(-0.5 / 0.1) < GPISConfig().free_inclusion_prob


def _two_posts() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Contacts on the outer faces of two 4 cm posts 40 cm apart (x = ±0.2 m), and free
    segments that pass between them along y at mid height."""
    rng = np.random.default_rng(4)
    pts, nrm = [], []
    for cx in (-0.2, 0.2):
        for _ in range(8):
            z = rng.uniform(0.0, 0.6)
            side = rng.integers(4)
            n = [
                np.array([1.0, 0, 0]),
                np.array([-1.0, 0, 0]),
                np.array([0, 1.0, 0]),
                np.array([0, -1.0, 0]),
            ][side]
            if np.sign(n[0]) == -np.sign(cx):  # the inner faces stay untouched
                n = -n
            p = np.array([cx, 0.0, z]) + 0.02 * n + rng.uniform(-0.015, 0.015, 3) * (n == 0)
            pts.append(p)
            nrm.append(n)
    x = np.linspace(-0.12, 0.12, 5)
    rays = np.array([[[xi, -0.4, 0.3], [xi, 0.4, 0.3]] for xi in x])
    return np.array(pts), np.array(nrm), rays


def test_rays_open_the_hull_between_two_posts() -> None:
    """Without the segments the mean bridges the posts (φ < 0 somewhere between them); with
    them every sample along the free paths is more likely outside than before, and the
    placed points are held as free points."""
    pts, nrm, rays = _two_posts()
    plain = GPIS().fit(pts, nrm)
    with_rays = GPIS().fit(pts, nrm, free_rays_m=rays)
    q = ray_samples(rays, 64).reshape(-1, 3)
    a, b = plain.predict(q), with_rays.predict(q)
    p_in_a = ndtr(-a.mean / np.sqrt(a.var))
    p_in_b = ndtr(-b.mean / np.sqrt(b.var))
    assert p_in_a.max() > 0.5  # the hull bridges the gap
    assert p_in_b.max() < p_in_a.max() - 0.3
    assert with_rays.n_free_sites_ > 0
    assert with_rays.free_points_m_.shape[0] >= with_rays.n_free_sites_
    none = GPIS(GPISConfig(free_ray_rounds=0)).fit(pts, nrm, free_rays_m=rays)
    np.testing.assert_allclose(none.predict(q).mean, a.mean, atol=1e-12)


def test_add_free_rays_matches_placing_them_at_the_fit() -> None:
    pts, nrm, rays = _two_posts()
    at_fit = GPIS().fit(pts, nrm, free_rays_m=rays)
    later = GPIS().fit(pts, nrm).add_free_rays(rays)
    q = ray_samples(rays, 16).reshape(-1, 3)
    np.testing.assert_allclose(later.predict(q).mean, at_fit.predict(q).mean, atol=1e-9)


def test_free_rays_input_and_config_are_checked() -> None:
    pts, nrm, rays = _two_posts()
    with pytest.raises(ShapeError, match=r"free_rays_m must have shape \(r, 2, 3\)"):
        GPIS().fit(pts, nrm, free_rays_m=rays[:, 0])
    bad = rays.copy()
    bad[0, 0, 0] = np.nan
    with pytest.raises(ValueError, match="free_rays_m"):
        GPIS().fit(pts, nrm, free_rays_m=bad)
    for name, value in (("free_ray_samples", 0), ("free_ray_rounds", -1)):
        with pytest.raises(ConfigError, match=f"{name} must be an integer"):
            replace(GPISConfig(), **{name: value})


def test_large_segment_sets_are_thinned_evenly_to_free_max_rays() -> None:
    """A fit uses at most ``free_max_rays`` segments, evenly spaced in input order: the 5
    segments repeated 40 times (200) fit as the same 5 repeated 8 times (40, the cap), and
    below the cap nothing is thinned."""
    pts, nrm, rays = _two_posts()
    many = np.tile(rays, (40, 1, 1))  # 200 segments, input order 0..4, 0..4, ...
    cfg = GPISConfig(free_max_rays=40)
    idx = np.unique(np.linspace(0, len(many) - 1, 40).round().astype(int))
    capped = GPIS(cfg).fit(pts, nrm, free_rays_m=many)
    explicit = GPIS(cfg).fit(pts, nrm, free_rays_m=many[idx])
    q = ray_samples(rays, 16).reshape(-1, 3)
    np.testing.assert_array_equal(capped.predict(q).mean, explicit.predict(q).mean)
    np.testing.assert_array_equal(
        GPIS().fit(pts, nrm, free_rays_m=rays).predict(q).mean,
        GPIS(GPISConfig(free_max_rays=5)).fit(pts, nrm, free_rays_m=rays).predict(q).mean,
    )
    with pytest.raises(ConfigError, match="free_max_rays"):
        GPISConfig(free_max_rays=0)
