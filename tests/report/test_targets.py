"""The §7 targets: pass/fail from the trials, n/a when the sweep cannot judge."""

import dataclasses
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "sweep"))

import sweep_fakes

from heftkit.behaviour.events import EventLog
from heftkit.report.targets import check_targets, targets_markdown
from heftkit.sweep.spec import ObjectSource, plan_trials


def _results(policies=("heftkit", "symmetric")):
    plan = plan_trials([ObjectSource("cube", 3), ObjectSource("rod", 2)], policies=policies)
    return [sweep_fakes.run_trial(s, EventLog()).result for s in plan]


def _verdicts(results) -> dict[str, bool | None]:
    return {c.name: c.passed for c in check_targets(results)}


def test_fake_sweep_verdicts() -> None:
    v = _verdicts(_results())
    assert v["ee1_reduction"] is True  # heftkit: 50-60 %
    assert v["load_ratio"] is False  # 50/50 = 1 passes, 60/40 = 1.5 does not
    assert v["failures_explained"] is True
    assert v["touches"] is True  # exactly 12
    assert v["slip_detection"] is True
    assert v["no_false_alarm"] is True
    assert v["ahead_of_baseline"] is True


def test_each_violation_is_caught() -> None:
    results = _results()
    bad = []
    for r in results:
        if r.policy == "heftkit" and r.object == "rod" and r.grasp == 0:
            r = dataclasses.replace(r, ee1_reduction_pct=10.0, touches=30)
        if not r.slip_injected and r.policy == "symmetric" and r.object == "cube":
            r = dataclasses.replace(r, slip_detected_s=0.1)
        if r.slip_injected and r.policy == "heftkit":
            r = dataclasses.replace(r, slip_detected_s=0.9)
        if r.outcome == "failure":
            r = dataclasses.replace(r, failure_detail="")
        bad.append(r)
    v = _verdicts(bad)
    assert v["ee1_reduction"] is False
    assert v["touches"] is False
    assert v["no_false_alarm"] is False
    assert v["slip_detection"] is False
    assert v["failures_explained"] is False


def test_baseline_behind_and_not_applicable() -> None:
    results = [
        dataclasses.replace(r, ee1_reduction_pct=math.nan) if r.policy == "heftkit" else r
        for r in _results()
    ]
    assert _verdicts(results)["ahead_of_baseline"] is False  # no support counts 0 %
    only = _verdicts(_results(policies=("heftkit",)))
    assert only["ahead_of_baseline"] is None
    md = targets_markdown(check_targets(_results(policies=("heftkit",))))
    assert "n/a" in md and "pass" in md


def test_false_alarms_scored_against_ground_truth_where_known() -> None:
    results = _results()
    clean = next(i for i, r in enumerate(results) if not r.slip_injected)
    # A detection in a clean trial where the simulator made the grip slip: a true positive.
    results[clean] = dataclasses.replace(
        results[clean], slip_detected_s=0.3, slips_true=1, false_alarms=0
    )
    assert _verdicts(results)["no_false_alarm"] is True
    # The same detection with no slip behind it.
    results[clean] = dataclasses.replace(results[clean], slips_true=0, false_alarms=1)
    assert _verdicts(results)["no_false_alarm"] is False
    # A backend without ground truth (-1): any detection in a clean trial counts.
    results[clean] = dataclasses.replace(results[clean], slips_true=-1, false_alarms=-1)
    assert _verdicts(results)["no_false_alarm"] is False
