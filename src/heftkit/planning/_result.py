"""What the planner returns: the plan (PLAN.json)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from heftkit.planning._confirmation import ConfirmingTouch
from heftkit.planning._decision import Action, NextProbe

__all__ = ["SupportPlan"]

Array = NDArray[np.float64]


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
