"""Issue 10's targets on physics: forced slips scored apart, failures and load sharing."""

import math

import pytest

from heftkit.behaviour.result import TrialResult
from heftkit.report.targets_physics import (
    PHYSICAL_REASONS,
    PhysicsTargets,
    check_physics_targets,
    scored_trials,
)

NAN = math.nan


def _trial(
    k: int,
    *,
    reason: str | None = None,
    reduction: float = 55.0,
    ratio: float = 1.0,
    forced: bool = False,
    detected_s: float = NAN,
) -> TrialResult:
    failed = reason is not None
    return TrialResult(
        object=f"obj{k % 5}",
        grasp=k // 5,
        seed=0,
        policy="heftkit",
        outcome="failure" if failed else "success",
        failure_reason=reason,  # type: ignore[arg-type]
        failure_detail="why" if failed else "",
        ee1_reduction_pct=NAN if failed else reduction,
        ee2_increase_pct=NAN if failed else 45.0,
        ee2_ee1_ratio=NAN if failed else ratio,
        touches=8,
        wrist_turns=2,
        slip_injected=forced,
        slip_detected_s=detected_s,
        duration_s=120.0,
    )


def _verdicts(results: list[TrialResult]) -> dict[str, bool | None]:
    return {c.name: c.passed for c in check_physics_targets(results)}


def _sweep(failures: int, forced_detected: int = 5, forced: int = 5) -> list[TrialResult]:
    clean = [_trial(k) for k in range(21)]
    for k in range(failures):
        clean[k] = _trial(k, reason="out_of_reach")
    slips = [
        _trial(30 + k, forced=True, detected_s=0.3 if k < forced_detected else NAN)
        for k in range(forced)
    ]
    return clean + slips


def test_two_failures_in_21_clean_trials_pass_and_three_fail() -> None:
    assert _verdicts(_sweep(2))["physics_failures"] is True
    assert _verdicts(_sweep(3))["physics_failures"] is False


def test_forced_slips_are_not_counted_as_failures_or_successes() -> None:
    results = _sweep(2)
    # a forced slip's trial that failed after the detection does not count against the
    # failures; one that supported after it is not in the scored trials either
    results[-1] = _trial(40, reason="out_of_reach", forced=True, detected_s=2.0)
    assert _verdicts(results)["physics_failures"] is True
    assert all(not r.slip_injected for r in scored_trials(results))
    assert len(scored_trials(results)) == 21


def test_too_few_clean_trials_cannot_be_judged() -> None:
    results = [_trial(k) for k in range(19)]
    assert _verdicts(results)["physics_failures"] is None  # a short sweep: n/a, not a pass
    assert _verdicts([*results, _trial(19)])["physics_failures"] is True


def test_an_undetected_forced_slip_fails_its_target() -> None:
    assert _verdicts(_sweep(0))["forced_slip_reported"] is True
    assert _verdicts(_sweep(0, forced_detected=4))["forced_slip_reported"] is False
    assert _verdicts(_sweep(0, forced=0))["forced_slip_reported"] is None


@pytest.mark.parametrize("reason", PHYSICAL_REASONS)
def test_a_physical_failure_is_exempt_from_load_sharing(reason: str) -> None:
    results = _sweep(0)
    results[0] = _trial(0, reason=reason)
    assert _verdicts(results)["physics_load_shared"] is True


@pytest.mark.parametrize("reason", ["time_limit", "load_not_shared", "shape_not_confident"])
def test_a_failure_for_another_reason_misses_load_sharing(reason: str) -> None:
    results = _sweep(0)
    results[0] = _trial(0, reason=reason)
    check = {c.name: c for c in check_physics_targets(results)}["physics_load_shared"]
    assert check.passed is False
    assert "obj0 g0" in check.measured


@pytest.mark.parametrize(("reduction", "ratio"), [(39.9, 1.0), (55.0, 0.79), (55.0, 1.26)])
def test_a_support_out_of_the_band_misses_load_sharing(reduction: float, ratio: float) -> None:
    results = _sweep(0)
    results[3] = _trial(3, reduction=reduction, ratio=ratio)
    assert _verdicts(results)["physics_load_shared"] is False
    # a forced slip's trial out of the band is not judged here
    results = _sweep(0)
    results[-1] = _trial(44, reduction=reduction, ratio=ratio, forced=True, detected_s=0.2)
    assert _verdicts(results)["physics_load_shared"] is True


def test_thresholds_come_from_the_config() -> None:
    assert check_physics_targets(_sweep(3), PhysicsTargets(max_failures=3))[0].passed is True
