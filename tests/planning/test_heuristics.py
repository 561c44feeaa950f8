"""The paper's heuristics: bounded in [0, 1], maximal where the paper says, no NaN at zeros."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from heftkit.errors import ConfigError, InvalidValueError
from heftkit.planning._config import HeuristicConfig
from heftkit.planning._heuristics import (
    combine_heuristics,
    mass_heuristic,
    shape_heuristic,
    wrench_equality_heuristic,
)

pos = st.floats(1e-3, 1e4)
vals = arrays(np.float64, st.integers(1, 30), elements=st.floats(-1.0, 1.0))
nonneg = st.floats(0.0, 1e3)


@settings(max_examples=60, deadline=None)
@given(mu=vals, c1=pos, c2=pos, data=st.data())
def test_shape_heuristic_bounded_and_maximal_on_known_surface(
    mu: np.ndarray, c1: float, c2: float, data: st.DataObject
) -> None:
    var = data.draw(arrays(np.float64, len(mu), elements=st.floats(0.0, 1.0)))
    h = shape_heuristic(mu, var, c1, c2)
    assert np.all((h >= 0) & (h <= 1))
    assert shape_heuristic([0.0], [0.0], c1, c2)[0] == 1.0
    # Moving off the surface or growing the variance never helps.
    assert np.all(shape_heuristic(np.abs(mu) + 0.1, var, c1, c2) <= h + 1e-15)
    assert np.all(shape_heuristic(mu, var + 0.1, c1, c2) <= h + 1e-15)


def test_shape_heuristic_values() -> None:
    h = shape_heuristic([0.01, 0.0], [0.0, 1e-4], 2500.0, 2500.0)
    np.testing.assert_allclose(h, [0.5 * np.exp(-0.25) + 0.5, 0.5 + 0.5 * np.exp(-0.25)])


@settings(max_examples=60, deadline=None)
@given(
    n1=arrays(np.float64, 20, elements=nonneg),
    n2=arrays(np.float64, 20, elements=nonneg),
    c1=pos,
    c2=pos,
    ref=st.sampled_from(["max", "ee2"]),
)
def test_wrench_heuristic_bounded(
    n1: np.ndarray, n2: np.ndarray, c1: float, c2: float, ref: str
) -> None:
    h = wrench_equality_heuristic(n1, n2, c1, c2, ref)  # type: ignore[arg-type]
    assert np.all(np.isfinite(h))
    assert np.all((h >= 0) & (h <= 1))


def test_wrench_heuristic_unity_at_equal_and_smallest() -> None:
    n1 = np.array([5.0, 8.0, 3.0, 10.0])
    n2 = np.array([5.0, 4.0, 9.0, 10.0])
    h = wrench_equality_heuristic(n1, n2, 4.0, 25.0, "max")
    # Particle 0: equal norms and the smallest larger norm (5) -> the unique maximum 1.
    assert h[0] == pytest.approx(1.0)
    assert np.all(h[1:] < 1.0)
    # Particle 3: equal norms but twice the smallest: first term 1, second < 1.
    assert 0.5 < h[3] < 1.0
    # The paper's reference compares ‖w_r²‖ with its own minimum (4, particle 1).
    hp = wrench_equality_heuristic(n1, n2, 4.0, 25.0, "ee2")
    assert hp[0] < 1.0
    assert wrench_equality_heuristic([4.0, 8.0], [4.0, 9.0], 4.0, 25.0, "ee2")[0] == 1.0


def test_wrench_heuristic_paper_reference_values() -> None:
    h = wrench_equality_heuristic([2.0, 4.0], [4.0, 4.0], 1.0, 1.0, "ee2")
    np.testing.assert_allclose(h, [0.5 * np.exp(-0.25) + 0.5, 0.5 + 0.5])


def test_wrench_heuristic_zero_norms_are_limits() -> None:
    h = wrench_equality_heuristic([0.0, 3.0], [0.0, 0.0], 1.0, 1.0, "ee2")
    assert h[0] == pytest.approx(1.0)  # 0/0: equal, and equal to the minimum 0
    assert h[1] == pytest.approx(0.5)  # 3/0: unequal (term 0), ee2 norm 0 = minimum (term ½)


@settings(max_examples=60, deadline=None)
@given(std=st.floats(0.0, 0.5), wstd=st.floats(0.0, 100.0), c1=pos, c2=pos)
def test_mass_heuristic_bounded_and_maximal_when_certain(
    std: float, wstd: float, c1: float, c2: float
) -> None:
    h = mass_heuristic(np.eye(3) * std**2, wstd, c1, c2)
    assert 0.0 <= h <= 1.0
    assert mass_heuristic(np.zeros((3, 3)), 0.0, c1, c2) == 1.0
    assert mass_heuristic(np.eye(3) * (std + 0.1) ** 2, wstd + 1.0, c1, c2) <= h


def test_combined_is_scaled_sum(estimate: object) -> None:
    cfg = HeuristicConfig()
    hv = combine_heuristics(
        [0.0, 0.02], [1e-5, 1e-3], [10.0, 20.0], [10.0, 5.0], np.eye(3) * 1e-4, 0.5, cfg
    )
    np.testing.assert_allclose(hv.combined, (hv.shape + hv.wrench + hv.mass) / 3)
    assert np.all((hv.combined >= 0) & (hv.combined <= 1))


def test_invalid_inputs() -> None:
    with pytest.raises(ConfigError):
        shape_heuristic([0.0], [0.0], -1.0, 1.0)
    with pytest.raises(InvalidValueError):
        shape_heuristic([0.0], [-1.0], 1.0, 1.0)
    with pytest.raises(InvalidValueError):
        wrench_equality_heuristic([-1.0], [1.0], 1.0, 1.0)
    with pytest.raises(InvalidValueError):
        mass_heuristic(-np.eye(3), 0.0, 1.0, 1.0)
    with pytest.raises(ConfigError):
        HeuristicConfig(wrench_reference="min")  # type: ignore[arg-type]
