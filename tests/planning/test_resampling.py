"""Low-variance resampling: count kept, multiplicity in proportion to the weight."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from heftkit.errors import InvalidValueError
from heftkit.planning._resampling import low_variance_resample


@settings(max_examples=80, deadline=None)
@given(
    w=arrays(np.float64, st.integers(1, 60), elements=st.floats(0.0, 10.0)),
    seed=st.integers(0, 2**31 - 1),
)
def test_count_and_floor_ceil_multiplicity(w: np.ndarray, seed: int) -> None:
    if not np.any(w > 0):
        w = w + 1.0
    idx = low_variance_resample(w, rng=np.random.default_rng(seed))
    assert idx.shape == (len(w),)
    counts = np.bincount(idx, minlength=len(w))
    expected = len(w) * w / w.sum()
    # Systematic resampling: each particle is drawn floor or ceil of M·w times.
    assert np.all(counts >= np.floor(expected - 1e-9))
    assert np.all(counts <= np.ceil(expected + 1e-9))
    assert np.all(counts[w == 0] == 0)


def test_heavy_particles_favoured_in_proportion() -> None:
    rng = np.random.default_rng(42)
    w = np.array([1.0, 2.0, 3.0, 4.0, 0.5, 0.25, 0.25])
    total = np.zeros(len(w))
    trials = 400
    for _ in range(trials):
        total += np.bincount(low_variance_resample(w, 100, rng), minlength=len(w))
    share = total / (trials * 100)
    np.testing.assert_allclose(share, w / w.sum(), atol=2e-3)
    # Unbiased: the heaviest particle gets 4× the lightest non-zero one within 2 %.
    assert share[3] / share[0] == pytest.approx(4.0, rel=0.02)


def test_other_output_size() -> None:
    idx = low_variance_resample([1.0, 1.0], 7, np.random.default_rng(0))
    assert idx.shape == (7,)
    assert set(np.bincount(idx).tolist()) <= {3, 4}


@pytest.mark.parametrize("w", [[0.0, 0.0], [1.0, -1.0], [1.0, np.nan], []])
def test_bad_weights(w: list[float]) -> None:
    with pytest.raises(InvalidValueError):
        low_variance_resample(w)
