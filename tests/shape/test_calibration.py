"""Tests of the evidence and leave-one-out scales of the GPIS variance (GPISConfig.variance_scale)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import trimesh
from scipy.stats import chi2

from heftkit.errors import ConfigError
from heftkit.shape import GPIS, GPISConfig
from heftkit.shape._model.calibration import (
    evidence_variance_scale,
    loo_quantile_variance_scale,
    loo_residuals,
    loo_variance_scale,
)
from heftkit.sim.probe import ProbeConfig, probe_object
from heftkit.sim.shapes import generated_object


def _touches() -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(3)
    nrm = rng.standard_normal((15, 3))
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    return 0.2 * nrm * np.array([1.0, 0.5, 1.5]), nrm


def test_evidence_scale_is_the_ml_amplitude() -> None:
    """ĉ maximises the log evidence of the jointly scaled model over c."""
    rng = np.random.default_rng(0)
    z = rng.standard_normal(50) * 0.3
    c = evidence_variance_scale(z)
    assert c == pytest.approx(float(z @ z) / 50)

    def log_evidence(scale: float) -> float:  # of z under N(0, scale I), up to a constant
        return float(-0.5 * z @ z / scale - 0.5 * len(z) * np.log(scale))

    assert all(log_evidence(c) > log_evidence(c * f) for f in (0.5, 0.9, 1.1, 2.0))
    assert evidence_variance_scale(np.zeros(4)) == 1.0
    assert evidence_variance_scale(np.zeros(0)) == 1.0


@pytest.mark.parametrize("rule", ["evidence", "loo"])
def test_scale_changes_sigma_only(rule: str) -> None:
    pts, nrm = _touches()
    q = pts[:6] * 1.2
    plain = GPIS().fit(pts, nrm)
    scaled = GPIS(GPISConfig(variance_scale=rule)).fit(pts, nrm)  # type: ignore[arg-type]
    a, b = plain.predict(q), scaled.predict(q)
    np.testing.assert_allclose(b.mean, a.mean, atol=1e-12)
    assert plain.variance_scale_ == 1.0
    c = scaled.variance_scale_
    assert c != pytest.approx(1.0)
    np.testing.assert_allclose(b.var, c * a.var, rtol=1e-12, atol=1e-18)
    scaled.watch(q)
    np.testing.assert_allclose(scaled.watched_prediction().var, b.var, rtol=1e-9, atol=1e-15)


def test_config_lists_the_valid_scales() -> None:
    with pytest.raises(ConfigError, match="model, evidence, loo"):
        GPISConfig(variance_scale="calibrated")  # type: ignore[arg-type]


def _brute_force_loo(
    seed: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, np.ndarray]:
    """A small GP; α, L⁻¹, the touch ids, and by refits without each touch the pooled
    Σ_B eᵀ C⁻¹ e and every left-out row's e_i² / C_ii (rows of id −1 are never left out)."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1.0, 1.0, (12, 2))
    K = np.exp(-0.5 * ((x[:, None, :] - x[None, :, :]) ** 2).sum(-1) / 0.4) + 1e-2 * np.eye(12)
    r = rng.standard_normal(12)
    groups = np.array([0, 0, 0, 1, 1, 2, 2, 2, -1, -1, 3, 3])
    inv_L = np.linalg.inv(np.linalg.cholesky(K))
    alpha = np.linalg.solve(K, r)
    total, z2 = 0.0, []
    for g in range(4):
        out = groups == g
        w = np.linalg.solve(K[np.ix_(~out, ~out)], K[np.ix_(~out, out)])
        resid = r[out] - w.T @ r[~out]
        cov = K[np.ix_(out, out)] - K[np.ix_(out, ~out)] @ w
        total += float(resid @ np.linalg.solve(cov, resid))
        z2.append(resid**2 / np.diag(cov))
    return alpha, inv_L, groups, total, np.concatenate(z2)


def test_loo_scale_matches_brute_force_leave_one_touch_out() -> None:
    """ĉ_LOO equals Σ_B eᵀ C⁻¹ e / Σ|B| with e, C the residual and covariance of touch B's rows
    predicted by a GP refitted without them; rows of no touch (id −1) are never left out."""
    alpha, inv_L, groups, total, _ = _brute_force_loo(1)
    expected = total / 10
    assert loo_variance_scale(alpha, inv_L, groups) == pytest.approx(expected, rel=1e-9)
    assert loo_variance_scale(alpha, inv_L, np.full(12, -1)) == 1.0
    assert loo_variance_scale(np.zeros(3), np.eye(3), np.zeros(3, dtype=np.intp)) == 1.0


