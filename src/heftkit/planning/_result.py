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

    support_point_m: Array | None
    """Where EE2 pushes (3,) in EE1, m: a probed contact (measured surface). Only when
    ``decision == "grasp"``; otherwise None and the candidate fields say what was found."""
    support_normal: Array | None
    """Measured **outward** unit surface normal (3,) there; None unless grasping."""
    support_force_n: Array | None
    """Force (3,) EE2 applies to the object, in EE1, N; None unless grasping."""
    candidate_point_m: Array
    """The best candidate support found (3,) in EE1, m: the support itself when grasping,
    otherwise a candidate (e.g. on the GPIS mean surface) EE2 must **not** push at yet."""
    candidate_normal: Array
    """Outward unit normal (3,) at the candidate (measured at a contact, else the GPIS's)."""
    candidate_force_n: Array
    """The force (3,) EE2 would apply at the candidate, in EE1, N."""
    decision_reason: str
    """Why the plan decided as it did, in words a user can act on."""
    initial_wrench_norm_ee1: float
    """EE1's wrench norm holding alone, ``‖m g‖ + ‖c × m g‖ / L`` at the posterior mean, N
    (``L``: :attr:`heftkit.planning.ForceConfig.norm_length_m`)."""
    predicted_wrench_norm_ee1: float
    """Expected EE1 wrench norm with the candidate's support (over the posterior), N."""
    predicted_wrench_norm_ee2: float
    """EE2's wrench norm ``‖f₂‖`` at the candidate (frictionless contact), N."""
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
    wrench_norm: str = "limits"
    """Wrench norm used (:attr:`heftkit.planning.ForceConfig.wrench_norm`)."""
    norm_length_m: float = 1.0
    """Its ``L``, m."""
    confirm_touch: ConfirmingTouch | None = None
    """A touch that would confirm a better support off the probed contacts (planned with
    seed normals only), else None."""

    def to_json_dict(self) -> dict[str, Any]:
        """The PLAN.json object: contract fields first, then diagnostics."""

        def vec(v: Array | None) -> list[float] | None:
            return None if v is None else v.tolist()

        return {
            "support_point_m": vec(self.support_point_m),
            "support_normal": vec(self.support_normal),
            "support_force_n": vec(self.support_force_n),
            "candidate_point_m": self.candidate_point_m.tolist(),
            "candidate_normal": self.candidate_normal.tolist(),
            "candidate_force_n": self.candidate_force_n.tolist(),
            "initial_wrench_norm_ee1": self.initial_wrench_norm_ee1,
            "predicted_wrench_norm_ee1": self.predicted_wrench_norm_ee1,
            "predicted_wrench_norm_ee2": self.predicted_wrench_norm_ee2,
            "confidence": self.confidence,
            "decision": self.decision,
            "decision_reason": self.decision_reason,
            "next_probe": None if self.next_probe is None else self.next_probe.to_json_dict(),
            "frame": "EE1",
            "heuristics": {"shape": self.h_shape, "wrench": self.h_wrench, "mass": self.h_mass},
            "com_fraction": self.com_fraction,
            "gpis_mean": self.gpis_mean,
            "gpis_std": self.gpis_std,
            "n_evaluated": self.n_evaluated,
            "domain_fraction": self.domain_fraction,
            "force_model": self.force_model,
            "wrench_norm": self.wrench_norm,
            "norm_length_m": self.norm_length_m,
            "confirm_touch": None
            if self.confirm_touch is None
            else self.confirm_touch.to_json_dict(),
        }
