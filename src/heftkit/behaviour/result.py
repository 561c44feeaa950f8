"""How a trial of the behaviour ended: success, or a failure with a reason a user can act on."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any, Literal, get_args

from heftkit.errors import ConfigError

__all__ = ["FAILURE_REASONS", "OUTCOMES", "FailureReason", "Outcome", "TrialResult"]

Outcome = Literal["success", "failure"]
#: Ends of a trial.
OUTCOMES: tuple[str, ...] = get_args(Outcome)

FailureReason = Literal[
    "out_of_reach",
    "grip_limit",
    "no_support_within_force_limits",
    "shape_not_confident",
    "com_not_confident",
    "slip",
    "load_not_shared",
    "time_limit",
    "robot_error",
    "collision",
    "internal_error",
]
#: Why a trial failed; each names what the user can change (see docs/behaviour.md).
FAILURE_REASONS: tuple[str, ...] = get_args(FailureReason)


@dataclass(frozen=True)
class TrialResult:
    """One trial: an object held at one operator grasp, run by one policy with one seed.

    Wrench-norm figures follow the paper's Table I: percentages of EE1's wrench norm while
    it holds the object alone (the *initial* EE1 norm), from the measured wrenches.
    """

    object: str
    """Object name."""
    grasp: int
    """Index of the operator grasp location."""
    seed: int
    """Seed of the trial (simulator noise, behaviour randomness)."""
    policy: str
    """Which behaviour ran: ``"heftkit"`` or the paper's ``"symmetric"`` baseline."""
    outcome: Outcome
    """``"success"`` (EE2 supports the object, load shared within tolerance) or
    ``"failure"``."""
    failure_reason: FailureReason | None
    """Why it failed (None on success)."""
    failure_detail: str
    """One line a user can act on ("" on success)."""
    ee1_reduction_pct: float
    """100 · (1 − final EE1 norm / initial EE1 norm); NaN when EE2 never supported."""
    ee2_increase_pct: float
    """100 · (final EE2 norm − initial EE2 norm) / initial EE1 norm; NaN likewise."""
    ee2_ee1_ratio: float
    """Final EE2 norm / final EE1 norm; NaN likewise."""
    touches: int
    """Guarded moves of the second hand (shape probes and confirming touches)."""
    wrist_turns: int
    """Wrist turns of the holding hand (COM probes)."""
    slip_injected: bool
    """Whether the simulator was told to make the object slip in the hand."""
    slip_detected_s: float
    """Delay from the slip's start to its detection, s; NaN when none was detected."""
    duration_s: float
    """Robot-clock length of the trial, s."""
    slips_true: int = -1
    """Ground-truth slips in the trial (injected and grip, from a simulator); -1 when the
    robot knows none (a real robot)."""
    false_alarms: int = -1
    """Slip detections that no ground-truth slip explains; -1 when unknown."""

    def __post_init__(self) -> None:
        if self.outcome not in OUTCOMES:
            raise ConfigError(
                f"TrialResult.outcome must be one of {OUTCOMES}, got {self.outcome!r}"
            )
        if self.outcome == "failure" and self.failure_reason not in FAILURE_REASONS:
            raise ConfigError(
                f"TrialResult.failure_reason must be one of {FAILURE_REASONS}, "
                f"got {self.failure_reason!r}"
            )
        if self.outcome == "success" and self.failure_reason is not None:
            raise ConfigError("a successful TrialResult has no failure_reason")

    def as_row(self) -> dict[str, Any]:
        """The ``trials.csv`` row: every field, NaN as an empty string, None as ""."""
        row: dict[str, Any] = {}
        for key, value in asdict(self).items():
            if value is None or (isinstance(value, float) and math.isnan(value)):
                row[key] = ""
            else:
                row[key] = value
        return row

    @classmethod
    def columns(cls) -> tuple[str, ...]:
        """The ``trials.csv`` header, in field order."""
        return tuple(f.name for f in fields(cls))
