"""The dual-arm behaviour of paper Fig. 8 as an explicit state machine: :func:`run_behaviour`.

States (each entry is a ``state`` event in the log, with the state left):

``lift``
    Read the EE1 stream with the object held still; its wrench norm is Table I's reference;
    a first payload estimate. A hold already past the hand's limits stops (``grip_limit``).
``com_probe``
    Wrist turns chosen by expected information gain, a dwell and a new estimate after each
    (:func:`~heftkit.behaviour.probes.com_probe`).
``shape_probe``
    Guarded moves of EE2: first toward the COM from outside, then at the GPIS's most
    informative reachable place.
``plan``
    :class:`~heftkit.planning.SupportPlanner` on the GPIS of the contacts and free space,
    gravity in EE1 and a workspace cut to EE2's reach; its decision (the α rule) leads to
    ``confirm``/``support`` (grasp), ``com_probe`` or ``shape_probe``.
``confirm``
    A touch at a better support the planner names off the measured contacts; then ``plan``.
``support`` → ``verify``
    Push at a measured contact, balance the load from both wrist sensors
    (:mod:`~heftkit.behaviour.balance`), verify on a fresh reading.
``slip``
    The slip watch fired (:mod:`~heftkit.behaviour.slip`): forget the object's estimate and
    contacts and start again from ``lift``'s reading and ``com_probe``, or stop (``slip``).
``done`` / ``failed``
    The end, with an ``outcome`` event.

The ``symmetric`` policy (:func:`~heftkit.behaviour.policy.run_symmetric`) runs ``lift`` →
``com_probe`` → ``approach`` → ``support`` → ``verify``. Every robot error is caught and
mapped to a failure reason; the log is flushed line by line, so a crash loses nothing.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from heftkit.behaviour.config import POLICIES, BehaviourConfig
from heftkit.behaviour.events import EventLog
from heftkit.behaviour.policy import run_heftkit, run_symmetric
from heftkit.behaviour.probes import torque_ceiling_nm
from heftkit.behaviour.readings import WrenchSummary
from heftkit.behaviour.report import BehaviourReport
from heftkit.behaviour.robot import Robot
from heftkit.behaviour.trial import SlipDetected, Trial, TrialStop
from heftkit.errors import (
    CollisionError,
    ConfigError,
    ForceLimitError,
    HeftkitError,
    InsufficientDataError,
    ReachLimitError,
    RobotError,
)

__all__ = ["run_behaviour"]

#: After a slip, COM probes tilt at most this share of what they did before.
_TILT_AFTER_SLIP = 0.5

_POLICIES: dict[str, Callable[[Trial], WrenchSummary]] = {
    "heftkit": run_heftkit,
    "symmetric": run_symmetric,
}


def _lift(trial: Trial) -> None:
    cfg = trial.config
    trial.enter("lift")
    new_reference = trial.initial is None
    for attempt in range(cfg.lift_rereads + 1):
        last = attempt == cfg.lift_rereads
        try:
            first = trial.read(cfg.lift_dwell_s, dwell=True)
        except InsufficientDataError as exc:
            if last:
                raise _unusable_lift(trial, exc) from None
            trial.emit("lift_reread", attempt=attempt + 1, error=str(exc))
            continue
        if new_reference:
            trial.initial = first
            trial.emit("reference", **first.as_event(trial.limits))
            trial.R_lift = trial.robot.T_world_ee1().rotation
        _check_hold(trial, first)
        try:
            trial.fit_estimate()
        except InsufficientDataError as exc:
            if len(trial.dwells) > 1:
                raise
            trial.dwells.pop()  # the rejected reading: nothing of it is kept
            if last:
                raise _unusable_lift(trial, exc) from None
            trial.emit("lift_reread", attempt=attempt + 1, error=str(exc))
            continue
        break
    torque = float(np.linalg.norm(first.tau1_nm))
    # What the grip has shown it holds bounds the COM probe's wrist poses (the grip's own
    # limit is not queryable); after a slip the object settled where the grip gave.
    settled = trial.slip_recoveries > 0
    ceiling = torque_ceiling_nm(trial, torque, settled=settled)
    trial.torque_ceiling_nm = min(trial.torque_ceiling_nm, ceiling)


def _check_hold(trial: Trial, first: WrenchSummary) -> None:
    """Stop when the hold alone loads EE1 past its limits."""
    limits = trial.limits
    force = float(np.linalg.norm(first.f1_n))
    torque = float(np.linalg.norm(first.tau1_nm))
    if force > limits.ee1_max_force_n or torque > limits.ee1_max_torque_nm:
        raise TrialStop(
            "grip_limit",
            f"the hold alone loads EE1 with {force:.0f} N / {torque:.0f} N·m, above its limits "
            f"{limits.ee1_max_force_n:.0f} N / {limits.ee1_max_torque_nm:.0f} N·m: grasp "
            "nearer the centre of mass",
        )


def _unusable_lift(trial: Trial, exc: InsufficientDataError) -> TrialStop:
    n = trial.config.lift_rereads + 1
    return TrialStop(
        "com_not_confident",
        f"none of {n} lift readings of {trial.config.lift_dwell_s:g} s gave the payload fit a "
        f"sample to keep ({exc}): the wrist sensor rings or fails; check it and let the arm "
        "settle",
    )


def _map_error(exc: BaseException) -> tuple[str, str]:
    """Failure reason and detail of an exception that ended a trial."""
    if isinstance(exc, TrialStop):
        return exc.reason, exc.detail
    if isinstance(exc, ReachLimitError):
        return "out_of_reach", f"the arm could not reach a commanded pose: {exc}"
    if isinstance(exc, CollisionError):
        return "collision", f"a motion would collide (move the grasp or the object): {exc}"
    if isinstance(exc, ForceLimitError):
        return "no_support_within_force_limits", f"a commanded force exceeds a hand's limit: {exc}"
    if isinstance(exc, RobotError):
        return "robot_error", f"the robot reported {type(exc).__name__}: {exc}"
    return "internal_error", f"{type(exc).__name__}: {exc}"


def run_behaviour(
    robot: Robot,
    config: BehaviourConfig | None = None,
    *,
    events: EventLog | None = None,
    policy: str = "heftkit",
    seed: int = 0,
) -> BehaviourReport:
    """Run one trial of the dual-arm behaviour on a robot holding an object in EE1.

    Parameters
    ----------
    robot
        Any :class:`~heftkit.behaviour.robot.Robot` (a driver, the statics simulator...).
    config
        Caps, dwells, thresholds and planner settings (defaults when None).
    events
        Log to write every state, reading, estimate, plan and decision to (an in-memory log
        when None); it is left open.
    policy
        ``"heftkit"`` (planner, probes, balance) or ``"symmetric"`` (the paper's baseline).
    seed
        Seed of the behaviour's own randomness (the planner's particles).

    Returns
    -------
    BehaviourReport
        Outcome (a failure always has a reason and a detail), loads, series, counts.

    Raises
    ------
    ConfigError
        An unknown ``policy`` (the message lists the valid ones).
    """
    if policy not in POLICIES:
        raise ConfigError(f"policy must be one of {POLICIES}, got {policy!r}")
    cfg = config or BehaviourConfig()
    if cfg.planner.seed != seed:
        from dataclasses import replace

        cfg = replace(cfg, planner=replace(cfg.planner, seed=seed))
    log = events if events is not None else EventLog()
    trial = Trial(robot, cfg, log)
    wall0 = time.perf_counter()
    first_slip = float("nan")
    detections: list[float] = []
    final: WrenchSummary | None = None
    reason: str | None = None
    detail = ""
    trial.emit("start", policy=policy, seed=seed)
    try:
        while True:
            try:
                # The lift is inside: a slip seen in its reading (the first one included:
                # an object that settles in the hand) is handled like any other.
                _lift(trial)
                final = _POLICIES[policy](trial)
                break
            except SlipDetected as slip:
                ev = slip.evidence
                detections.append(ev.t_s)
                if not np.isfinite(first_slip):
                    first_slip = ev.t_s
                trial.slip = ev
                trial.enter("slip")
                trial.emit(
                    "slip",
                    detected_t_s=ev.t_s,
                    onset_t_s=ev.onset_t_s,
                    source=ev.source,
                    torque_change_nm=ev.torque_change_nm,
                    gravity_turn_deg=ev.gravity_turn_deg,
                )
                if cfg.slip.action == "stop" or trial.slip_recoveries >= cfg.slip.max_recoveries:
                    raise TrialStop(
                        "slip",
                        f"the object slipped in the hand at t = {ev.t_s:.2f} s ({ev.source}): "
                        "grasp it tighter or nearer its centre of mass",
                    ) from None
                trial.slip_recoveries += 1
                trial.max_tilt_deg *= _TILT_AFTER_SLIP
                if trial.in_contact:
                    trial.retract(watch=False)  # the object may still be settling
                if cfg.slip.settle_after_s > 0:
                    trial.read(cfg.slip.settle_after_s, watch=False)
                trial.forget_object()
    except (HeftkitError, TrialStop) as exc:
        reason, detail = _map_error(exc)
        final = None
    supported = final is not None
    end_state = "done" if supported else "failed"
    trial.enter(end_state)
    if reason is None and not supported:
        reason, detail = "internal_error", "the behaviour ended without a support"
    limits = trial.limits
    init = trial.initial
    last = final if final is not None else trial.last
    nan = float("nan")
    p0 = init.norms(limits, "paper") if init else (nan, nan)
    l0 = init.norms(limits, "limits") if init else (nan, nan)
    p1 = last.norms(limits, "paper") if last else (nan, nan)
    l1 = last.norms(limits, "limits") if last else (nan, nan)
    t, s1, s2 = trial.series()
    pts, nrm = trial.contact_arrays()
    support_point = None
    support_force = 0.0
    pushes = log.of_kind("push")
    if supported and pushes:
        support_point = np.asarray(pushes[-1]["point_m"], dtype=float)
        support_force = float(pushes[-1]["force_n"])
    # the robot clock from the first reading to the end (the readings' own span stops at
    # the last reading: a trial that ended after touches without readings, at the time
    # cap, read 16 s for 368 s of robot time)
    duration = float(trial.t_s - trial.t0_s) if trial.t0_s is not None else 0.0
    report = BehaviourReport(
        outcome="success" if supported else "failure",
        failure_reason=None if supported else reason,  # type: ignore[arg-type]
        failure_detail="" if supported else detail,
        policy=policy,
        initial_norm_ee1=p0[0],
        initial_norm_ee2=p0[1],
        final_norm_ee1=p1[0],
        final_norm_ee2=p1[1],
        initial_limits_norm_ee1=l0[0],
        initial_limits_norm_ee2=l0[1],
        final_limits_norm_ee1=l1[0],
        final_limits_norm_ee2=l1[1],
        supported=supported,
        series_t_s=t,
        series_ee1=s1,
        series_ee2=s2,
        touches=trial.touches,
        wrist_turns=trial.wrist_turns,
        pushes=trial.pushes,
        slip_detected_t_s=first_slip,
        slip_detections_t_s=tuple(detections),
        duration_s=duration,
        compute_s=time.perf_counter() - wall0,
        estimate=trial.estimate,
        contacts_m=pts,
        normals=nrm,
        free_m=trial.free_array(),
        support_point_m=support_point,
        support_force_n=support_force,
    )
    trial.emit(
        "outcome",
        outcome=report.outcome,
        failure_reason=report.failure_reason,
        failure_detail=report.failure_detail,
        ee1_reduction_pct=report.ee1_reduction_pct,
        ee2_ee1_ratio=report.ee2_ee1_ratio,
        touches=report.touches,
        wrist_turns=report.wrist_turns,
        slip_detected_t_s=first_slip,
    )
    return report
