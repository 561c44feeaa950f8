"""The ranking of the measured contacts to support at (heftkit.behaviour.support_ranking)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

UP = np.array([1.0, 0.0, 0.0])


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

    from heftkit.behaviour.support_ranking import _predicted_score, _ranked_supports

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
