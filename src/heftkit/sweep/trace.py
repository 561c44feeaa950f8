"""What a trial leaves for the figures: its wrench-norm series and its touches.

The runner appends a trial's :class:`TrialTrace` to the trial's event log as its last event
(``kind == "trace"``), so the figures are drawn from the logs on disk alone: a resumed sweep
draws the same figures as an uninterrupted one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit._validation import as_array
from heftkit.behaviour.result import TrialResult
from heftkit.errors import DataFormatError, ShapeError

if TYPE_CHECKING:
    from heftkit.behaviour import BehaviourReport
    from heftkit.sweep.spec import TrialSpec

__all__ = ["TRACE_KIND", "TrialOutput", "TrialTrace", "not_run"]

Array = NDArray[np.float64]

#: Event kind of the trace a trial's log ends with.
TRACE_KIND = "trace"


def _points(value: ArrayLike | None, name: str) -> Array:
    if value is None:
        return np.zeros((0, 3))
    arr = np.asarray(value, dtype=float)
    if arr.size == 0:
        return np.zeros((0, 3))
    return as_array(arr, (None, 3), name)


@dataclass(frozen=True)
class TrialTrace:
    """The time series and touches of one trial (EE1 frame, SI units)."""

    t_s: Array
    """Sample times (n,) of the wrench norms, s, robot clock."""
    ee1_norm: Array
    """EE1 wrench norm (n,) at those times (the behaviour's norm, its units; NaN for a
    dropped sample)."""
    ee2_norm: Array
    """EE2 wrench norm (n,)."""
    initial_ee1_norm: float
    """EE1's wrench norm while it held the object alone (Fig. 9 scales by it)."""
    contacts_m: Array
    """Contact points (k, 3) of the second hand's touches, EE1 frame, m."""
    normals: Array
    """Outward unit normals (k, 3) measured at the contacts."""
    free_m: Array
    """End points (f, 3) of guarded moves that found no surface, EE1 frame, m."""

    def __post_init__(self) -> None:
        t = as_array(self.t_s, (None,), "TrialTrace.t_s")
        n = len(t)
        object.__setattr__(self, "t_s", t)
        for name in ("ee1_norm", "ee2_norm"):  # NaN marks a dropped sample
            arr = as_array(getattr(self, name), (n,), f"TrialTrace.{name}", finite=False)
            object.__setattr__(self, name, arr)
        contacts = _points(self.contacts_m, "TrialTrace.contacts_m")
        normals = _points(self.normals, "TrialTrace.normals")
        if len(normals) != len(contacts):
            raise ShapeError(f"TrialTrace: {len(contacts)} contacts but {len(normals)} normals")
        object.__setattr__(self, "contacts_m", contacts)
        object.__setattr__(self, "normals", normals)
        object.__setattr__(self, "free_m", _points(self.free_m, "TrialTrace.free_m"))

    @classmethod
    def empty(cls) -> TrialTrace:
        """The trace of a trial that never ran (no series, no touches)."""
        none, points = np.zeros(0), np.zeros((0, 3))
        return cls(none, none, none, math.nan, points, points, points)

    @classmethod
    def of_report(cls, report: BehaviourReport) -> TrialTrace:
        """The trace of a finished behaviour run."""
        return cls(
            t_s=report.series_t_s,
            ee1_norm=report.series_ee1,
            ee2_norm=report.series_ee2,
            initial_ee1_norm=report.initial_norm_ee1,
            contacts_m=report.contacts_m,
            normals=report.normals,
            free_m=report.free_m,
        )

    def as_event(self) -> dict[str, Any]:
        """The trace as event fields (plain lists)."""
        return {
            "t_s_series": self.t_s.tolist(),
            "ee1_norm": self.ee1_norm.tolist(),
            "ee2_norm": self.ee2_norm.tolist(),
            "initial_ee1_norm": float(self.initial_ee1_norm),
            "contacts_m": self.contacts_m.tolist(),
            "normals": self.normals.tolist(),
            "free_m": self.free_m.tolist(),
        }

    @classmethod
    def from_events(cls, events: list[dict[str, Any]], source: str) -> TrialTrace:
        """The trace at the end of a trial's events.

        Raises
        ------
        DataFormatError
            No trace event, or one missing a field (``source`` names the log).
        """
        traces = [e for e in events if e.get("kind") == TRACE_KIND]
        if not traces:
            raise DataFormatError(f"{source}: no {TRACE_KIND!r} event (trial did not finish)")
        e = traces[-1]
        try:
            return cls(
                t_s=np.asarray(e["t_s_series"], dtype=float),
                ee1_norm=np.asarray(e["ee1_norm"], dtype=float),
                ee2_norm=np.asarray(e["ee2_norm"], dtype=float),
                initial_ee1_norm=(
                    math.nan if e["initial_ee1_norm"] is None else float(e["initial_ee1_norm"])
                ),
                contacts_m=e["contacts_m"],
                normals=e["normals"],
                free_m=e["free_m"],
            )
        except (KeyError, TypeError) as exc:
            raise DataFormatError(f"{source}: trace event lacks a field ({exc})") from None


@dataclass(frozen=True)
class TrialOutput:
    """What a trial function returns: the ``trials.csv`` row and the figures' trace."""

    result: TrialResult
    """The trial's result (one ``trials.csv`` row)."""
    trace: TrialTrace
    """Its series and touches."""


def not_run(spec: TrialSpec, reason: str, detail: str) -> TrialOutput:
    """The output of a trial that failed before the behaviour ran (set-up refused, a crash):
    a failure row with ``reason`` (one of ``FAILURE_REASONS``) and ``detail``, no trace."""
    nan = math.nan
    result = TrialResult(
        object=spec.object, grasp=spec.grasp, seed=spec.seed, policy=spec.policy,
        outcome="failure", failure_reason=reason,  # type: ignore[arg-type]
        failure_detail=detail, ee1_reduction_pct=nan, ee2_increase_pct=nan, ee2_ee1_ratio=nan,
        touches=0, wrist_turns=0, slip_injected=spec.slip_injected, slip_detected_s=nan,
        duration_s=0.0,
    )  # fmt: skip
    return TrialOutput(result, TrialTrace.empty())
