"""Second-arm support planning (paper Sec. V): where EE2 touches so the hands share the load.

Everything is in the EE1 (holding hand's sensor) frame; see :mod:`heftkit.planning.statics`
for the frames and signs and :mod:`heftkit.planning.planner` for the pipeline.
"""

from heftkit.planning.config import (
    ConfirmationConfig,
    DecisionConfig,
    HeuristicConfig,
    PlannerConfig,
    RefinementConfig,
    UncertaintyConfig,
)
from heftkit.planning.confirmation import (
    ConfirmingTouch,
    curvature_candidates,
    propose_confirming_touch,
)
from heftkit.planning.decision import (
    Decision,
    NextProbe,
    decide,
    next_com_probe,
    next_shape_probe,
    probe_fraction,
)
from heftkit.planning.heuristics import (
    HeuristicValues,
    combine_heuristics,
    mass_heuristic,
    shape_heuristic,
    wrench_equality_heuristic,
)
from heftkit.planning.particles import Workspace, sample_particles
from heftkit.planning.planner import SupportPlanner
from heftkit.planning.refinement import elite_indices, propose_moves
from heftkit.planning.resampling import low_variance_resample
from heftkit.planning.result import ParticleEvaluation, SupportPlan
from heftkit.planning.statics import (
    ee2_rotations,
    gravity_wrench,
    remainder_in_ee2,
    remainder_wrench_ee1,
    support_wrench,
    wrench_in_ee2,
    wrench_norms,
)
from heftkit.planning.support import (
    NormalForceProblem,
    SupportForces,
    best_probed_contact,
    choose_support_forces,
)
from heftkit.planning.surface import evaluate_surface, inward_normals
from heftkit.planning.uncertainty import PayloadHypotheses, payload_hypotheses

__all__ = [
    "ConfirmationConfig",
    "ConfirmingTouch",
    "Decision",
    "DecisionConfig",
    "HeuristicConfig",
    "HeuristicValues",
    "NextProbe",
    "NormalForceProblem",
    "ParticleEvaluation",
    "PayloadHypotheses",
    "PlannerConfig",
    "RefinementConfig",
    "SupportForces",
    "SupportPlan",
    "SupportPlanner",
    "UncertaintyConfig",
    "Workspace",
    "best_probed_contact",
    "choose_support_forces",
    "combine_heuristics",
    "curvature_candidates",
    "decide",
    "ee2_rotations",
    "elite_indices",
    "evaluate_surface",
    "gravity_wrench",
    "inward_normals",
    "low_variance_resample",
    "mass_heuristic",
    "next_com_probe",
    "next_shape_probe",
    "payload_hypotheses",
    "probe_fraction",
    "propose_confirming_touch",
    "propose_moves",
    "remainder_in_ee2",
    "remainder_wrench_ee1",
    "sample_particles",
    "shape_heuristic",
    "support_wrench",
    "wrench_equality_heuristic",
    "wrench_in_ee2",
    "wrench_norms",
]
