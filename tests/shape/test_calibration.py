"""Tests of the evidence and leave-one-out scales of the GPIS variance (GPISConfig.variance_scale)."""

from __future__ import annotations

import numpy as np
import pytest

from heftkit.errors import ConfigError
from heftkit.shape import GPIS, GPISConfig
from heftkit.shape._model.calibration import evidence_variance_scale, loo_variance_scale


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


def test_loo_scale_matches_brute_force_leave_one_touch_out() -> None:
    """ĉ_LOO equals Σ_B eᵀ C⁻¹ e / Σ|B| with e, C the residual and covariance of touch B's rows
    predicted by a GP refitted without them; rows of no touch (id −1) are never left out."""
    rng = np.random.default_rng(1)
    x = rng.uniform(-1.0, 1.0, (12, 2))
    K = np.exp(-0.5 * ((x[:, None, :] - x[None, :, :]) ** 2).sum(-1) / 0.4) + 1e-2 * np.eye(12)
    r = rng.standard_normal(12)
    groups = np.array([0, 0, 0, 1, 1, 2, 2, 2, -1, -1, 3, 3])
    inv_L = np.linalg.inv(np.linalg.cholesky(K))
    alpha = np.linalg.solve(K, r)
    total = 0.0
    for g in range(4):
        out = groups == g
        w = np.linalg.solve(K[np.ix_(~out, ~out)], K[np.ix_(~out, out)])
        resid = r[out] - w.T @ r[~out]
        cov = K[np.ix_(out, out)] - K[np.ix_(out, ~out)] @ w
        total += float(resid @ np.linalg.solve(cov, resid))
    expected = total / 10
    assert loo_variance_scale(alpha, inv_L, groups) == pytest.approx(expected, rel=1e-9)
    assert loo_variance_scale(alpha, inv_L, np.full(12, -1)) == 1.0
    assert loo_variance_scale(np.zeros(3), np.eye(3), np.zeros(3, dtype=np.intp)) == 1.0


def test_the_two_scales_differ() -> None:
    pts, nrm = _touches()
    ev = GPIS(GPISConfig(variance_scale="evidence")).fit(pts, nrm).variance_scale_
    loo = GPIS(GPISConfig(variance_scale="loo")).fit(pts, nrm).variance_scale_
    assert loo != pytest.approx(ev)
