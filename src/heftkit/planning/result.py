"""What the planner returns: evaluated particle sets and the plan (PLAN.json)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from heftkit.planning.decision import Action, NextProbe
from heftkit.planning.support import SupportForces
from heftkit.surface import SurfaceSample

if TYPE_CHECKING:
    from heftkit.planning.confirmation import ConfirmingTouch

__all__ = ["ParticleEvaluation", "SupportPlan"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ParticleEvaluation:
    """Everything known about a set of p evaluated particles (EE1 frame)."""

    points_m: Array
    """Particles (p, 3), m."""
    surface: SurfaceSample
    """GPIS mean (p,), variance (p,) and gradient (p, 3)."""
    inward_normals: Array
    """Unit inward normals (p, 3)."""
    valid: NDArray[np.bool_]
    """Mask (p,): the gradient gives a usable normal."""
    forces: SupportForces
    """Chosen support forces and expected wrench norms."""

    def __len__(self) -> int:
        return len(self.points_m)

    @staticmethod
    def concat(parts: list[ParticleEvaluation]) -> ParticleEvaluation:
        """Stack evaluations of disjoint particle sets."""

        def cat(get: Any) -> Array:
            return np.concatenate([get(p) for p in parts])

        return ParticleEvaluation(
            points_m=cat(lambda p: p.points_m),
            surface=SurfaceSample(
                mean=cat(lambda p: p.surface.mean),
                var=cat(lambda p: p.surface.var),
                grad=cat(lambda p: p.surface.grad),
            ),
            inward_normals=cat(lambda p: p.inward_normals),
            valid=np.concatenate([p.valid for p in parts]),
            forces=SupportForces(
                magnitudes_n=cat(lambda p: p.forces.magnitudes_n),
                forces_n=cat(lambda p: p.forces.forces_n),
                norm_ee1=cat(lambda p: p.forces.norm_ee1),
                norm_ee2=cat(lambda p: p.forces.norm_ee2),
            ),
        )


@dataclass(frozen=True)
class SupportPlan:
    """The planner's answer; :meth:`to_json_dict` is the PLAN.json contract."""

    support_point_m: Array
    """Chosen EE2 contact point (3,) in EE1, m."""
    support_normal: Array
    """Estimated **outward** unit surface normal (3,) there."""
    support_force_n: Array
    """Force (3,) EE2 applies to the object, in EE1, N."""
    initial_wrench_norm_ee1: float
    """EE1's wrench norm holding alone, ``‖m g‖ + ‖c × m g‖`` at the posterior mean."""
    predicted_wrench_norm_ee1: float
    """Expected EE1 wrench norm with the support (over the COM/weight posterior)."""
    predicted_wrench_norm_ee2: float
    """EE2's wrench norm ``‖f₂‖`` (frictionless contact, origin at the support point)."""
    confidence: float
    """Best combined heuristic, [0, 1]."""
    decision: Action
    """``"grasp"``, ``"probe_com"`` or ``"probe_shape"`` (Fig. 8)."""
    next_probe: NextProbe | None
    """Where to probe next when not grasping, else None."""
    h_shape: float
    """Shape heuristic of the chosen particle."""
    h_wrench: float
    """Wrench-equality heuristic of the chosen particle."""
    h_mass: float
    """COM/weight heuristic (the same for every particle)."""
    com_fraction: float
    """Fraction of the elite set with ``α < 0``."""
    gpis_mean: float
    """GPIS mean at the chosen point."""
    gpis_std: float
    """GPIS standard deviation at the chosen point."""
    n_evaluated: int
    """Particles evaluated on the surface model."""
    domain_fraction: float
    """Fraction of the workspace box inside the surface model's valid domain."""
    force_model: str
    """Force model used."""
    confirm_touch: ConfirmingTouch | None = None
    """A touch that would confirm a better support off the probed contacts (planned with
    seed normals only), else None."""

    def to_json_dict(self) -> dict[str, Any]:
        """The PLAN.json object: contract fields first, then diagnostics."""
        return {
            "support_point_m": self.support_point_m.tolist(),
            "support_normal": self.support_normal.tolist(),
            "support_force_n": self.support_force_n.tolist(),
            "initial_wrench_norm_ee1": self.initial_wrench_norm_ee1,
            "predicted_wrench_norm_ee1": self.predicted_wrench_norm_ee1,
            "predicted_wrench_norm_ee2": self.predicted_wrench_norm_ee2,
            "confidence": self.confidence,
            "decision": self.decision,
            "next_probe": None if self.next_probe is None else self.next_probe.to_json_dict(),
            "frame": "EE1",
            "heuristics": {"shape": self.h_shape, "wrench": self.h_wrench, "mass": self.h_mass},
            "com_fraction": self.com_fraction,
            "gpis_mean": self.gpis_mean,
            "gpis_std": self.gpis_std,
            "n_evaluated": self.n_evaluated,
            "domain_fraction": self.domain_fraction,
            "force_model": self.force_model,
            "confirm_touch": None
            if self.confirm_touch is None
            else self.confirm_touch.to_json_dict(),
        }
