"""One plan as a scene: ``heftkit view --contacts CONTACTS.csv --estimate EST.json
[--plan PLAN.json] [--gravity=gx,gy,gz]``.

With PLAN.json its support (or, when it probes, its candidate) is shown; without it and with
a gravity vector the view runs the planner itself, and then also shows its particles
coloured by combined score. Wrenches are the statics of the plan: EE1 holding alone, or
with EE2's push.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit.estimation import PayloadEstimate
from heftkit.io._contacts import ContactSet
from heftkit.view.geometry import wxyz_with_z_along
from heftkit.view.scene import SceneState

__all__ = ["plan_scene"]

Array = NDArray[np.float64]


def _vec(obj: dict[str, Any], key: str) -> Array | None:
    value = obj.get(key)
    return None if value is None else np.asarray(value, dtype=float).reshape(3)


def plan_scene(
    contacts: ContactSet,
    estimate: PayloadEstimate,
    plan: dict[str, Any] | None = None,
    gravity_ee1_mps2: Array | None = None,
) -> SceneState:
    """The scene of one plan (EE1 frame).

    Parameters
    ----------
    contacts
        Touches and free space (CONTACTS.csv).
    estimate
        Mass and COM (EST.json).
    plan
        A decoded PLAN.json, or None to plan here (needs ``gravity_ee1_mps2``).
    gravity_ee1_mps2
        Gravity (3,) in EE1, m/s²; None: no gravity arrow, no wrench, no planning.

    Raises
    ------
    HeftkitError
        The planner refuses the input (when it runs here).
    """
    notes: list[str] = []
    particles = scores = None
    if plan is None and gravity_ee1_mps2 is not None:
        plan, particles, scores = _plan_here(contacts, estimate, gravity_ee1_mps2)
    elif plan is None:
        notes.append("no plan: give --plan PLAN.json, or --gravity to plan here")
    else:
        notes.append("particles: not in PLAN.json (plan here with --gravity, without --plan)")
    point = force = None
    caption = "contacts and estimate"
    if plan is not None:
        point, force = _vec(plan, "support_point_m"), _vec(plan, "support_force_n")
        decision = plan.get("decision")
        caption = f"plan: {decision} (confidence {float(plan.get('confidence', 0.0)):.2f})"
        if point is None:
            point, force = _vec(plan, "candidate_point_m"), _vec(plan, "candidate_force_n")
            notes.append(f"support: the candidate, not committed ({decision})")
    s = SceneState(
        state="plan", caption=caption, contacts_m=contacts.contacts_m, normals=contacts.normals,
        free_m=contacts.free_m, com_m=estimate.com_m, com_cov_m2=estimate.com_cov_m2,
        mass_kg=estimate.mass_kg, mass_std_kg=estimate.mass_std_kg,
        gravity_ee1_mps2=gravity_ee1_mps2, support_point_m=point, support_force_n=force,
        particles_m=particles, particle_scores=scores, notes=tuple(notes),
    )  # fmt: skip
    return _with_wrenches(s, estimate)


def _plan_here(
    contacts: ContactSet, estimate: PayloadEstimate, gravity: Array
) -> tuple[dict[str, Any], Array | None, Array | None]:
    from heftkit.planning import SupportPlanner, Workspace
    from heftkit.shape import GPIS

    free = contacts.free_m if contacts.n_free else None
    gp = GPIS().fit(contacts.contacts_m, contacts.normals, free_m=free)
    planner = SupportPlanner()
    margin_m = 0.25  # as `heftkit plan`'s default workspace
    plan = planner.plan(
        estimate, gp, gravity, Workspace.around(contacts.contacts_m, margin_m),
        seeds_m=contacts.contacts_m, seed_normals=contacts.normals,
    )  # fmt: skip
    pool, h = planner.pool_, planner.heuristics_
    if pool is None or h is None:
        return plan.to_json_dict(), None, None
    return plan.to_json_dict(), np.asarray(pool.points_m), np.asarray(h.combined)


def _with_wrenches(s: SceneState, est: PayloadEstimate) -> SceneState:
    """EE1's wrench (m g, c × m g, plus the push's share) and EE2's reaction, by statics."""
    if s.gravity_ee1_mps2 is None:
        return s
    weight = est.mass_kg * s.gravity_ee1_mps2
    f1, tau1 = weight.copy(), np.cross(est.com_m, weight)
    if s.support_point_m is None or s.support_force_n is None:
        return s.with_(f1_n=f1, tau1_nm=tau1)
    push = s.support_force_n
    f1, tau1 = f1 + push, tau1 + np.cross(s.support_point_m, push)
    n = float(np.linalg.norm(push))
    wxyz = wxyz_with_z_along(push) if n > 0 else np.array([1.0, 0.0, 0.0, 0.0])
    R_ee1_ee2 = Rotation.from_quat(wxyz[[1, 2, 3, 0]])  # scipy wants (x, y, z, w)
    f2 = R_ee1_ee2.inv().apply(-push)  # the reaction on EE2, in its frame
    return s.with_(
        f1_n=f1, tau1_nm=tau1, f2_n=f2, tau2_nm=np.zeros(3), ee2_position_m=s.support_point_m,
        ee2_wxyz=wxyz,
    )  # fmt: skip
