"""The two policies the behaviour runs after the lift, on the same robot interface.

* :func:`run_heftkit` — paper Fig. 8, extended: COM probe → initial shape probes → plan; if
  the plan is confident, confirm an off-contact support by touch, then support and balance
  (:func:`~heftkit.behaviour.supports.support_at`); otherwise the α rule (the planner's
  decision) picks a COM probe or a shape probe at the most informative place, and loops.
* :func:`run_symmetric` — the paper's experimental policy (Sec. V-E/VI): after the COM
  probe EE2 moves to contact so that the COM lies midway between the hands, pushes with
  half the weight, once; no particle planning, no balancing.

Both end by returning (success: EE2 supports with the load shared) or raising
:class:`~heftkit.behaviour.trial.TrialStop`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from heftkit.behaviour.probes import com_probe, return_to_lift
from heftkit.behaviour.push_cone import cone_directions, push_cone_rad, push_direction
from heftkit.behaviour.readings import WrenchSummary
from heftkit.behaviour.shape_probes import (
    fit_surface,
    guarded_touch,
    informative_shape_probe,
    initial_shape_probes,
)
from heftkit.behaviour.support_ranking import _ranked_supports, predicted_balance
from heftkit.behaviour.supports import support_at
from heftkit.behaviour.trial import Trial, TrialStop
from heftkit.errors import (
    InsufficientDataError,
    KernelRangeError,
    NumericalError,
    PlausibilityError,
    ReachLimitError,
)
from heftkit.planning import SupportPlan, SupportPlanner, Workspace

__all__ = [
    "cone_directions",
    "predicted_balance",
    "push_cone_rad",
    "push_direction",
    "run_heftkit",
    "run_symmetric",
    "workspace_for",
]

Array = NDArray[np.float64]

#: The symmetric baseline aims at points on the line from the mirror point toward the COM,
#: at these fractions of the COM's distance beyond it (1 = the mirror of EE1's origin).
_SYMMETRIC_FRACTIONS = (1.0, 0.75, 0.5, 0.25)
#: Tilt of the symmetric baseline's slanted approaches from the vertical, deg.
_TILT_DEG = 30.0
#: Points checked for reach along an approach.
_PATH_CHECKS = 8
#: Approach starts at most this share of the guarded-move limit below the target.
_START_SHARE = 0.9


def workspace_for(trial: Trial) -> Workspace:
    """The planner's box: the contacts' box grown by ``workspace_margin_m``, cut to the
    grid points EE2 can reach (``Robot.reachable``).

    Raises
    ------
    TrialStop
        ``out_of_reach`` when EE2 reaches none of it.
    """
    cfg = trial.config
    pts, _ = trial.contact_arrays()
    lo = pts.min(axis=0) - cfg.workspace_margin_m
    hi = pts.max(axis=0) + cfg.workspace_margin_m
    axes = [np.linspace(lo[i], hi[i], cfg.reach_grid) for i in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    ok = np.asarray(trial.robot.reachable(grid), dtype=bool)
    if not np.any(ok):
        raise TrialStop(
            "out_of_reach",
            "the second hand reaches no point near the object: grasp it closer to the second arm",
        )
    step = (hi - lo) / (cfg.reach_grid - 1)
    r_lo = np.maximum(grid[ok].min(axis=0) - 0.5 * step, lo)
    r_hi = np.minimum(grid[ok].max(axis=0) + 0.5 * step, hi)
    return Workspace(r_lo, r_hi)


def _plan(trial: Trial, planner: SupportPlanner, excluded: list[Array]) -> SupportPlan:
    est = trial.estimate
    assert est is not None
    gp = fit_surface(trial)
    pts, nrm = trial.contact_arrays()
    plan = planner.plan(
        est,
        gp,
        trial.gravity_ee1(),
        workspace_for(trial),
        seeds_m=pts,
        seed_normals=nrm,
        excluded_m=np.array(excluded) if excluded else None,
    )
    trial.emit(
        "plan",
        decision=plan.decision,
        confidence=plan.confidence,
        h_shape=plan.h_shape,
        h_wrench=plan.h_wrench,
        h_mass=plan.h_mass,
        com_fraction=plan.com_fraction,
        support_point_m=plan.support_point_m,
        support_force_n=plan.support_force_n,
        predicted_norm_ee1=plan.predicted_wrench_norm_ee1,
        predicted_norm_ee2=plan.predicted_wrench_norm_ee2,
        confirm_touch=None if plan.confirm_touch is None else plan.confirm_touch.point_m,
    )
    return plan


def run_heftkit(trial: Trial) -> WrenchSummary:
    """Fig. 8 with the planner (module docstring); the final verified reading."""
    cfg = trial.config
    trial.enter("com_probe", phase="initial")
    com_probe(trial, cfg.min_wrist_turns)
    return_to_lift(trial)
    trial.enter("shape_probe", phase="initial")
    touches_before = trial.touches  # after a slip the trial probes anew: count this pass
    found = initial_shape_probes(trial)
    made = trial.touches - touches_before
    if found == 0 and made == 0 and trial.touches >= cfg.max_touches:
        raise TrialStop(
            "shape_not_confident",
            f"the touch cap ({cfg.max_touches}, BehaviourConfig.max_touches) was spent before "
            "the object moved in the hand: no touch was left to probe it again",
        )
    if found == 0 and made == 0:
        raise TrialStop(
            "shape_not_confident",
            "every approach of the first shape probes (from below, around the hand, toward "
            "the COM) was refused by the arm or collided: no touch was made; grasp the object "
            "so more of it faces the second arm, within its reach",
        )
    if found == 0:
        raise TrialStop(
            "shape_not_confident",
            f"none of the first {made} touches (from below, around the hand, toward "
            "the COM) met the object: grasp it so more of it faces the second arm",
        )
    planner = SupportPlanner(cfg.planner)
    excluded: list[Array] = []
    while True:
        trial.check_time()
        trial.enter("plan")
        try:
            plan = _plan(trial, planner, excluded)
        except (InsufficientDataError, NumericalError, KernelRangeError, PlausibilityError) as exc:
            # Too few or degenerate contacts for a shape model (or normals the GPIS calls
            # implausible: a frame met on its inner sides points them at the centroid):
            # support at the measured contacts anyway (balance verifies the load sharing
            # by measurement, against the hands' force limits).
            trial.emit("plan_failed", error=str(exc), error_type=type(exc).__name__)
            if not cfg.commit_at_cap:
                raise TrialStop(
                    "shape_not_confident",
                    f"no shape model from {len(trial.contacts)} contacts after "
                    f"{trial.touches} touches ({exc}): raise max_touches or grasp the object "
                    "so more of it faces the second arm",
                ) from None
            return _support_without_model(trial, planner, exc)
        if plan.decision == "grasp":
            target = plan.confirm_touch
            confirm_cap = cfg.planner.confirmation.max_touches
            if (
                target is not None
                and len(excluded) < confirm_cap
                and trial.touches < cfg.max_touches
            ):
                trial.enter("confirm", point_m=target.point_m)
                excluded.append(target.point_m)
                approach = cfg.planner.confirmation.approach_m
                guarded_touch(trial, target.start_m(approach), target.direction, 2.0 * approach)
                continue
            return support_at(trial, _ranked_supports(trial, planner, plan))
        if trial.time_left_s() < cfg.support_reserve_s and cfg.commit_at_cap:
            trial.emit("decision", action="commit_at_time", confidence=plan.confidence)
            return support_at(trial, _ranked_supports(trial, planner, plan))
        if plan.decision == "probe_com" and trial.wrist_turns < cfg.max_wrist_turns:
            trial.enter("com_probe", phase="alpha")
            if com_probe(trial, 1, later=True):
                return_to_lift(trial)
                continue
        if trial.touches < cfg.max_touches:
            trial.enter("shape_probe", phase="alpha")
            try:
                touched = informative_shape_probe(trial, fit_surface(trial))
            except PlausibilityError as exc:
                trial.emit("shape_probe_none", error=str(exc))
                touched = False
            if touched:
                continue
        if not cfg.commit_at_cap:
            reason = "com_not_confident" if plan.decision == "probe_com" else "shape_not_confident"
            raise TrialStop(
                reason,
                f"plan confidence {plan.confidence:.2f} below the threshold after "
                f"{trial.touches} touches and {trial.wrist_turns} wrist turns "
                "(raise the caps or lower PlannerConfig.decision.h_threshold)",
            )
        trial.emit("decision", action="commit_at_cap", confidence=plan.confidence)
        return support_at(trial, _ranked_supports(trial, planner, plan))


def _support_without_model(trial: Trial, planner: SupportPlanner, why: Exception) -> WrenchSummary:
    """Support at the measured contacts when no shape model could be fitted (``why``).

    When the contacts could not share the load and the arm had refused touches for its
    reach, the trial fails ``out_of_reach``, the paper's class: the shape that would have
    given a support lay where EE2 could not touch it (MuJoCo seed-0 stanchion g1: the
    touches toward the base strained the arm at the edge of its reach, two contacts on
    the pole were all it met, and the best of them would have changed EE1 by -2 %).
    """
    try:
        return support_at(trial, _ranked_supports(trial, planner, None))
    except TrialStop as stop:
        if stop.reason != "load_not_shared" or trial.reach_refusals == 0:
            raise
        raise TrialStop(
            "out_of_reach",
            f"{len(trial.contacts)} contacts, too few for a shape model ({why}): "
            f"EE2 refused {trial.reach_refusals} touches for its reach, and at the contacts it "
            f"reached the load was not shared ({stop.detail})",
        ) from None


def _symmetric_approaches(up: Array) -> list[Array]:
    """Approach directions toward a symmetric target: from straight below, then tilted
    ``_TILT_DEG`` toward each of four horizontal directions (an arm whose reach ends
    below the object comes at it slanted)."""
    helper = np.eye(3)[int(np.argmin(np.abs(up)))]
    h1 = np.cross(up, helper)
    h1 /= np.linalg.norm(h1)
    h2 = np.cross(up, h1)
    c, s = np.cos(np.deg2rad(_TILT_DEG)), np.sin(np.deg2rad(_TILT_DEG))
    return [up] + [c * up + s * h for h in (h1, -h1, h2, -h2)]


def run_symmetric(trial: Trial) -> WrenchSummary:
    """The paper's baseline (module docstring); the final reading after its one push."""
    cfg = trial.config
    trial.enter("com_probe", phase="initial")
    com_probe(trial, cfg.min_wrist_turns)
    return_to_lift(trial)
    est = trial.estimate
    assert est is not None
    g = trial.gravity_ee1()
    up = -g / np.linalg.norm(g)
    trial.enter("approach")
    back = min(cfg.probe_start_m, _START_SHARE * trial.limits.max_guarded_distance_m)
    for frac in _SYMMETRIC_FRACTIONS:
        target = est.com_m * (1.0 + frac)
        move = None
        for u in _symmetric_approaches(up):
            start = target - back * u
            path = start + np.linspace(0.0, back, _PATH_CHECKS)[:, None] * u
            if not np.all(trial.robot.reachable(path)):
                continue  # choose an approach EE2 can make, not only the one from below
            move = guarded_touch(trial, start, u, trial.limits.max_guarded_distance_m)
            break
        if move is None or not move.contact:
            continue
        trial.enter("support", point_m=move.end_m)
        force = cfg.symmetric_force_fraction * est.mass_kg * float(np.linalg.norm(g))
        try:
            res = trial.push(
                move.end_m,
                up,
                min(force, cfg.balance.force_fraction_limit * trial.limits.ee2_max_force_n),
            )
        except ReachLimitError as exc:
            raise TrialStop(
                "out_of_reach", f"the symmetric support point is out of reach: {exc}"
            ) from None
        if not res.in_contact:
            raise TrialStop("load_not_shared", "EE2 lost the surface at the symmetric point")
        trial.enter("verify")
        final = trial.read(cfg.push_dwell_s)
        assert trial.initial is not None
        bal = cfg.balance
        n1, n2 = final.norms(trial.limits, bal.norm)
        n0 = trial.initial.norms(trial.limits, bal.norm)[0]
        lo, hi = bal.ratio_band
        trial.emit("verify", ratio=n2 / n1, norm_ee1=n1, norm_ee2=n2)
        if lo <= n2 / n1 <= hi and 1 - n1 / n0 >= bal.min_ee1_reduction:
            return final
        raise TrialStop(
            "load_not_shared",
            f"one symmetric contact left EE2/EE1 = {n2 / n1:.2f} and EE1 reduced "
            f"{100 * (1 - n1 / n0):.0f} % (no balancing in this policy)",
        )
    raise TrialStop(
        "out_of_reach",
        "no reachable contact below the symmetric point: grasp nearer the second arm",
    )
