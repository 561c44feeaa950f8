"""The measured contacts EE2 may support the object at, ranked by statics on the estimate:
the balance a push is predicted to leave (:func:`predicted_balance`), the best push at a
contact inside its friction cone (:mod:`heftkit.behaviour.push_cone`) and the order
:func:`~heftkit.behaviour.supports.support_at` tries them in."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from heftkit.behaviour.push_cone import cone_directions, push_cone_rad
from heftkit.behaviour.shape_probes import MIN_LIFT_COS
from heftkit.behaviour.trial import Trial
from heftkit.planning import SupportPlan, SupportPlanner

__all__ = ["predicted_balance"]

Array = NDArray[np.float64]

#: Two points closer than this are the same contact, m.
_SAME_POINT_M = 1e-6
#: Least upward component of a push direction (cosine to up) for a contact to be pushed.
_MIN_LIFT = MIN_LIFT_COS
#: Forces tried when predicting the balance at a contact.
_SCORE_GRID = 200


def predicted_balance(
    trial: Trial, point_m: Array, direction: Array, forces_n: Array
) -> tuple[Array, Array, Array, Array]:
    """Predicted (EE1 norm, EE2 norm, EE1 norm held alone, EE1 torque in N·m) (q,), (q,),
    (), (q,) of pushes of
    ``forces_n`` (q,) N at ``point_m`` (3,) along ``direction`` (3,) (EE1 frame), in
    ``BalanceConfig.norm``, from statics on the estimate: the EE1 reading is the weight
    ``m g`` and its torque ``c × m g`` plus the push ``s d`` and its torque ``p × s d``
    (the COM's component along gravity drops out of ``c × g``), EE2 reads the push."""
    est = trial.estimate
    assert est is not None
    w = est.mass_kg * trial.gravity_ee1()
    tau_g = np.cross(est.com_m, w)
    s = np.asarray(forces_n, dtype=float)[:, None]
    f1 = np.linalg.norm(w + s * direction, axis=1)
    t1 = np.linalg.norm(tau_g + s * np.cross(point_m, direction), axis=1)
    f2 = s[:, 0]
    lim = trial.limits
    if trial.config.balance.norm == "limits":
        n1 = f1 / lim.ee1_max_force_n + t1 / lim.ee1_max_torque_nm
        n2 = f2 / lim.ee2_max_force_n
        n0 = np.linalg.norm(w) / lim.ee1_max_force_n + np.linalg.norm(tau_g) / lim.ee1_max_torque_nm
    else:
        n1, n2, n0 = f1 + t1, f2, np.linalg.norm(w) + np.linalg.norm(tau_g)
    return n1, n2, np.asarray(n0), t1


def _predicted_score(
    trial: Trial, point: Array, direction: Array, fallback_n: float
) -> tuple[float, float]:
    """(score, force): the smallest larger-hand load a balanced push here is predicted to
    leave (inf when no push below the force cap balances with enough EE1 reduction), and
    the push force that does it; else ``fallback_n``, or the force nearest it whose
    predicted EE1 torque stays under the grip ceiling (NaN when none does: the grip could
    not hold any push there, and the point is not chosen)."""
    bal = trial.config.balance
    s_max = bal.force_fraction_limit * trial.limits.ee2_max_force_n
    grid = np.linspace(bal.min_force_n, s_max, _SCORE_GRID)
    n1, n2, n0, torque = predicted_balance(trial, point, direction, grid)
    ratio = n2 / np.maximum(n1, 1e-12)
    lo, hi = bal.ratio_band
    held = torque <= trial.torque_ceiling_nm
    ok = (ratio >= lo) & (ratio <= hi) & (1.0 - n1 / n0 >= bal.min_ee1_reduction) & held
    if np.any(ok):
        larger = np.where(ok, np.maximum(n1, n2), np.inf)
        i = int(np.argmin(larger))
        return float(larger[i]), float(grid[i])
    if not np.any(held):
        return float("inf"), float("nan")
    _, _, _, t_fb = predicted_balance(trial, point, direction, np.array([fallback_n]))
    if float(t_fb[0]) <= trial.torque_ceiling_nm:
        return float("inf"), float(fallback_n)
    i = int(np.argmin(np.where(held, np.abs(grid - fallback_n), np.inf)))
    return float("inf"), float(grid[i])


def _ranked_supports(
    trial: Trial, planner: SupportPlanner, plan: SupportPlan | None
) -> list[tuple[Array, Array, float]]:
    """Measured contacts EE2 can push on, best first: (point, push direction, force).

    The push at each is the direction inside the friction cone the robot reports
    (:func:`cone_directions`) whose balanced push is predicted to leave the smaller load,
    else the one nearest up. Only contacts whose push lifts (within 60° of up), whose approach EE2
    reaches and where some push is predicted under the grip ceiling. Those whose balanced
    push is predicted feasible (:func:`predicted_balance`) come first, the planner's own
    support first among them, then by predicted load; then the rest, by the planner's
    heuristic score, with half the weight (or the force nearest it under the ceiling)."""
    pts, nrm = trial.contact_arrays()
    if not len(pts):
        return []
    up = -trial.gravity_ee1() / np.linalg.norm(trial.gravity_ee1())
    score = np.zeros(len(pts))
    pool, h = planner.pool_, planner.heuristics_
    if pool is not None and h is not None:
        for i, p in enumerate(pts):
            d = np.linalg.norm(pool.points_m - p, axis=1)
            j = int(np.argmin(d))
            if d[j] < _SAME_POINT_M:
                score[i] = float(h.combined[j])
    reach = np.asarray(trial.robot.reachable(pts), dtype=bool)
    est = trial.estimate
    assert est is not None
    half_weight = 0.5 * est.mass_kg * float(np.linalg.norm(trial.gravity_ee1()))
    cone = push_cone_rad(trial)
    planned = -1
    point = None if plan is None else plan.support_point_m
    if point is not None:
        gap = np.linalg.norm(pts - point, axis=1)
        i = int(np.argmin(gap))
        if gap[i] <= max(planner.config.seed_snap_m, _SAME_POINT_M):
            planned = i
    rows: list[tuple[tuple[int, float, float], Array, Array, float]] = []
    for i in range(len(pts)):
        if not reach[i]:
            continue
        best: tuple[float, float, Array] | None = None
        for d in cone_directions(nrm[i], up, cone):
            approach = pts[i] - trial.config.standoff_m * d
            if float(d @ up) < _MIN_LIFT or not trial.robot.reachable(approach[None])[0]:
                continue  # a push that does not lift only loads EE1; or EE2 cannot come at it
            load, force = _predicted_score(trial, pts[i], d, half_weight)
            if not np.isfinite(force):
                continue  # every push this way is predicted past the grip ceiling
            if best is None or load < best[0]:
                best = (load, force, d)  # the first (nearest up) unless another balances
        if best is None:
            continue
        load, force, d = best
        feasible = np.isfinite(load)
        key = (0 if feasible else 1, 0.0 if i == planned else 1.0,
               load if feasible else -score[i])  # fmt: skip
        rows.append((key, pts[i], d, force))
    rows.sort(key=lambda r: r[0])
    return [(p, d, f) for _, p, d, f in rows]