def test_the_two_scales_differ() -> None:
    pts, nrm = _touches()
    ev = GPIS(GPISConfig(variance_scale="evidence")).fit(pts, nrm).variance_scale_
    loo = GPIS(GPISConfig(variance_scale="loo")).fit(pts, nrm).variance_scale_
    assert loo != pytest.approx(ev)


@pytest.mark.parametrize("seed", [1, 2, 5])
def test_loo_residuals_match_brute_force(seed: int) -> None:
    """Each left-out row's z² = e_i² / C_ii equals the refit's, touch by touch."""
    alpha, inv_L, groups, total, z2 = _brute_force_loo(seed)
    got, got_total = loo_residuals(alpha, inv_L, groups)
    np.testing.assert_allclose(got, z2, rtol=1e-9)
    assert got_total == pytest.approx(total, rel=1e-9)


@pytest.mark.parametrize("level", [0.5, 0.9, 0.95])
def test_quantile_scale_is_the_least_that_covers_the_left_out_rows(level: float) -> None:
    """ĉ_q = max(ĉ_LOO, Q_q(z²) / χ²₁(q)): never below the mean rule, and when above it the
    central q band scaled by ĉ_q holds the q-quantile of the left-out rows exactly."""
    alpha, inv_L, groups, _, z2 = _brute_force_loo(2)
    c_loo = loo_variance_scale(alpha, inv_L, groups)
    c_q = loo_quantile_variance_scale(alpha, inv_L, groups, level)
    band = chi2.ppf(level, 1)
    assert c_q == pytest.approx(max(c_loo, float(np.quantile(z2, level)) / band), rel=1e-9)
    assert c_q >= c_loo
    if c_q > c_loo:
        assert float(np.quantile(z2 / c_q, level)) == pytest.approx(band, rel=1e-9)
    assert loo_quantile_variance_scale(alpha, inv_L, np.full(12, -1), level) == 1.0


def test_variance_quantile_is_validated_with_the_valid_choices() -> None:
    assert GPISConfig(variance_scale="loo", variance_quantile=0.95).variance_quantile == 0.95
    for bad in (0.0, 1.0, -0.1, 1.5):
        with pytest.raises(ConfigError, match=r"variance_quantile .*\(0, 1\)"):
            GPISConfig(variance_scale="loo", variance_quantile=bad)
    with pytest.raises(ConfigError, match=r"needs variance_scale='loo'.*'evidence'"):
        GPISConfig(variance_scale="evidence", variance_quantile=0.95)


def test_quantile_scale_raises_sigma_only() -> None:
    pts, nrm = _touches()
    q = pts[:6] * 1.2
    loo = GPIS(GPISConfig(variance_scale="loo")).fit(pts, nrm)
    cq = GPIS(GPISConfig(variance_scale="loo", variance_quantile=0.95)).fit(pts, nrm)
    a, b = loo.predict(q), cq.predict(q)
    np.testing.assert_allclose(b.mean, a.mean, atol=1e-12)
    assert cq.variance_scale_ >= loo.variance_scale_
    np.testing.assert_allclose(b.var / a.var, cq.variance_scale_ / loo.variance_scale_, rtol=1e-9)


def _coverage(gp: GPIS, mesh: trimesh.Trimesh) -> float:
    """Share of 1000 true-surface points with |μ| <= 2σ."""
    pts = trimesh.sample.sample_surface(mesh, 1000, seed=0)[0]
    pts = pts[gp.in_domain(pts)]
    pred = gp.predict(pts)
    assert pred.var is not None
    return float(np.sum(np.abs(pred.mean) <= 2.0 * np.sqrt(pred.var))) / 1000


@pytest.mark.slow
def test_quantile_scale_makes_the_2sigma_band_honest_on_a_thin_member_sign() -> None:
    """A sign on a post (2-4 cm members, dev object 42 of the generated set) touched 15 times:
    the mean rule's 2σ band holds 86 % of the true surface, the 0.95 quantile rule >= 90 %."""
    obj = generated_object(42)
    probe = probe_object(
        obj,
        ProbeConfig(n_contacts=15, n_free_rays=10, free_points_per_ray=4, approach_free_points=12),
        seed=0,
    )
    base = GPISConfig(symmetry="detect", variance_scale="loo")
    fits = [
        GPIS(cfg).fit(probe.contacts_m, probe.normals, free_m=probe.free_m)
        for cfg in (base, replace(base, variance_quantile=0.95))
    ]
    mean_rule, quantile_rule = (_coverage(gp, obj.mesh) for gp in fits)
    assert mean_rule < 0.9 <= quantile_rule
