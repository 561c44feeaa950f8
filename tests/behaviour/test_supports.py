"""Support at ranked candidates in turn (heftkit.behaviour.supports)."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

import heftkit.behaviour.supports as support
from heftkit.behaviour.balance import BalanceOutcome
from heftkit.behaviour.config import BalanceConfig, BehaviourConfig
from heftkit.behaviour.trial import TrialStop
from heftkit.errors import CollisionError, ReachLimitError


class _Reading:
    tau1_nm = np.zeros(3)

    def norms(self, limits: object, norm: str) -> tuple[float, float]:
        return 100.0, 0.0


class _Trial:
    """The few parts of a Trial ``support_at`` uses, logging what it is asked."""

    def __init__(self) -> None:
        self.config = BehaviourConfig()
        self.initial = _Reading()
        self.limits = SimpleNamespace()
        self.torque_ceiling_nm = 100.0
        self.events: list[tuple[str, dict[str, Any]]] = []
        self.retracts = 0
        self.in_contact = False

    def enter(self, state: str, **data: Any) -> None:
        self.events.append((state, data))

    def emit(self, kind: str, **data: Any) -> None:
        self.events.append((kind, data))

    def read(self, duration_s: float) -> _Reading:
        assert not self.in_contact, "the balance's reading is taken with EE2 off the object"
        return _Reading()

    def retract(self) -> None:
        self.retracts += 1
        self.in_contact = False


def _candidates(points: list[list[float]]) -> list[tuple[np.ndarray, np.ndarray, float]]:
    up = np.array([0.0, 0.0, 1.0])
    return [(np.array(p, dtype=float), up, 50.0) for p in points]


def test_neighbours_of_a_point_out_of_reach_are_passed_over(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    pushed: list[list[float]] = []

    def balance(trial: object, point: np.ndarray, *args: object, **kw: object) -> BalanceOutcome:
        pushed.append(point.tolist())
        if point[0] < 0.1:  # the cluster near x = 0 has no route
            raise ReachLimitError(f"no route to {point.tolist()}")
        return BalanceOutcome(False, None, 50.0, 1, "not_converged", "not shared")

    monkeypatch.setattr(support, "balance_at", balance)
    trial = _Trial()
    # three refined touches 1-2 cm apart, then two contacts elsewhere
    cands = _candidates([[0.0, 0, 0], [0.015, 0, 0], [0.0, 0.02, 0], [0.3, 0, 0], [0.5, 0, 0]])
    with pytest.raises(TrialStop) as stop:
        support.support_at(trial, cands)  # type: ignore[arg-type]
    # the cluster's first refusal skips its neighbours; the three tries go elsewhere
    assert pushed == [[0.0, 0, 0], [0.3, 0, 0], [0.5, 0, 0]]
    assert stop.value.reason == "load_not_shared"
    assert "3 support points tried" in stop.value.detail
    skipped = [d["candidate"] for k, d in trial.events if k == "support_skipped"]
    assert skipped == [1, 2]


def test_neighbours_of_a_point_that_collided_are_passed_over(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # MuJoCo seed-1 hand_truck g3: two underside contacts 2 cm apart, pushed the same way,
    # both ran EE2's rod into the cross bar and used two of the three tries.
    pushed: list[list[float]] = []

    def balance(trial: object, point: np.ndarray, *args: object, **kw: object) -> BalanceOutcome:
        pushed.append(point.tolist())
        raise CollisionError("the rod touched the frame")

    monkeypatch.setattr(support, "balance_at", balance)
    trial = _Trial()
    cands = _candidates([[0.0, 0, 0], [0.015, 0, 0], [0.3, 0, 0]])
    # the same place pushed another way is another approach
    cands.insert(2, (np.array([0.0, 0.01, 0.0]), np.array([0.0, 1.0, 0.0]), 50.0))
    with pytest.raises(TrialStop) as stop:
        support.support_at(trial, cands)  # type: ignore[arg-type]
    assert pushed == [[0.0, 0, 0], [0.0, 0.01, 0.0], [0.3, 0, 0]]
    why = [d["why"] for k, d in trial.events if k == "support_skipped"]
    assert why == ["near a refused point"]
    assert stop.value.reason == "collision"  # every point tried collided: the paper's class
    assert "3 support points it tried (3 for a robot-object collision)" in stop.value.detail
    assert trial.retracts == 3


def test_points_refused_for_reach_and_collision_name_each_cause(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # MuJoCo seed-2 truss g4: the first push could not follow its line (the arm straining
    # at its reach), the second ran the rod into the truss; the detail said "reach or force
    # limits" for both
    def balance(trial: object, point: np.ndarray, *args: object, **kw: object) -> BalanceOutcome:
        if point[0] < 0.1:
            raise ReachLimitError("EE2 cannot follow its line")
        raise CollisionError("a2_rod touches obj_12 at t = 282.65 s")

    monkeypatch.setattr(support, "balance_at", balance)
    with pytest.raises(TrialStop) as stop:
        support.support_at(_Trial(), _candidates([[0.0, 0, 0], [0.3, 0, 0]]))  # type: ignore[arg-type]
    assert stop.value.reason == "out_of_reach"
    assert stop.value.detail == (
        "the arm refused each of the 2 support points it tried (1 for its reach, 1 for a "
        "robot-object collision); last: a2_rod touches obj_12 at t = 282.65 s"
    )


def test_no_candidates_is_out_of_reach() -> None:
    with pytest.raises(TrialStop, match="no measured contact") as stop:
        support.support_at(_Trial(), [])  # type: ignore[arg-type]
    assert stop.value.reason == "out_of_reach"


def test_neighbours_of_a_point_the_load_refuted_are_passed_over(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    pushed: list[list[float]] = []

    def balance(trial: object, point: np.ndarray, *args: object, **kw: object) -> BalanceOutcome:
        pushed.append(point.tolist())
        return BalanceOutcome(
            False, None, 50.0, 1, "no_reduction", "balanced here EE1 would drop only 10 %"
        )

    monkeypatch.setattr(support, "balance_at", balance)
    trial = _Trial()
    cands = _candidates([[0.0, 0, 0], [0.015, 0, 0], [0.3, 0, 0]])
    cands[2] = (cands[2][0], np.array([1.0, 0.0, 0.0]), 50.0)
    # the same place pushed another way is a different measurement
    cands.insert(2, (np.array([0.0, 0.01, 0.0]), np.array([0.0, 1.0, 0.0]), 50.0))
    with pytest.raises(TrialStop) as stop:
        support.support_at(trial, cands)  # type: ignore[arg-type]
    assert pushed == [[0.0, 0, 0], [0.0, 0.01, 0.0], [0.3, 0, 0]]
    why = [d["why"] for k, d in trial.events if k == "support_skipped"]
    assert why == ["near a point the measured load refuted"]
    assert stop.value.reason == "load_not_shared"
    assert "drop only 10 %" in stop.value.detail


class _RigTrial(_Trial):
    """A support rig: EE1 holds 200 N straight down, EE2's push of ``s`` up takes ``s``
    off it; the reads listed in ``drift`` add that to EE2's reading (a settling load)."""

    def __init__(self, drift: dict[int, float]) -> None:
        super().__init__()
        self.limits = SimpleNamespace(ee2_max_force_n=150.0)
        self.s = 0.0
        self.reads = 0
        self.drift = drift
        self.commands: list[float] = []

    def push(self, point_m: np.ndarray, direction: np.ndarray, force_n: float) -> Any:
        self.commands.append(force_n)
        self.s = force_n
        return SimpleNamespace(in_contact=True, force_n=force_n, point_m=point_m, slid=False)

    def read(self, duration_s: float) -> Any:  # type: ignore[override]
        extra = self.drift.get(self.reads, 0.0)
        self.reads += 1
        return SimpleNamespace(
            tau1_nm=np.zeros(3),
            f1_n=np.array([0.0, 0.0, 200.0 - self.s]),
            tau2_nm=np.zeros(3),
            f2_n=np.array([0.0, 0.0, self.s + extra]),
            norms=lambda limits, norm: (200.0 - self.s, self.s + extra),
        )


