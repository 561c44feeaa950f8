"""What one run of the behaviour reports (:class:`BehaviourReport`), and its
``trials.csv`` row (:func:`to_trial_result`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from heftkit.behaviour.result import FailureReason, Outcome, TrialResult
from heftkit.estimation import PayloadEstimate

__all__ = ["BehaviourReport", "to_trial_result"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class BehaviourReport:
    """The end of one trial: outcome, loads before and after, and what was learnt.

    Norm fields come in two kinds (:mod:`heftkit.behaviour.readings`): ``*_norm_*`` the
    paper's ``‖f‖ + ‖τ‖`` (N + N·m, Table I, Fig. 9) and ``*_limits_norm_*`` each hand's
    load over its own force and torque limits (dimensionless). *initial* is the lift
    (EE1 alone); *final* the last reading (EE2 supporting on success). All measured
    (per-axis medians of a still reading), never predicted.
    """

    outcome: Outcome
    """``"success"`` or ``"failure"``."""
    failure_reason: FailureReason | None
    """A :data:`~heftkit.behaviour.result.FAILURE_REASONS` entry; None on success."""
    failure_detail: str
    """One line a user can act on ("" on success)."""
    policy: str
    """``"heftkit"`` or ``"symmetric"``."""
    initial_norm_ee1: float
    """EE1's paper norm holding alone (Table I's reference), N + N·m."""
    initial_norm_ee2: float
    """EE2's paper norm before touching (its bias), N + N·m."""
    final_norm_ee1: float
    """EE1's paper norm at the end, N + N·m."""
    final_norm_ee2: float
    """EE2's paper norm at the end, N + N·m."""
    initial_limits_norm_ee1: float
    """EE1's limits norm holding alone."""
    initial_limits_norm_ee2: float
    """EE2's limits norm before touching."""
    final_limits_norm_ee1: float
    """EE1's limits norm at the end."""
    final_limits_norm_ee2: float
    """EE2's limits norm at the end."""
    supported: bool
    """EE2 ended pushing on the object (the final norms are a support's)."""
    series_t_s: Array
    """Sample times (n,) of every reading, s (Fig. 9)."""
    series_ee1: Array
    """EE1 paper norm per sample (n,) (NaN for dropped samples)."""
    series_ee2: Array
    """EE2 paper norm per sample (n,)."""
    touches: int
    """Guarded moves of EE2."""
    wrist_turns: int
    """Wrist turns of EE1."""
    pushes: int
    """Pushes of EE2 (balance iterations over all support points)."""
    slip_detected_t_s: float
    """Robot-clock time of the first slip detection, s; NaN if none."""
    slip_detections_t_s: tuple[float, ...]
    """Robot-clock times of every slip detection, s, in order."""
    duration_s: float
    """Robot-clock length of the trial, s."""
    compute_s: float
    """Wall-clock time of the whole call, s (the behaviour and, for a simulator, the robot's
    own computing; not reproducible, never compared in tests)."""
    estimate: PayloadEstimate | None
    """The final payload estimate (EE1 frame); None if the trial ended before one."""
    contacts_m: Array
    """Contacts (k, 3) the shape model was fitted from, EE1, m."""
    normals: Array
    """Their outward unit normals (k, 3)."""
    free_m: Array
    """Free-space points (f, 3), EE1, m."""
    support_point_m: Array | None
    """Where EE2 supports at the end (3,), EE1, m; None if not supporting."""
    support_force_n: float
    """Push force at the end, N (0 when not supporting)."""

    @property
    def ee1_reduction_pct(self) -> float:
        """100 · (1 − final/initial EE1 paper norm); NaN when EE2 did not support."""
        if not self.supported or not self.initial_norm_ee1 > 0:
            return float("nan")
        return 100.0 * (1.0 - self.final_norm_ee1 / self.initial_norm_ee1)

    @property
    def ee2_increase_pct(self) -> float:
        """100 · (final − initial EE2 norm) / initial EE1 norm; NaN when not supporting."""
        if not self.supported or not self.initial_norm_ee1 > 0:
            return float("nan")
        return 100.0 * (self.final_norm_ee2 - self.initial_norm_ee2) / self.initial_norm_ee1

    @property
    def ee2_ee1_ratio(self) -> float:
        """Final EE2 / EE1 paper norm; NaN when not supporting."""
        if not self.supported or not self.final_norm_ee1 > 0:
            return float("nan")
        return self.final_norm_ee2 / self.final_norm_ee1


def to_trial_result(
    report: BehaviourReport,
    *,
    object_name: str,
    grasp: int,
    seed: int,
    slip_injected: bool,
    slip_start_t_s: float = float("nan"),
) -> TrialResult:
    """The ``trials.csv`` row of a report.

    ``slip_detected_s`` is the delay from ``slip_start_t_s`` (the simulator's slip start,
    robot clock) to the first detection at or after it; NaN when none was, or no start is
    known.
    """
    after = [t for t in report.slip_detections_t_s if t >= slip_start_t_s]
    delay = after[0] - slip_start_t_s if after else float("nan")
    if not math.isfinite(delay):
        delay = float("nan")
    return TrialResult(
        object=object_name,
        grasp=grasp,
        seed=seed,
        policy=report.policy,
        outcome=report.outcome,
        failure_reason=report.failure_reason,
        failure_detail=report.failure_detail,
        ee1_reduction_pct=report.ee1_reduction_pct,
        ee2_increase_pct=report.ee2_increase_pct,
        ee2_ee1_ratio=report.ee2_ee1_ratio,
        touches=report.touches,
        wrist_turns=report.wrist_turns,
        slip_injected=slip_injected,
        slip_detected_s=delay,
        duration_s=report.duration_s,
    )
