"""The issue's targets for a reproduced sweep (issue 9 §7), each with pass/fail and the number.

Targets are judged on the trials of the ``heftkit`` policy, except the comparison with the
paper's ``symmetric`` policy (same trials) and the failure and false-alarm checks (every
trial). A target that the sweep cannot judge (no injected slip, no symmetric trials) is
reported as not applicable, never as passed.
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from heftkit.behaviour.result import FAILURE_REASONS, TrialResult
from heftkit.io._atomic import atomic_write_text

#: A failure reason that explains nothing (the behaviour's code raised or gave up).
UNEXPLAINED_REASON = "internal_error"

__all__ = ["TargetCheck", "Targets", "check_targets", "targets_markdown", "write_targets"]


@dataclass(frozen=True)
class Targets:
    """Thresholds of issue 9 §7."""

    min_ee1_reduction_pct: float = 40.0
    """Every trial reduces EE1's wrench norm by at least this, % (default 40)."""
    ratio_range: tuple[float, float] = (0.8, 1.25)
    """Every trial ends with EE2/EE1 wrench norms in this range (default 0.8-1.25)."""
    max_mean_touches: float = 12.0
    """Mean guarded moves per object at most this (default 12)."""
    max_slip_delay_s: float = 0.5
    """An injected slip counts as detected when found within this delay, s (default 0.5)."""
    min_slip_detected_fraction: float = 0.95
    """Fraction of injected slips detected in time, at least (default 0.95)."""
    policy: str = "heftkit"
    """Policy the targets are judged on (default ``"heftkit"``)."""
    baseline: str = "symmetric"
    """Policy heftkit must beat on mean EE1 reduction, per object (default ``"symmetric"``)."""


@dataclass(frozen=True)
class TargetCheck:
    """One target's verdict."""

    name: str
    """Short identifier."""
    target: str
    """What the target asks."""
    measured: str
    """What the sweep measured."""
    passed: bool | None
    """True / False; None when the sweep cannot judge it."""

    @property
    def verdict(self) -> str:
        """``pass``, ``FAIL`` or ``n/a``."""
        return "n/a" if self.passed is None else ("pass" if self.passed else "FAIL")


def _reduction_or_zero(r: TrialResult) -> float:
    """EE1 reduction, 0 for a trial without support (no support, no reduction)."""
    return r.ee1_reduction_pct if math.isfinite(r.ee1_reduction_pct) else 0.0


def _false_alarm(r: TrialResult) -> bool:
    """A trial with a slip detection no slip explains: scored against the ground truth
    where the backend knows it (``false_alarms`` ≥ 0), else any detection in it."""
    if r.false_alarms >= 0:
        return r.false_alarms > 0
    return math.isfinite(r.slip_detected_s) or r.failure_reason == "slip"


