"""The two policies the behaviour runs after the lift, on the same robot interface.

* :func:`run_heftkit` — paper Fig. 8, extended: COM probe → initial shape probes → plan; if
  the plan is confident, confirm an off-contact support by touch, then support and balance
  (:func:`~heftkit.behaviour.balance.balance_at`); otherwise the α rule (the planner's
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

from heftkit.behaviour.balance import BalanceOutcome, balance_at
from heftkit.behaviour.probes import (
    com_probe,
    fit_surface,
    guarded_touch,
    informative_shape_probe,
    initial_shape_probes,
    return_to_lift,
)
from heftkit.behaviour.readings import WrenchSummary
from heftkit.behaviour.trial import Trial, TrialStop
from heftkit.errors import ForceLimitError, ReachLimitError
from heftkit.planning import SupportPlan, SupportPlanner, Workspace

__all__ = ["run_heftkit", "run_symmetric", "workspace_for"]

Array = NDArray[np.float64]

#: Two points closer than this are the same contact, m.
_SAME_POINT_M = 1e-6
#: The symmetric baseline aims at points on the line from the mirror point toward the COM,
#: at these fractions of the COM's distance beyond it (1 = the mirror of EE1's origin).
_SYMMETRIC_FRACTIONS = (1.0, 0.75, 0.5, 0.25)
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


def _ranked_supports(
    trial: Trial, planner: SupportPlanner, plan: SupportPlan
) -> list[tuple[Array, Array, float]]:
    """Measured contacts EE2 can push on, best first: (point, push direction, force)."""
    pts, nrm = trial.contact_arrays()
    est = trial.estimate
    assert est is not None
    weight = est.mass_kg * float(np.linalg.norm(trial.gravity_ee1()))
    up = -trial.gravity_ee1() / np.linalg.norm(trial.gravity_ee1())
    score = np.zeros(len(pts))
    pool, h = planner.pool_, planner.heuristics_
    if pool is not None and h is not None:
        for i, p in enumerate(pts):
            d = np.linalg.norm(pool.points_m - p, axis=1)
            j = int(np.argmin(d))
            if d[j] < _SAME_POINT_M:
                score[i] = float(h.combined[j])
    lifts = (-nrm) @ up > 0
    order = sorted(range(len(pts)), key=lambda i: (not lifts[i], -score[i]))
    reach = np.asarray(trial.robot.reachable(pts), dtype=bool) if len(pts) else np.zeros(0, bool)
    out: list[tuple[Array, Array, float]] = []
    point, force = plan.support_point_m, plan.support_force_n
    if point is not None and force is not None and len(pts):
        # The planner's support (a grasp decision), when it is a measured contact.
        gap = np.linalg.norm(pts - point, axis=1)
        i = int(np.argmin(gap))
        if gap[i] <= max(planner.config.seed_snap_m, _SAME_POINT_M) and reach[i]:
            out.append((pts[i], -nrm[i], float(np.linalg.norm(force))))
            order.remove(i)
    for i in order:
        if reach[i]:
            out.append((pts[i], -nrm[i], 0.5 * weight))
    return out


def _support(trial: Trial, candidates: list[tuple[Array, Array, float]]) -> WrenchSummary:
    """Support and balance at the candidates in turn; the verified final reading."""
    cfg = trial.config
    bal = cfg.balance
    if not candidates:
        raise TrialStop(
            "out_of_reach",
            "no measured contact EE2 can reach and push on: grasp the object so that its "
            "underside faces the second arm",
        )
    assert trial.initial is not None
    initial_norm = trial.initial.norms(trial.limits, bal.norm)[0]
    last: BalanceOutcome | None = None
    for k, (point, direction, force) in enumerate(candidates[: bal.max_points]):
        trial.enter("support", point_m=point, direction=direction, force_n=force, candidate=k)
        before = trial.read(cfg.push_dwell_s)
        try:
            last = balance_at(
                trial, point, direction, force, before, initial_norm, bal, cfg.push_dwell_s
            )
        except (ForceLimitError, ReachLimitError) as exc:
            trial.emit("support_refused", error=str(exc), error_type=type(exc).__name__)
            trial.retract()
            continue
        if last.shared:
            trial.enter("verify")
            final = trial.read(cfg.push_dwell_s)
            n1, n2 = final.norms(trial.limits, bal.norm)
            lo, hi = bal.ratio_band
            trial.emit("verify", ratio=n2 / n1, norm_ee1=n1, norm_ee2=n2)
            if lo <= n2 / n1 <= hi:
                return final
            last = BalanceOutcome(
                False,
                final,
                last.force_n,
                last.pushes,
                "not_converged",
                f"the load moved back to EE2/EE1 = {n2 / n1:.2f} on verification",
            )
        trial.emit("support_failed", reason=last.reason, detail=last.detail)
        trial.retract()
    if last is None:
        raise TrialStop(
            "out_of_reach", "every support point was refused by the arm (reach or force limits)"
        )
    if last.reason == "force_limit":
        raise TrialStop("no_support_within_force_limits", last.detail)
    raise TrialStop(
        "load_not_shared",
        f"{min(len(candidates), bal.max_points)} support points tried; last: {last.detail}",
    )


def run_heftkit(trial: Trial) -> WrenchSummary:
    """Fig. 8 with the planner (module docstring); the final verified reading."""
    cfg = trial.config
    trial.enter("com_probe", phase="initial")
    com_probe(trial, cfg.min_wrist_turns)
    return_to_lift(trial)
    trial.enter("shape_probe", phase="initial")
    found = initial_shape_probes(trial)
    if found < cfg.initial_probes:
        raise TrialStop(
            "shape_not_confident",
            f"only {found} of {cfg.initial_probes} first touches toward the COM met the "
            f"object ({trial.touches} touches): grasp it so more of it faces the second arm",
        )
    planner = SupportPlanner(cfg.planner)
    excluded: list[Array] = []
    while True:
        trial.check_time()
        trial.enter("plan")
        plan = _plan(trial, planner, excluded)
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
            return _support(trial, _ranked_supports(trial, planner, plan))
        if plan.decision == "probe_com" and trial.wrist_turns < cfg.max_wrist_turns:
            trial.enter("com_probe", phase="alpha")
            if com_probe(trial, 1):
                return_to_lift(trial)
                continue
        if trial.touches < cfg.max_touches:
            trial.enter("shape_probe", phase="alpha")
            if informative_shape_probe(trial, fit_surface(trial)):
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
        return _support(trial, _ranked_supports(trial, planner, plan))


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
        start = target - back * up
        if not trial.robot.reachable(start[None])[0]:
            continue
        move = guarded_touch(trial, start, up, trial.limits.max_guarded_distance_m)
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
