"""Push directions inside the support's friction cone (heftkit.behaviour.push_cone)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from heftkit.behaviour.push_cone import cone_directions, push_direction

UP = np.array([1.0, 0.0, 0.0])

_unit = (
    st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1))
    .map(np.array)
    .filter(lambda v: np.linalg.norm(v) > 0.1)
    .map(lambda v: v / np.linalg.norm(v))
)


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.arccos(np.clip(a @ b, -1.0, 1.0)))


@settings(max_examples=200, deadline=None)
@given(normal=_unit, cone=st.floats(0.0, 1.2))
def test_the_push_stays_in_the_cone_and_comes_nearest_up(normal: np.ndarray, cone: float) -> None:
    inward = -normal
    d = push_direction(normal, UP, cone)
    assert abs(float(np.linalg.norm(d)) - 1.0) < 1e-9
    assert _angle(d, inward) <= cone + 1e-6  # never outside: the hand does not slide
    # nearest up among the directions in the cone: up itself, or the edge toward it
    expected = max(0.0, _angle(UP, inward) - cone)
    assert _angle(d, UP) <= expected + 1e-6


def test_up_inside_the_cone_is_pushed_straight_up() -> None:
    normal = -np.array([np.cos(0.2), np.sin(0.2), 0.0])  # inward 0.2 rad off up
    np.testing.assert_allclose(push_direction(normal, UP, 0.3), UP)
    d = push_direction(normal, UP, 0.1)  # up outside: the edge, 0.1 rad off the normal
    assert abs(_angle(d, -normal) - 0.1) < 1e-6 and abs(_angle(d, UP) - 0.1) < 1e-6


def test_frictionless_contact_pushes_along_the_normal_only() -> None:
    normal = -np.array([np.cos(0.6), 0.0, np.sin(0.6)])
    dirs = cone_directions(normal, UP, 0.0)
    assert dirs.shape == (1, 3)
    np.testing.assert_allclose(dirs[0], -normal, atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(normal=_unit, cone=st.floats(0.05, 1.0))
def test_every_candidate_direction_lies_in_the_cone(normal: np.ndarray, cone: float) -> None:
    dirs = cone_directions(normal, UP, cone)
    np.testing.assert_allclose(dirs[0], push_direction(normal, UP, cone))
    assert len(dirs) > 2
    for d in dirs:
        assert _angle(d, -normal) <= cone + 1e-6


def test_a_nearly_antiparallel_up_still_picks_the_nearest_edge() -> None:
    # Hypothesis found it on a clean clone: up 5.4e-7 rad from straight out of the surface
    # took the degenerate branch (a distance tolerance) and an edge 1.1e-6 rad too far.
    normal = np.array([1.0, 0.0, -5.44956752e-07])
    d = push_direction(normal, UP, 1.0)
    expected = _angle(UP, -normal / np.linalg.norm(normal)) - 1.0
    assert _angle(d, UP) <= expected + 1e-9
