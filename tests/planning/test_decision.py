"""The Fig. 8 rule on constructed cases, and where the next probe goes."""

from __future__ import annotations

import numpy as np
import pytest

from heftkit.errors import ConfigError, InvalidValueError
from heftkit.planning._config import DecisionConfig
from heftkit.planning._decision import (
    decide,
    next_com_probe,
    next_shape_probe,
    probe_fraction,
)


def test_confident_means_grasp() -> None:
    action, _ = decide(0.9, np.full(10, 0.2), 0.9, h_threshold=0.8)
    assert action == "grasp"


def test_weak_com_knowledge_asks_for_com_probe() -> None:
    # h_m below h_shape on most particles: α = 1 − h_sp/h_m < 0 dominates.
    hs = np.r_[np.full(8, 0.9), np.full(2, 0.1)]
    action, frac = decide(0.5, hs, 0.3, h_threshold=0.8)
    assert action == "probe_com"
    assert frac == pytest.approx(0.8)


def test_weak_shape_knowledge_asks_for_shape_probe() -> None:
    hs = np.r_[np.full(3, 0.9), np.full(7, 0.1)]
    action, frac = decide(0.5, hs, 0.6, h_threshold=0.8)
    assert action == "probe_shape"
    assert frac == pytest.approx(0.3)


def test_multiplicities_weight_the_vote() -> None:
    hs = np.array([0.9, 0.1])
    assert probe_fraction(hs, 0.5, [1, 9]) == pytest.approx(0.1)
    assert decide(0.1, hs, 0.5, 0.5, [9, 1])[0] == "probe_com"


def test_next_shape_probe_is_most_uncertain_good_surface_point() -> None:
    pts = np.array([[0.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0], [3.0, 0, 0], [4.0, 0, 0]])
    mean = np.array([0.0, 0.005, -0.002, 0.5, 0.0])  # particle 3 is off the surface
    var = np.array([1e-4, 5e-4, 9e-4, 1.0, 2e-3])
    normals = np.tile([0.0, 0.0, -1.0], (5, 1))
    h_we = np.array([0.9, 0.8, 0.7, 1.0, 0.1])  # particle 4: most uncertain but useless
    probe = next_shape_probe(
        pts, mean, var, normals, h_we, DecisionConfig(probe_wrench_quantile=0.3)
    )
    assert probe.kind == "shape"
    np.testing.assert_allclose(probe.point_m, [2.0, 0.0, 0.002])  # moved onto μ = 0
    np.testing.assert_allclose(probe.direction, [0.0, 0.0, -1.0])
    anywhere = next_shape_probe(
        pts, mean, var, normals, h_we, DecisionConfig(probe_wrench_quantile=0.0)
    )
    np.testing.assert_allclose(anywhere.point_m[:2], [4.0, 0.0])


def test_next_com_probe_is_least_certain_axis() -> None:
    cov = np.diag([1e-4, 9e-4, 4e-4])
    probe = next_com_probe([0.1, 0.2, 0.3], cov)
    assert probe.kind == "com"
    np.testing.assert_allclose(probe.direction, [0.0, 1.0, 0.0], atol=1e-12)
    assert probe.to_json_dict()["point_m"] == [0.1, 0.2, 0.3]


def test_bad_inputs() -> None:
    with pytest.raises(InvalidValueError):
        decide(1.5, [0.5], 0.5, 0.5)
    with pytest.raises(InvalidValueError):
        probe_fraction([0.5], 0.0)
    with pytest.raises(ConfigError):
        DecisionConfig(h_threshold=2.0)