def check_targets(
    results: Sequence[TrialResult], targets: Targets | None = None
) -> list[TargetCheck]:
    """Judge ``results`` against :class:`Targets` (defaults when None)."""
    t = targets or Targets()
    ours = [r for r in results if r.policy == t.policy]
    checks: list[TargetCheck] = []
    n = len(ours)

    red = [r.ee1_reduction_pct for r in ours]
    ok_red = [v for v in red if math.isfinite(v) and v >= t.min_ee1_reduction_pct]
    finite_red = [v for v in red if math.isfinite(v)]
    worst = f", lowest {min(finite_red):.1f} %" if finite_red else ""
    checks.append(
        TargetCheck(
            "ee1_reduction",
            f"every {t.policy} trial reduces EE1's wrench norm by >= {t.min_ee1_reduction_pct:g} %",
            f"{len(ok_red)}/{n} trials{worst}",
            (len(ok_red) == n) if n else None,
        )
    )

    lo, hi = t.ratio_range
    ratios = [r.ee2_ee1_ratio for r in ours]
    ok_ratio = [v for v in ratios if math.isfinite(v) and lo <= v <= hi]
    checks.append(
        TargetCheck(
            "load_ratio",
            f"every {t.policy} trial ends with EE2/EE1 in [{lo:g}, {hi:g}]",
            f"{len(ok_ratio)}/{n} trials",
            (len(ok_ratio) == n) if n else None,
        )
    )

    failed = [r for r in results if r.outcome == "failure"]
    unexplained = [
        r
        for r in failed
        if r.failure_reason not in FAILURE_REASONS
        or r.failure_reason == UNEXPLAINED_REASON
        or not r.failure_detail.strip()
    ]
    checks.append(
        TargetCheck(
            "failures_explained",
            "every failure has a reason and a detail a user can act on",
            f"{len(failed)} failures, {len(unexplained)} unexplained",
            not unexplained,
        )
    )

    per_object: dict[str, list[int]] = {}
    for r in ours:
        per_object.setdefault(r.object, []).append(r.touches)
    means = {k: float(np.mean(v)) for k, v in per_object.items()}
    top = max(means, key=lambda k: means[k]) if means else ""
    checks.append(
        TargetCheck(
            "touches",
            f"mean touches per object <= {t.max_mean_touches:g}",
            f"highest {means[top]:.1f} ({top})" if means else "no trials",
            all(v <= t.max_mean_touches for v in means.values()) if means else None,
        )
    )

    slips = [r for r in ours if r.slip_injected]
    in_time = [
        r
        for r in slips
        if math.isfinite(r.slip_detected_s) and 0.0 <= r.slip_detected_s <= t.max_slip_delay_s
    ]
    delays = [r.slip_detected_s for r in slips if math.isfinite(r.slip_detected_s)]
    slowest = f", slowest {max(delays):.2f} s" if delays else ""
    checks.append(
        TargetCheck(
            "slip_detection",
            f">= {100 * t.min_slip_detected_fraction:g} % of injected slips detected within "
            f"{t.max_slip_delay_s:g} s",
            f"{len(in_time)}/{len(slips)} detected in time{slowest}",
            (len(in_time) >= t.min_slip_detected_fraction * len(slips)) if slips else None,
        )
    )

    clean = [r for r in results if not r.slip_injected]
    alarms = [r for r in clean if _false_alarm(r)]
    grip = sum(1 for r in clean if r.slips_true > 0)
    checks.append(
        TargetCheck(
            "no_false_alarm",
            "no slip reported where none happened (a detected grip-limit slip is a true positive)",
            f"{len(alarms)} false alarms in {len(clean)} trials without an injected slip "
            f"({grip} with a grip slip)",
            not alarms if clean else None,
        )
    )

    base = [r for r in results if r.policy == t.baseline]
    objects = list(dict.fromkeys(r.object for r in ours))
    behind = []
    margins = []
    for obj in objects:
        a = [_reduction_or_zero(r) for r in ours if r.object == obj]
        b = [_reduction_or_zero(r) for r in base if r.object == obj]
        if not b:
            continue
        margin = float(np.mean(a) - np.mean(b))
        margins.append(margin)
        if margin <= 0:
            behind.append(obj)
    judged = bool(margins)
    checks.append(
        TargetCheck(
            "ahead_of_baseline",
            f"{t.policy} ahead of {t.baseline} on mean EE1 reduction for every object "
            "(failed trials count 0 %)",
            (
                f"ahead on {len(margins) - len(behind)}/{len(margins)} objects, smallest margin "
                f"{min(margins):+.1f} points"
                + (f"; behind on {', '.join(behind)}" if behind else "")
            )
            if judged
            else f"no {t.baseline} trials",
            (not behind) if judged else None,
        )
    )
    return checks


def targets_markdown(checks: Sequence[TargetCheck]) -> str:
    """The verdicts as a Markdown table."""
    lines = ["| target | measured | verdict |", "|---|---|---|"]
    lines += [f"| {c.target} | {c.measured} | {c.verdict} |" for c in checks]
    return "\n".join(lines) + "\n"


def write_targets(path: str | os.PathLike[str], checks: Sequence[TargetCheck]) -> None:
    """Write ``targets.csv`` (name, target, measured, verdict) atomically."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["name", "target", "measured", "verdict"])
    for c in checks:
        writer.writerow([c.name, c.target, c.measured, c.verdict])
    atomic_write_text(path, buf.getvalue())
