"""Plan, touch to confirm, re-plan: the support loop before EE2 commits (paper Fig. 8).

:meth:`SupportPlanner.plan <heftkit.planning.SupportPlanner.plan>` names a
:class:`~heftkit.planning.ConfirmingTouch` when a support off the probed contacts
is predicted to beat them. This loop makes that touch along the planned push (a guarded move
from ``approach_m`` outside the target, searching ``2 · approach_m``), adds what it learnt
to the surface model — the contact and its normal, and the free path before it (or the
whole free path on a miss) — and plans again, at most ``max_touches`` times. The final plan
chooses among the probed and the confirmed contacts, so EE2 only commits to measured surface.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit._validation import as_array
from heftkit.behaviour.touch import Touch, Toucher
from heftkit.errors import CollisionError, KernelRangeError
from heftkit.estimation import PayloadEstimate
from heftkit.planning import ConfirmingTouch, SupportPlan, SupportPlanner, Workspace
from heftkit.surface import UpdatableSurface

__all__ = ["ConfirmedPlan", "TouchRecord", "plan_with_confirmation"]

Array = NDArray[np.float64]

#: Free-space points recorded along each touch's path (excluding the contact itself).
_FREE_POINTS_PER_TOUCH = 4
#: Free points stop this far short of a contact (the contact's own neighbourhood is the
#: contact's evidence, not free space), m.
_FREE_STANDOFF_M = 0.01


@dataclass(frozen=True)
class TouchRecord:
    """One confirming touch: what was asked and what was met."""

    target: ConfirmingTouch
    """The planner's candidate."""
    touch: Touch | None
    """The contact met, or None (free path)."""
    in_model: bool
    """Whether the contact entered the surface model (False: outside its domain)."""
    collided: bool = False
    """True when the guarded move raised :class:`~heftkit.errors.CollisionError` (e.g. its
    start lay inside the object): nothing was learnt, neither contact nor free space."""


@dataclass(frozen=True)
class ConfirmedPlan:
    """The final plan and the touches that led to it."""

    plan: SupportPlan
    """The last plan (its support is a probed or confirmed contact or a particle)."""
    touches: tuple[TouchRecord, ...]
    """Confirming touches in order."""
    contacts_m: Array
    """Probed plus confirmed contacts (k, 3), m."""
    normals: Array
    """Their outward unit normals (k, 3)."""

    @property
    def n_confirmed(self) -> int:
        """Touches that met the surface."""
        return sum(r.touch is not None for r in self.touches)


def _free_path(start: Array, direction: Array, length_m: float) -> Array:
    if length_m <= 0:
        return np.zeros((0, 3))
    s = np.linspace(0.0, length_m, _FREE_POINTS_PER_TOUCH)
    out: Array = start + s[:, None] * direction
    return out


def plan_with_confirmation(
    planner: SupportPlanner,
    estimate: PayloadEstimate,
    surface: UpdatableSurface,
    gravity_mps2: ArrayLike,
    workspace: Workspace,
    contacts_m: ArrayLike,
    normals: ArrayLike,
    toucher: Toucher,
) -> ConfirmedPlan:
    """Plan EE2's support, confirming better off-contact supports by touch first.

    Parameters
    ----------
    planner
        The support planner (its ``config.confirmation`` sets the loop).
    estimate
        COM/weight posterior in EE1.
    surface
        Fitted surface model in EE1 that takes new contacts and free points (updated in
        place).
    gravity_mps2 : array_like, shape (3,)
        Gravity in EE1, m/s².
    workspace
        EE2's reachable box in EE1.
    contacts_m : array_like, shape (k, 3)
        Probed contacts, m.
    normals : array_like, shape (k, 3)
        Their measured outward unit normals.
    toucher
        The guarded move (a robot driver or :class:`heftkit.sim.touch.MeshToucher`).
    """
    cfg = planner.config.confirmation
    pts = as_array(contacts_m, (None, 3), "contacts_m")
    nrm = as_array(normals, (len(pts), 3), "normals")
    plan = planner.plan(estimate, surface, gravity_mps2, workspace, seeds_m=pts, seed_normals=nrm)
    records: list[TouchRecord] = []
    excluded: list[Array] = []
    while plan.confirm_touch is not None and len(records) < cfg.max_touches:
        target = plan.confirm_touch
        start = target.start_m(cfg.approach_m)
        reach = 2.0 * cfg.approach_m
        excluded.append(target.point_m)
        try:
            met = toucher.touch(start, target.direction, reach)
        except CollisionError:
            # A start inside the solid (or an inside-out contact) says nothing about free
            # space: record the attempt, learn nothing, plan again without this target.
            records.append(TouchRecord(target, None, False, collided=True))
            plan = planner.plan(
                estimate,
                surface,
                gravity_mps2,
                workspace,
                seeds_m=pts,
                seed_normals=nrm,
                excluded_m=np.array(excluded),
            )
            continue
        if met is None:
            free = _free_path(start, target.direction, reach)
        else:
            travelled = float(target.direction @ (met.point_m - start))
            free = _free_path(start, target.direction, travelled - _FREE_STANDOFF_M)
        in_model = False
        if met is not None:
            pts = np.vstack([pts, met.point_m])
            nrm = np.vstack([nrm, met.normal])
            try:
                surface.add_contacts(met.point_m[None], met.normal[None])
                in_model = True
            except KernelRangeError:
                in_model = False
        if len(free):
            surface.add_free(free)
        records.append(TouchRecord(target, met, in_model))
        plan = planner.plan(
            estimate,
            surface,
            gravity_mps2,
            workspace,
            seeds_m=pts,
            seed_normals=nrm,
            excluded_m=np.array(excluded),
        )
    return ConfirmedPlan(plan, tuple(records), pts, nrm)
