"""The targets of a sweep on independent physics (issue 10 §4, the MuJoCo robot).

On physics the issue asks for more than the statics targets (:mod:`heftkit.report.targets`),
and scores a forced slip apart:

* **failures** — at most ``max_failures`` failures in at least ``min_trials`` trials without
  a forced slip (the paper: 7 in 25);
* **load shared** — every trial without a forced slip that does not fail for a stated
  physical reason (:data:`PHYSICAL_REASONS`: the paper's out of reach, robot–object
  collision, insufficient grip / slip, and the arm's force limit) reduces EE1's wrench norm
  by at least ``min_ee1_reduction_pct`` with EE2/EE1 in ``ratio_range``; a trial that fails
  for another reason (time, confidence, a load the balance could not share) misses it;
* **forced slips** — every trial whose grip was weakened on purpose detects the slip and
  reports it. Such a trial is never scored as a success: what the behaviour did after the
  detection (probe again, support) is reported beside it, and Table I leaves it out
  (:func:`scored_trials`).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

from heftkit.behaviour.result import TrialResult
from heftkit.report.targets import TargetCheck

__all__ = ["PHYSICAL_REASONS", "PhysicsTargets", "check_physics_targets", "scored_trials"]

#: Failure reasons that are a stated physical cause (the paper's failure classes, and the
#: arm's force limit): a trial failing so is exempt from the load-sharing target.
PHYSICAL_REASONS: tuple[str, ...] = (
    "out_of_reach",
    "collision",
    "grip_limit",
    "slip",
    "no_support_within_force_limits",
)


@dataclass(frozen=True)
class PhysicsTargets:
    """Thresholds of issue 10 §4."""

    max_failures: int = 2
    """Failures allowed among the trials without a forced slip (default 2)."""
    min_trials: int = 20
    """Trials without a forced slip the failure count needs, at least (default 20)."""
    min_ee1_reduction_pct: float = 40.0
    """EE1 wrench-norm reduction every non-failing trial reaches, % (default 40)."""
    ratio_range: tuple[float, float] = (0.8, 1.25)
    """EE2/EE1 wrench norms of every non-failing trial lie in this range (default
    0.8-1.25)."""
    policy: str = "heftkit"
    """Policy the targets are judged on (default ``"heftkit"``)."""


def scored_trials(results: Sequence[TrialResult]) -> list[TrialResult]:
    """The trials scored as successes or failures on physics: those without a forced slip
    (a forced slip's trial is reported apart, never as a success)."""
    return [r for r in results if not r.slip_injected]


def _shared(r: TrialResult, t: PhysicsTargets) -> bool:
    lo, hi = t.ratio_range
    return (
        r.outcome == "success"
        and math.isfinite(r.ee1_reduction_pct)
        and r.ee1_reduction_pct >= t.min_ee1_reduction_pct
        and math.isfinite(r.ee2_ee1_ratio)
        and lo <= r.ee2_ee1_ratio <= hi
    )


def check_physics_targets(
    results: Sequence[TrialResult], targets: PhysicsTargets | None = None
) -> list[TargetCheck]:
    """Judge ``results`` against :class:`PhysicsTargets` (defaults when None)."""
    t = targets or PhysicsTargets()
    ours = [r for r in results if r.policy == t.policy]
    scored = scored_trials(ours)
    forced = [r for r in ours if r.slip_injected]
    checks: list[TargetCheck] = []

    failed = [r for r in scored if r.outcome == "failure"]
    reasons = Counter(str(r.failure_reason) for r in failed)
    listed = ", ".join(f"{k} {n}" for k, n in sorted(reasons.items()))
    all_failed = sum(1 for r in ours if r.outcome == "failure")
    checks.append(
        TargetCheck(
            "physics_failures",
            f"<= {t.max_failures} failures in >= {t.min_trials} {t.policy} trials without a "
            "forced slip",
            f"{len(failed)} in {len(scored)} trials"
            + (f" ({listed})" if listed else "")
            + f"; {all_failed} in all {len(ours)}",
            # fewer trials than the target names cannot judge it (a short sweep)
            (len(failed) <= t.max_failures) if len(scored) >= t.min_trials else None,
        )
    )

    judged = [
        r for r in scored if not (r.outcome == "failure" and r.failure_reason in PHYSICAL_REASONS)
    ]
    short = [r for r in judged if not _shared(r, t)]
    lo, hi = t.ratio_range
    named = ", ".join(f"{r.object} g{r.grasp}" for r in short)
    checks.append(
        TargetCheck(
            "physics_load_shared",
            f"EE1 reduced >= {t.min_ee1_reduction_pct:g} % with EE2/EE1 in [{lo:g}, {hi:g}] in "
            "every trial without a forced slip that does not fail for a physical reason",
            f"{len(judged) - len(short)}/{len(judged)} trials"
            + (f"; not: {named}" if named else ""),
            (not short) if judged else None,
        )
    )

    detected = [r for r in forced if math.isfinite(r.slip_detected_s)]
    after = sum(1 for r in forced if r.outcome == "success")
    delays = [r.slip_detected_s for r in detected]
    span = f" ({min(delays):.2f}-{max(delays):.2f} s after onset)" if delays else ""
    checks.append(
        TargetCheck(
            "forced_slip_reported",
            "every forced slip (grip weakened) detected and reported, none scored as a success",
            f"{len(detected)}/{len(forced)} detected{span}; {after} supported the object after "
            "the detection, reported apart, not as successes",
            (len(detected) == len(forced)) if forced else None,
        )
    )
    return checks
