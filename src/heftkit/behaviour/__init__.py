"""Behaviour: the loops that turn plans into robot actions (paper Fig. 8).

The behaviour reaches a robot only through protocols (:class:`Toucher`), so the ray-casting
simulator, MuJoCo and a real driver are interchangeable.
"""

from heftkit.behaviour.config import (
    NORMS,
    POLICIES,
    BalanceConfig,
    BehaviourConfig,
    SlipConfig,
)
from heftkit.behaviour.confirm import ConfirmedPlan, TouchRecord, plan_with_confirmation
from heftkit.behaviour.events import EventLog, read_events
from heftkit.behaviour.machine import run_behaviour
from heftkit.behaviour.report import BehaviourReport, to_trial_result
from heftkit.behaviour.result import FAILURE_REASONS, TrialResult
from heftkit.behaviour.robot import (
    GuardedMove,
    PushResult,
    Robot,
    RobotClock,
    RobotLimits,
    SensorStream,
    WrenchStream,
)
from heftkit.behaviour.touch import Touch, Toucher

__all__ = [
    "FAILURE_REASONS",
    "NORMS",
    "POLICIES",
    "BalanceConfig",
    "BehaviourConfig",
    "BehaviourReport",
    "ConfirmedPlan",
    "EventLog",
    "GuardedMove",
    "PushResult",
    "Robot",
    "RobotClock",
    "RobotLimits",
    "SensorStream",
    "SlipConfig",
    "Touch",
    "TouchRecord",
    "Toucher",
    "TrialResult",
    "WrenchStream",
    "plan_with_confirmation",
    "read_events",
    "run_behaviour",
    "to_trial_result",
]
