"""Second-arm support planning (paper Sec. V): where EE2 touches so the hands share the load.

Everything is in the EE1 (holding hand's sensor) frame. :class:`SupportPlanner` runs the
pipeline (particles, statics, heuristics, resampling, the Fig. 8 decision) and returns a
:class:`SupportPlan` (the PLAN.json contract, ``docs/formats-plan.md``); its configuration is
:class:`PlannerConfig` and the sub-configurations a user sets. Everything else lives in
private modules (``heftkit.planning._name``): each public name has this one import path.
"""

from heftkit.planning._config import (
    ConfirmationConfig,
    DecisionConfig,
    ForceConfig,
    HandLimits,
    HeuristicConfig,
    PlannerConfig,
    RefinementConfig,
    UncertaintyConfig,
)
from heftkit.planning._confirmation import ConfirmingTouch
from heftkit.planning._decision import NextProbe
from heftkit.planning._particles import Workspace
from heftkit.planning._planner import SupportPlanner
from heftkit.planning._result import SupportPlan

__all__ = [
    "ConfirmationConfig",
    "ConfirmingTouch",
    "DecisionConfig",
    "ForceConfig",
    "HandLimits",
    "HeuristicConfig",
    "NextProbe",
    "PlannerConfig",
    "RefinementConfig",
    "SupportPlan",
    "SupportPlanner",
    "UncertaintyConfig",
    "Workspace",
]
