"""Ellipsoids, frame orientations, arrows and colour ramps the view draws."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from heftkit.errors import InvalidValueError
from heftkit.view.geometry import (
    HIGH_COLOUR,
    LOW_COLOUR,
    arrow_segments,
    ellipsoid_mesh,
    ramp_colours,
    wxyz_with_z_along,
)

vectors = st.lists(st.floats(-3, 3), min_size=3, max_size=3).map(np.array)


@settings(max_examples=40, deadline=None)
@given(a=st.lists(st.floats(-1, 1), min_size=9, max_size=9), k=st.sampled_from([1.0, 3.0]))
def test_ellipsoid_vertices_lie_at_k_sigma(a: list[float], k: float) -> None:
    A = np.array(a).reshape(3, 3)
    cov = A @ A.T + 0.01 * np.eye(3)
    center = np.array([0.3, -0.1, 0.2])
    v, f = ellipsoid_mesh(center, cov, k)
    d = v - center
    mahal = np.einsum("ij,jk,ik->i", d, np.linalg.inv(cov), d)
    np.testing.assert_allclose(mahal, k**2, rtol=1e-6)
    assert f.shape[1] == 3 and f.max() < len(v)


def test_ellipsoid_rejects_bad_input() -> None:
    with pytest.raises(InvalidValueError, match="k_sigma must be > 0, got 0"):
        ellipsoid_mesh(np.zeros(3), np.eye(3), 0.0)
    with pytest.raises(InvalidValueError, match="symmetric"):
        ellipsoid_mesh(np.zeros(3), np.array([[1, 1, 0], [0, 1, 0], [0, 0, 1.0]]), 1.0)


@settings(max_examples=60, deadline=None)
@given(d=vectors)
def test_wxyz_puts_z_along_the_direction(d: np.ndarray) -> None:
    if np.linalg.norm(d) < 1e-3:
        return
    w, x, y, z = wxyz_with_z_along(d)
    z_axis = Rotation.from_quat([x, y, z, w]).apply([0.0, 0.0, 1.0])
    np.testing.assert_allclose(z_axis, d / np.linalg.norm(d), atol=1e-9)


def test_wxyz_handles_minus_z_and_refuses_zero() -> None:
    w, x, y, z = wxyz_with_z_along([0, 0, -2.0])
    np.testing.assert_allclose(Rotation.from_quat([x, y, z, w]).apply([0, 0, 1.0]), [0, 0, -1])
    with pytest.raises(InvalidValueError, match="non-zero"):
        wxyz_with_z_along(np.zeros(3))


def test_arrows_and_ramps() -> None:
    seg = arrow_segments([[1.0, 0, 0]], [[0, 2.0, 0]], 0.5)
    np.testing.assert_allclose(seg, [[[1, 0, 0], [1, 1, 0]]])
    c = ramp_colours([0.0, 0.5, 1.0, np.nan], 0.0, 1.0)
    np.testing.assert_array_equal(c[0], LOW_COLOUR)
    np.testing.assert_array_equal(c[2], HIGH_COLOUR)
    np.testing.assert_array_equal(c[3], LOW_COLOUR)  # non-finite: low, never NaN
    assert c.dtype == np.uint8 and LOW_COLOUR[0] < c[1][0] < HIGH_COLOUR[0]
