"""Posterior hypotheses: the unscented points reproduce mean and covariance; samples agree."""

from __future__ import annotations

import numpy as np
import pytest
from planning_helpers import make_estimate

from heftkit.errors import ConfigError, InvalidValueError
from heftkit.planning._config import UncertaintyConfig
from heftkit.planning._uncertainty import PayloadHypotheses, payload_hypotheses


def _moments(h: PayloadHypotheses) -> tuple[np.ndarray, np.ndarray]:
    pts = np.c_[h.coms_m, h.masses_kg]
    mean = h.weights @ pts
    dev = pts - mean
    return mean, (h.weights[:, None] * dev).T @ dev


def test_unscented_reproduces_moments() -> None:
    est = make_estimate(mass_kg=12.0, mass_std_kg=0.4, com_m=(0.1, -0.2, 0.3))
    cov = np.array([[4e-4, 1e-4, 0.0], [1e-4, 2e-4, 0.0], [0.0, 0.0, 1e-4]])
    est = type(est)(mass_kg=12.0, mass_std_kg=0.4, com_m=est.com_m, com_cov_m2=cov)
    for kappa in (0.0, 1.0, 3.0):
        h = payload_hypotheses(est, UncertaintyConfig(mode="unscented", kappa=kappa))
        assert len(h) == 9
        mean, c = _moments(h)
        np.testing.assert_allclose(mean, [0.1, -0.2, 0.3, 12.0], atol=1e-12)
        np.testing.assert_allclose(c[:3, :3], cov, atol=1e-12)
        assert c[3, 3] == pytest.approx(0.16)


def test_samples_and_none() -> None:
    est = make_estimate(com_std_m=0.02, mass_std_kg=0.3)
    h = payload_hypotheses(
        est, UncertaintyConfig(mode="samples", n_samples=4000), np.random.default_rng(1)
    )
    mean, c = _moments(h)
    np.testing.assert_allclose(mean[:3], est.com_m, atol=2e-3)
    assert c[0, 0] == pytest.approx(4e-4, rel=0.1)
    one = payload_hypotheses(est, UncertaintyConfig(mode="none"))
    assert len(one) == 1 and one.masses_kg[0] == est.mass_kg


def test_negative_mass_sigma_points_are_clipped() -> None:
    est = make_estimate(mass_kg=1.0, mass_std_kg=5.0)
    h = payload_hypotheses(est)
    assert np.all(h.masses_kg >= 0)


def test_validation() -> None:
    with pytest.raises(ConfigError):
        UncertaintyConfig(kappa=-1.0)
    with pytest.raises(InvalidValueError):
        PayloadHypotheses(np.ones(2), np.zeros((2, 3)), np.array([0.7, 0.7]))
