"""Support and balance at ranked support candidates in turn (the end of the heftkit
policy, :func:`~heftkit.behaviour.policy.run_heftkit`).

Each candidate is a measured contact with a push direction and a first force; the robot
may refuse one (out of reach, no clear route, a collision, a force limit). A candidate
near one the arm refused as out of reach along about the same push asks the arm for the
same approach again, so it is passed over without counting towards
``BalanceConfig.max_points``: the touches that refine a contact from below leave
neighbours 1-2 cm apart, and chair g0 and hand_truck g0 of the MuJoCo seed-0 sweep spent
all three tries on one such cluster the arm could not route to, while other contacts
were left untried. A point whose approach or push collided passes over its neighbours the
same way: MuJoCo seed-1 hand_truck g3 spent two of its three tries on two underside
contacts 2 cm apart whose pushes both ran EE2's rod into the cross bar.

A point where EE2 pushed and the measured load refuted it (no surface along the push, or
balanced there EE1 would not drop enough, or the band out of reach below the force cap)
passes over its neighbours pushed the same way too: the next point tried differs from it
(MuJoCo seed-0 chair g4 spent its last try 2 cm from a point whose measured model needed
more than the cap). When the verifying reading has drifted out of the band, the balance
goes on at the same point from its pushes and that reading
(``BalanceConfig.verify_rebalances`` times) before the next point: held-out seed 1
stanchion g0 read 1.22 after its push and 1.29 on verification, then failed at a point
where EE2 found no surface. The verifying reading must also keep EE1 reduced by
``BalanceConfig.min_ee1_reduction``, as the balance's own reading had to: MuJoCo seed-0
stanchion g0 balanced at 41.3 % and verified at 35.6 % (EE2/EE1 1.00, in the band), and was
scored a success below the floor.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from heftkit.behaviour.balance import BalanceOutcome, balance_at, with_reading
from heftkit.behaviour.config import BalanceConfig
from heftkit.behaviour.readings import WrenchSummary
from heftkit.behaviour.trial import Trial, TrialStop
from heftkit.errors import CollisionError, ForceLimitError, ReachLimitError

__all__ = ["support_at"]

Array = NDArray[np.float64]


def _near_refused(
    point: Array, direction: Array, refused: list[tuple[Array, Array]], bal: BalanceConfig
) -> bool:
    """Whether ``point`` (3,) pushed along ``direction`` (3,) (EE1 frame) lies within
    ``bal.refused_near_m`` of a refused (point, direction) with a push as alike as
    ``bal.refused_same_cos``."""
    return any(
        float(np.linalg.norm(point - p)) <= bal.refused_near_m
        and float(direction @ d) >= bal.refused_same_cos
        for p, d in refused
    )


def support_at(trial: Trial, candidates: list[tuple[Array, Array, float]]) -> WrenchSummary:
    """Support and balance at ``candidates`` (point (3,) m, push direction (3,), force N;
    EE1 frame; best first) in turn, up to ``BalanceConfig.max_points`` tried; the verified
    final reading.

    Raises
    ------
    TrialStop
        ``out_of_reach`` (no candidates, or every one refused by the arm),
        ``no_support_within_force_limits`` or ``load_not_shared`` (the last tried).
    """
    cfg = trial.config
    bal = cfg.balance
    if not candidates:
        raise TrialStop(
            "out_of_reach",
            "no measured contact EE2 can reach and push on: grasp the object so that its "
            "underside faces the second arm",
        )
    trial.emit(
        "support_candidates",
        points_m=[p for p, _, _ in candidates],
        directions=[d for _, d, _ in candidates],
        forces_n=[f for _, _, f in candidates],
    )
    assert trial.initial is not None
    initial_norm = trial.initial.norms(trial.limits, bal.norm)[0]
    last: BalanceOutcome | None = None
    refused: list[tuple[Array, Array]] = []
    refuted: list[tuple[Array, Array]] = []
    refusals: list[Exception] = []
    tried = 0
    for k, (point, direction, force) in enumerate(candidates):
        if tried >= bal.max_points:
            break
        if _near_refused(point, direction, refused, bal):
            trial.emit("support_skipped", point_m=point, candidate=k, why="near a refused point")
            continue
        if _near_refused(point, direction, refuted, bal):
            trial.emit(
                "support_skipped",
                point_m=point,
                candidate=k,
                why="near a point the measured load refuted",
            )
            continue
        tried += 1
        trial.enter("support", point_m=point, direction=direction, force_n=force, candidate=k)
        if trial.in_contact:
            # the balance's reading is EE2 off the object: the last shape touch left it
            # pressing there (MuJoCo chair g1, seed 1: that reading, EE2's contact chattering
            # 1-23 N, was a false slip)
            trial.retract()
        before = trial.read(cfg.push_dwell_s)
        ceiling = max(trial.torque_ceiling_nm, float(np.linalg.norm(before.tau1_nm)))
        history: BalanceOutcome | None = None
        try:
            for _ in range(1 + bal.verify_rebalances):
                last = balance_at(
                    trial,
                    point,
                    direction,
                    force,
                    before,
                    initial_norm,
                    bal,
                    cfg.push_dwell_s,
                    max_ee1_torque_nm=ceiling,
                    history=history,
                )
                if not last.shared:
                    break
                final, last = _verify(trial, last, initial_norm)
                if final is not None:
                    return final
                history = with_reading(last, last.summary) if last.summary else None
                if history is None:
                    break
                trial.enter("support", point_m=point, rebalance=True, candidate=k)
        except (ForceLimitError, ReachLimitError, CollisionError) as exc:
            trial.emit("support_refused", error=str(exc), error_type=type(exc).__name__)
            refusals.append(exc)
            if isinstance(exc, (ReachLimitError, CollisionError)):
                refused.append((point, direction))
            trial.retract()
            continue
        assert last is not None
        refuted.append((point, direction))
        trial.emit("support_failed", reason=last.reason, detail=last.detail)
        trial.retract()
    if last is None:
        raise _all_refused(refusals)
    if last.reason == "force_limit":
        raise TrialStop("no_support_within_force_limits", last.detail)
    raise TrialStop(
        "load_not_shared",
        f"{tried} support points tried; last: {last.detail}",
    )


def _all_refused(refusals: list[Exception]) -> TrialStop:
    """The stop when the arm refused every support point it tried (``refusals``, in
    order): ``collision`` when each was a robot-object collision, else ``out_of_reach``
    (the paper's classes); the detail counts each cause and quotes the last refusal (a
    collision's names the links and the moment)."""
    causes = (
        (ReachLimitError, "for its reach"),
        (CollisionError, "for a robot-object collision"),
        (ForceLimitError, "for its force limits"),
    )
    if not refusals:  # max_points >= 1, so a tried point refused or measured: not reached
        return TrialStop("out_of_reach", "no support point was tried")
    counts = [
        f"{n} {what}" for kind, what in causes if (n := sum(isinstance(e, kind) for e in refusals))
    ]
    every_collision = all(isinstance(e, CollisionError) for e in refusals)
    return TrialStop(
        "collision" if every_collision else "out_of_reach",
        f"the arm refused each of the {len(refusals)} support points it tried "
        f"({', '.join(counts)}); last: {refusals[-1]}",
    )


def _verify(
    trial: Trial, outcome: BalanceOutcome, initial_norm: float
) -> tuple[WrenchSummary | None, BalanceOutcome]:
    """Read again with the push on: (the reading, ``outcome``) when EE2/EE1 is still in
    the band and EE1 still reduced by ``min_ee1_reduction`` from ``initial_norm`` (EE1's
    norm holding alone), else (None, ``outcome`` failed ``not_converged`` with that
    reading)."""
    bal = trial.config.balance
    trial.enter("verify")
    final = trial.read(trial.config.push_dwell_s)
    n1, n2 = final.norms(trial.limits, bal.norm)
    lo, hi = bal.ratio_band
    reduction = 1.0 - n1 / initial_norm
    trial.emit("verify", ratio=n2 / n1, norm_ee1=n1, norm_ee2=n2, ee1_reduction=reduction)
    if lo <= n2 / n1 <= hi and reduction >= bal.min_ee1_reduction:
        return final, outcome
    if lo <= n2 / n1 <= hi:
        detail = (
            f"EE1's load rose back to {100 * reduction:.1f} % below its hold on verification "
            f"(< {100 * bal.min_ee1_reduction:.0f} %; EE2/EE1 {n2 / n1:.2f})"
        )
    else:
        detail = f"the load moved back to EE2/EE1 = {n2 / n1:.2f} on verification"
    failed = replace(outcome, shared=False, summary=final, reason="not_converged", detail=detail)
    return None, failed