def test_a_drifted_verification_rebalances_at_the_same_point() -> None:
    trial = _RigTrial(drift={2: 60.0})  # reads: 0 before, 1 first push, 2 verify (drifted)
    trial.initial = SimpleNamespace(norms=lambda limits, norm: (200.0, 0.0))  # type: ignore[assignment]
    up = np.array([0.0, 0.0, 1.0])
    far = np.array([0.5, 0.0, 0.0])
    final = support.support_at(trial, [(np.zeros(3), up, 100.0), (far, up, 100.0)])  # type: ignore[arg-type]
    n1, n2 = final.norms(None, "paper")
    assert 0.8 <= n2 / n1 <= 1.25
    ratios = [d["ratio"] for k, d in trial.events if k == "verify" and "ratio" in d]
    assert len(ratios) == 2 and ratios[0] > 1.25  # drifted, re-balanced, verified again
    assert not any(k == "support" and d.get("candidate") == 1 for k, d in trial.events)
    assert len(trial.commands) >= 2 and trial.commands[1] != trial.commands[0]
    assert trial.retracts == 0


def test_the_last_touchs_contact_is_left_before_the_balances_reading(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def balance(trial: object, point: np.ndarray, *args: object, **kw: object) -> BalanceOutcome:
        raise ReachLimitError("out of reach")

    monkeypatch.setattr(support, "balance_at", balance)
    trial = _Trial()
    trial.in_contact = True  # the last shape touch left EE2 pressing on the object
    with pytest.raises(TrialStop):
        support.support_at(trial, _candidates([[0.0, 0.0, 0.0]]))  # type: ignore[arg-type]
    # retracted before the reading (which asserts EE2 is off), and after the refusal
    assert trial.retracts == 2


class _SaggingRigTrial(_RigTrial):
    """The rig, where the reads listed in ``sag`` add that to both hands' loads (EE2/EE1
    stays in the band while EE1's load rises back)."""

    def __init__(self, sag: dict[int, float]) -> None:
        super().__init__(drift={})
        self.sag = sag

    def read(self, duration_s: float) -> Any:  # type: ignore[override]
        extra = self.sag.get(self.reads, 0.0)
        self.reads += 1
        n1, n2 = 200.0 - self.s + extra, self.s + extra
        return SimpleNamespace(
            tau1_nm=np.zeros(3),
            f1_n=np.array([0.0, 0.0, n1]),
            tau2_nm=np.zeros(3),
            f2_n=np.array([0.0, 0.0, n2]),
            norms=lambda limits, norm: (n1, n2),
        )


def test_a_verification_in_the_band_below_the_reduction_floor_is_not_a_support() -> None:
    """MuJoCo seed-0 stanchion g0: the push read 41.3 % and EE2/EE1 1.06, the verifying
    reading 35.6 % and 1.00; the band alone passed it and the trial was scored a success
    under the 40 % floor."""
    trial = _SaggingRigTrial(sag={2: 35.0})  # reads: 0 before, 1 push, 2 verify (sagged)
    trial.initial = SimpleNamespace(norms=lambda limits, norm: (200.0, 0.0))  # type: ignore[assignment]
    up = np.array([0.0, 0.0, 1.0])
    final = support.support_at(trial, [(np.zeros(3), up, 100.0)])  # type: ignore[arg-type]
    n1, n2 = final.norms(None, "paper")
    assert 0.8 <= n2 / n1 <= 1.25
    assert 1.0 - n1 / 200.0 >= trial.config.balance.min_ee1_reduction
    verifies = [d for k, d in trial.events if k == "verify" and "ratio" in d]
    assert len(verifies) == 2  # the sagged one, then the re-balanced one
    assert 0.8 <= verifies[0]["ratio"] <= 1.25 and verifies[0]["ee1_reduction"] < 0.4
    assert any(k == "support" and d.get("rebalance") for k, d in trial.events)


def test_without_rebalances_a_sagged_verification_fails_the_point() -> None:
    trial = _SaggingRigTrial(sag={2: 35.0})
    trial.initial = SimpleNamespace(norms=lambda limits, norm: (200.0, 0.0))  # type: ignore[assignment]
    trial.config = BehaviourConfig(balance=BalanceConfig(verify_rebalances=0))
    with pytest.raises(TrialStop) as stop:
        support.support_at(trial, [(np.zeros(3), np.array([0.0, 0.0, 1.0]), 100.0)])  # type: ignore[arg-type]
    assert stop.value.reason == "load_not_shared"
    assert "32.5 % below its hold on verification" in stop.value.detail
