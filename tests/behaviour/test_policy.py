"""Push directions inside the support's friction cone (heftkit.behaviour.policy)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from heftkit.behaviour.policy import cone_directions, push_direction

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


class _RankTrial:
    """The parts of a Trial the support ranking reads: contacts below a held load whose
    COM is at ``com_m`` (EE1 frame, gravity along -x, up +x), every point reachable."""

    def __init__(self, points: np.ndarray, normals: np.ndarray, com_m: np.ndarray) -> None:
        from types import SimpleNamespace

        from heftkit.behaviour.config import BehaviourConfig

        self.config = BehaviourConfig()
        self._pts, self._nrm = points, normals
        self.estimate = SimpleNamespace(mass_kg=20.0, com_m=com_m)
        self.limits = SimpleNamespace(
            ee2_friction_coeff=0.5,
            ee2_max_force_n=150.0,
            ee1_max_force_n=600.0,
            ee1_max_torque_nm=200.0,
        )
        self.torque_ceiling_nm = float("inf")
        self.robot = SimpleNamespace(reachable=lambda p: np.ones(len(p), dtype=bool))

    def contact_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        return self._pts, self._nrm

    def gravity_ee1(self) -> np.ndarray:
        return -9.81 * UP


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(2, 8),
    com_y=st.floats(0.05, 0.5),
)
def test_a_contact_predicted_to_balance_under_the_cap_is_tried_first_whenever_one_is(
    seed: int, n: int, com_y: float
) -> None:
    from types import SimpleNamespace

    from heftkit.behaviour.policy import _predicted_score, _ranked_supports

    rng = np.random.default_rng(seed)
    # contacts on an underside (x = -0.1) spread along y, normals facing down-ish
    pts = np.column_stack([np.full(n, -0.1), rng.uniform(-0.3, 1.2, n), rng.uniform(-0.1, 0.1, n)])
    nrm = np.column_stack([-np.ones(n), rng.uniform(-0.4, 0.4, n), rng.uniform(-0.4, 0.4, n)])
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    trial = _RankTrial(pts, nrm, np.array([0.2, com_y, 0.0]))
    planner = SimpleNamespace(
        pool_=None, heuristics_=None, config=SimpleNamespace(seed_snap_m=0.01)
    )
    ranked = _ranked_supports(trial, planner, None)  # type: ignore[arg-type]
    cap = trial.config.balance.force_fraction_limit * 150.0
    feasible = [np.isfinite(_predicted_score(trial, p, d, 98.1)[0]) for p, d, _ in ranked]  # type: ignore[arg-type]
    if any(feasible):
        assert feasible[0]
        assert ranked[0][2] <= cap
    # the feasible ones come first, in order of predicted load
    assert feasible == sorted(feasible, reverse=True)


def test_a_pass_after_the_touch_cap_was_spent_says_so(monkeypatch: pytest.MonkeyPatch) -> None:
    """After a slip the trial probes the shape anew; with its touch cap already spent it
    makes no touch, and the stop says that (it said "none of the first 12 touches met the
    object" of touches that had met it before the slip: MuJoCo pallet g0, seed 0)."""
    from doubles import box_robot

    import heftkit.behaviour.policy as policy
    from heftkit.behaviour.config import BehaviourConfig
    from heftkit.behaviour.events import EventLog
    from heftkit.behaviour.trial import Trial, TrialStop

    cfg = BehaviourConfig()
    trial = Trial(box_robot(), cfg, EventLog())
    trial.touches = cfg.max_touches  # every touch spent before the slip
    monkeypatch.setattr(policy, "com_probe", lambda trial, n: None)
    monkeypatch.setattr(policy, "return_to_lift", lambda trial: None)
    monkeypatch.setattr(policy, "initial_shape_probes", lambda trial: 0)
    with pytest.raises(TrialStop) as stop:
        policy.run_heftkit(trial)
    assert stop.value.reason == "shape_not_confident"
    assert f"touch cap ({cfg.max_touches}" in stop.value.detail
    assert "none of the first" not in stop.value.detail
