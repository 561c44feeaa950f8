"""What the planner returns: the plan (PLAN.json, docs/formats-plan.md).

Besides the support and candidate fields the behaviour reads, a plan names exactly one
``action`` to execute next (grasp, confirm_touch, probe_shape or probe_com; a pending
confirming touch always comes before a grasp), EE2's SE(3) target for a grasp, the wrench
EE1 is predicted to read after it, and the gravity, mass and COM it was planned under.
Every "touch here next" (a confirming touch, a shape probe) has one JSON shape,
:func:`touch_target_json`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from heftkit.planning._confirmation import ConfirmingTouch
from heftkit.planning._decision import Action, NextProbe

__all__ = ["ACTIONS", "FRAME_ID", "SupportPlan", "ee2_orientation_wxyz", "touch_target_json"]

Array = NDArray[np.float64]

#: The actions a plan can name, in the order they take precedence.
ACTIONS: tuple[str, ...] = ("confirm_touch", "grasp", "probe_shape", "probe_com")
#: The frame every vector of PLAN.json is in: the holding hand's F/T sensor frame.
FRAME_ID = "EE1"


def ee2_orientation_wxyz(approach: Array) -> Array:
    """EE2's orientation in EE1 with its z axis along ``approach``, quaternion (w, x, y, z).

    ``approach`` (3,) is the unit direction EE2 travels and pushes (into the object). The x
    axis is the EE1 axis least aligned with ``approach``, made perpendicular to it (a
    frictionless point push is symmetric about z, so any roll would do; this one is fixed
    and documented); y completes a right-handed frame. The quaternion has ``w >= 0``.
    """
    z = np.asarray(approach, dtype=np.float64)
    z = z / np.linalg.norm(z)
    e = np.eye(3)[int(np.argmin(np.abs(z)))]
    x = e - np.dot(e, z) * z
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.column_stack([x, y, z])
    w = 0.5 * np.sqrt(max(1.0 + np.trace(R), 0.0))
    if w > 1e-6:
        q = np.array([w, (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w),
                      (R[1, 0] - R[0, 1]) / (4 * w)])  # fmt: skip
    else:  # a half turn: scipy's robust conversion
        from scipy.spatial.transform import Rotation

        xyzw = Rotation.from_matrix(R).as_quat()
        q = np.array([xyzw[3], xyzw[0], xyzw[1], xyzw[2]])
    q /= np.linalg.norm(q)
    return -q if q[0] < 0 else q


def touch_target_json(
    kind: str, point_m: Array, approach: Array, standoff_m: float, reason: str = ""
) -> dict[str, Any]:
    """The one JSON shape of every "touch here next" (PLAN.json's action, next-touch).

    ``{"type": "touch", "kind", "frame_id", "point_m" [3], "approach" [3] (unit direction
    of travel, into the object), "start_m" [3] (= point − standoff · approach),
    "standoff_m", "search_distance_m" (= 2 · standoff: how far past ``start_m`` to move
    before calling the path free), "reason"}``; all in EE1, m.
    """
    p = np.asarray(point_m, dtype=np.float64)
    a = np.asarray(approach, dtype=np.float64)
    a = a / np.linalg.norm(a)
    return {
        "type": "touch",
        "kind": kind,
        "frame_id": FRAME_ID,
        "point_m": p.tolist(),
        "approach": a.tolist(),
        "start_m": (p - standoff_m * a).tolist(),
        "standoff_m": float(standoff_m),
        "search_distance_m": float(2.0 * standoff_m),
        "reason": reason,
    }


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
    gravity_ee1_mps2: Array | None = None
    """Gravity (3,) in EE1 the plan was made under, m/s² (set by the planner)."""
    mass_kg: float | None = None
    """Posterior mean mass the plan was made under, kg (set by the planner)."""
    com_m: Array | None = None
    """Posterior mean COM (3,) in EE1 the plan was made under, m (set by the planner)."""
    standoff_m: float = 0.05
    """How far outside a target EE2's approach starts, m
    (:attr:`heftkit.planning.ConfirmationConfig.approach_m`)."""

    @property
    def action(self) -> str:
        """The one thing to do next, from :data:`ACTIONS`.

        A pending confirming touch comes first (the library's loop,
        :func:`heftkit.behaviour.plan_with_confirmation`, touches it and plans again), so
        ``confirm_touch`` and ``grasp`` are never both pending; otherwise the decision.
        """
        return "confirm_touch" if self.confirm_touch is not None else self.decision

    def ee1_wrench_json(self, after: bool) -> dict[str, list[float]] | None:
        """EE1's predicted reading ``{"force_n", "torque_nm"}`` before/after the support.

        In LOG.csv's convention (the wrench the payload exerts on EE1's sensor, bias-free),
        at the posterior mean: before, ``(m g, c × m g)``; after, that plus EE2's push
        ``(f₂, x × f₂)``. The wrench EE1 must apply for a feed-forward is its negative.
        None when the planner did not record what it planned under (or, ``after``, when
        the plan does not grasp).
        """
        if self.gravity_ee1_mps2 is None or self.mass_kg is None or self.com_m is None:
            return None
        f = self.mass_kg * self.gravity_ee1_mps2
        tau = np.cross(self.com_m, f)
        if after:
            if self.support_point_m is None or self.support_force_n is None:
                return None
            f = f + self.support_force_n
            tau = tau + np.cross(self.support_point_m, self.support_force_n)
        return {"force_n": f.tolist(), "torque_nm": tau.tolist()}

    def ee2_target_json(self) -> dict[str, Any] | None:
        """EE2's SE(3) target for a grasp, else None (see docs/formats-plan.md)."""
        if self.support_point_m is None or self.support_force_n is None:
            return None
        if self.support_normal is None:
            return None
        approach = -self.support_normal / np.linalg.norm(self.support_normal)
        push = float(np.dot(self.support_force_n, approach))
        return {
            "frame_id": FRAME_ID,
            "position_m": self.support_point_m.tolist(),
            "quat_wxyz": ee2_orientation_wxyz(approach).tolist(),
            "approach": approach.tolist(),
            "approach_start_m": (self.support_point_m - self.standoff_m * approach).tolist(),
            "standoff_m": self.standoff_m,
            "push_force_n": push,
            "push_sign": "positive = EE2 pushes into the object along approach (EE2's +z); "
            "EE2's F/T sensor then reads (0, 0, -push_force_n) in EE2's frame, LOG.csv's "
            "convention (the wrench the object exerts on the sensor)",
        }

    def action_json(self) -> dict[str, Any]:
        """PLAN.json's ``action``: exactly one thing to execute, with its target."""
        action = self.action
        if action == "confirm_touch" and self.confirm_touch is not None:
            c = self.confirm_touch
            out = touch_target_json(
                "confirm", c.point_m, c.direction, self.standoff_m,
                "a better support off the touches: touch it along the planned push, add "
                "what is met to CONTACTS.csv, plan again",
            )  # fmt: skip
        elif action == "grasp":
            out = {"type": "grasp", "ee2_target": self.ee2_target_json()}
        elif action == "probe_shape" and self.next_probe is not None:
            p = self.next_probe
            out = touch_target_json(
                "shape", p.point_m, p.direction, self.standoff_m,
                "the shape is the weaker knowledge: touch here, add it to CONTACTS.csv, "
                "plan again",
            )  # fmt: skip
        elif action == "probe_com" and self.next_probe is not None:
            out = {
                "type": "turn_wrist",
                "kind": "com",
                "frame_id": FRAME_ID,
                "com_m": self.next_probe.point_m.tolist(),
                "least_certain_axis": self.next_probe.direction.tolist(),
                "reason": "the COM is the weaker knowledge: turn the wrist (heftkit "
                "next-pose EST.json ranks the turns), log, estimate, plan again",
            }
        else:
            out = {"type": action}
        return {"name": action, **out}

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
            "action": self.action_json(),
            "frame_id": FRAME_ID,
            "planned_under": {
                "frame_id": FRAME_ID,
                "gravity_ee1_mps2": vec(self.gravity_ee1_mps2),
                "mass_kg": self.mass_kg,
                "com_m": vec(self.com_m),
            },
            # The grasp's targets only when the grasp is what to do now (never beside a
            # pending confirming touch).
            "ee2_target": self.ee2_target_json() if self.action == "grasp" else None,
            "ee1_wrench_before": self.ee1_wrench_json(after=False),
            "ee1_wrench_after": self.ee1_wrench_json(after=True)
            if self.action == "grasp"
            else None,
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
