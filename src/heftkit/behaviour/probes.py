"""The COM probe of Fig. 8: turning the wrist to learn the COM.

* :func:`com_probe` — wrist turns chosen by expected information gain about the COM
  (:func:`heftkit.estimation.propose_from_estimate`), skipping poses the wrist cannot turn
  to in one move, poses whose predicted EE1 torque would strain the grip, and poses the arm
  refuses (ReachLimitError); after each turn a still dwell and a new estimate.
* :func:`worst_torque_nm`, :func:`torque_ceiling_nm` — what a pose may load the grip with.
* :func:`return_to_lift` — back to the lift orientation, with a still reading there.

The shape probes (touches with the second hand) are in :mod:`heftkit.behaviour.shape_probes`.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit.behaviour.trial import Trial, TrialStop
from heftkit.errors import InsufficientDataError, ReachLimitError
from heftkit.estimation import (
    NextPoseConfig,
    PayloadEstimate,
    PoseProposal,
    propose_from_estimate,
)

__all__ = [
    "com_probe",
    "later_ceiling_nm",
    "return_to_lift",
    "torque_ceiling_nm",
    "worst_torque_nm",
]

Array = NDArray[np.float64]

#: A proposed pose nearer than this to the current one is no turn at all, rad.
_MIN_TURN_RAD = np.deg2rad(1.0)
#: Steps of the wrist's return to the lift orientation.
_MAX_RETURN_STEPS = 4
#: A proposed turn past the torque ceiling is shortened by this factor at a time.
_SHORTEN = 0.7
#: Proposals tried after the arm refuses one.
_MAX_REFUSED = 3
#: Half-width of the COM box the worst-case torque is taken over, in standard deviations.
_COM_SIGMAS = 3.0


def _aligned(trial: Trial) -> Rotation:
    """EE1's orientation in the estimator's world (gravity along −z)."""
    g = trial.limits.gravity_world_mps2 / np.linalg.norm(trial.limits.gravity_world_mps2)
    align, _ = Rotation.align_vectors([[0.0, 0.0, -1.0]], [g])
    out: Rotation = align * trial.robot.T_world_ee1().rotation
    return out


def com_probe(trial: Trial, n_turns: int, *, later: bool = False) -> int:
    """Up to ``n_turns`` informative wrist turns, each followed by a dwell and an estimate.

    ``later`` (a COM probe the α rule asks for after the first): before any slip, poses
    are also kept within ``later_torque_growth`` × the largest torque the grip has held
    (:func:`later_ceiling_nm`).

    Returns the number of turns made (fewer at the cap, when the COM is already known to
    ``com_std_target_m``, or when no admissible pose is left).
    """
    cfg, limits = trial.config, trial.limits
    made = 0
    while made < n_turns and trial.wrist_turns < cfg.max_wrist_turns:
        est = trial.estimate
        if est is None:
            raise InsufficientDataError("a COM probe needs an estimate from the lift")
        if made and np.all(np.sqrt(np.diag(est.com_cov_m2)) < cfg.com_std_target_m):
            break
        proposals = propose_from_estimate(est, NextPoseConfig(max_tilt_deg=trial.max_tilt_deg))
        R_now = _aligned(trial)
        g = est.gravity_mps2
        refused = 0
        turned = False
        ceiling = min(trial.torque_ceiling_nm, cfg.grip_margin * limits.ee1_max_torque_nm)
        if later and trial.slip_recoveries == 0:
            ceiling = min(ceiling, later_ceiling_nm(trial))
        too_strong: list[tuple[PoseProposal, Array]] = []
        for prop, rotvec in _turn_candidates(proposals, R_now, trial, est, ceiling, too_strong):
            g_s = (R_now * Rotation.from_rotvec(rotvec)).inv().apply([0.0, 0.0, -g])
            torque = worst_torque_nm(trial, est, g_s, anchored=trial.slip_recoveries > 0)
            if torque > ceiling:
                too_strong.append((prop, rotvec))
                continue
            try:
                trial.turn(rotvec)
            except ReachLimitError as exc:
                trial.emit("turn_refused", rotvec_ee1_rad=rotvec, error=str(exc))
                refused += 1
                if refused >= _MAX_REFUSED:
                    break
                continue
            _settled_dwell(trial)
            trial.emit(
                "com_probe",
                expected_info_gain_nats=prop.expected_info_gain_nats,
                tilt_deg=prop.tilt_deg,
                predicted_torque_nm=torque,
            )
            made += 1
            turned = True
            break
        if not turned:
            trial.emit("com_probe_exhausted", reason="no admissible wrist pose left")
            if refused == 0 and too_strong and trial.slip_recoveries == 0:
                _stop_if_unprobed(trial, est, R_now, too_strong[0][1], ceiling)
            break
    return made


def _stop_if_unprobed(
    trial: Trial, est: PayloadEstimate, R_now: Rotation, rotvec: Array, ceiling_nm: float
) -> None:
    """Stop with ``grip_limit`` when, before any slip, the torque ceiling left no COM-probe
    turn, the COM's height along gravity is unknown and even the smallest turn that tells
    anything (the best-ranked candidate ``rotvec`` (3,), EE1, rad, shortened to a degree)
    may load the grip past its rated limit, ``limits.ee1_max_torque_nm``, in the worst case
    (``BehaviourConfig.stop_unprobed_grip``). A turn kept out only by the cautious ceiling
    ``ceiling_nm`` (``grip_margin`` of the rating, ``torque_growth`` of the hold) is no stop:
    the shape probes then find a support without the height (statics pallet grasps 2 and 4,
    seed 0: a hold at 51 N·m, a 1° turn's worst case 66 N·m against the 64 N·m ceiling and
    the 80 N·m rating). After a slip the ceiling is the settled grip's cautious guess, and
    the shape probes may find a support too (MuJoCo chair g3, seed 0).

    Raises
    ------
    TrialStop
        ``grip_limit``, with the moment, the rating and the smallest turn's worst case.
    """
    cfg, limits = trial.config, trial.limits
    if not cfg.stop_unprobed_grip:
        return
    g_s = trial.gravity_ee1()
    up = g_s / float(np.linalg.norm(g_s))
    height_std = float(np.sqrt(max(float(up @ est.com_cov_m2 @ up), 0.0)))
    if height_std <= cfg.com_std_target_m:
        return
    angle = float(np.linalg.norm(rotvec))
    least = rotvec * (_MIN_TURN_RAD / angle) if angle > 0 else rotvec
    g_least = (R_now * Rotation.from_rotvec(least)).inv().apply([0.0, 0.0, -est.gravity_mps2])
    worst = worst_torque_nm(trial, est, g_least)
    if worst <= limits.ee1_max_torque_nm:
        return
    raise TrialStop(
        "grip_limit",
        f"at t = {trial.t_s:.2f} s no COM-probe turn fits the grip: even a "
        f"{np.degrees(_MIN_TURN_RAD):.0f}° turn may load EE1 with {worst:.1f} N·m, above the "
        f"grip's rated {limits.ee1_max_torque_nm:.1f} N·m (turns are kept under "
        f"{ceiling_nm:.1f} N·m), and the COM's height along gravity is unknown "
        f"(σ {height_std:.2f} m): grasp tighter or nearer the centre of mass",
    )


def _turn_candidates(
    proposals: list[PoseProposal],
    R_now: Rotation,
    trial: Trial,
    est: PayloadEstimate,
    ceiling_nm: float,
    too_strong: list[tuple[PoseProposal, Array]],
) -> Iterator[tuple[PoseProposal, Array]]:
    """The proposals' turns (rotation vectors (3,) in EE1, rad) in rank order, those the
    wrist cannot make in one move or too small to tell left out; then, when the caller
    found every one of them past the torque ceiling (``too_strong``), the best-ranked one
    shortened along its own axis (by ``_SHORTEN`` at a time, down to ``_MIN_TURN_RAD``) to
    the first whose worst-case torque fits ``ceiling_nm``.

    The proposals' smallest tilt is a fixed step (5°); where the COM's height is
    unobserved, the worst case of even that step may pass the ceiling (after a slip, the
    object settled near where the grip gives): no turn was left and the height stayed
    unknown (truss grasp 1, seed 1: every touch from below then missed). A turn of a
    degree or two still shows the height (its torque change is ``m g sin θ`` per metre)."""
    limit = trial.limits.max_wrist_turn_rad
    for prop in proposals:
        R_target = Rotation.from_quat(prop.quat_world_sensor_wxyz, scalar_first=True)
        rotvec = np.asarray((R_now.inv() * R_target).as_rotvec(), dtype=float)
        angle = float(np.linalg.norm(rotvec))
        if _MIN_TURN_RAD <= angle <= limit:
            yield prop, rotvec
    if not too_strong:
        return
    prop, rotvec = too_strong[0]
    g = est.gravity_mps2
    scale = _SHORTEN
    while scale * float(np.linalg.norm(rotvec)) >= _MIN_TURN_RAD:
        shorter = scale * rotvec
        g_s = (R_now * Rotation.from_rotvec(shorter)).inv().apply([0.0, 0.0, -g])
        if worst_torque_nm(trial, est, g_s, anchored=trial.slip_recoveries > 0) <= ceiling_nm:
            trial.emit(
                "turn_shortened",
                angle_deg=float(np.degrees(np.linalg.norm(shorter))),
                proposed_deg=float(np.degrees(np.linalg.norm(rotvec))),
            )
            yield prop, shorter
            return
        scale *= _SHORTEN


def worst_torque_nm(
    trial: Trial, est: PayloadEstimate, gravity_sensor_mps2: Array, *, anchored: bool = False
) -> float:
    """The largest EE1 torque the object may cause with gravity ``gravity_sensor_mps2`` (3,)
    in the sensor frame, N·m: over the corners of the COM's box of ±3σ along the estimate's
    principal axes, each half-width capped at ``com_extent_m`` (a direction never observed
    has a prior σ of metres).

    ``anchored`` (after a slip) and a still reading at the present pose known
    (:attr:`Trial.still_load`, its torque τ₀ and gravity g₀): the smaller of that and the
    bound anchored on the measurement, ``max over the corners of ‖τ₀ + c × m (g − g₀)‖``
    (the torque now is measured, only its change predicted): both bound the torque for a
    COM in the box. After a slip the estimate comes from one reading and its box is wide
    across gravity too (±0.25 m): it put even the present pose past the settled grip's
    ceiling, no turn was left, and the COM's height stayed unknown (truss grasp 1, seed
    1). Before a slip the box alone is used: the ceiling there is a guess at a grip that
    may already be at its limit (an object that settled in the hand at lift), and the
    box's margin is what kept the first turns small."""
    w = est.mass_kg * np.asarray(gravity_sensor_mps2, dtype=float)
    var, axes = np.linalg.eigh(0.5 * (est.com_cov_m2 + est.com_cov_m2.T))
    half = np.minimum(_COM_SIGMAS * np.sqrt(np.clip(var, 0.0, None)), trial.config.com_extent_m)
    signs = np.array(np.meshgrid(*[[-1.0, 1.0]] * 3, indexing="ij")).reshape(3, -1).T
    corners = est.com_m + (signs * half) @ axes.T
    worst = float(np.max(np.linalg.norm(np.cross(corners, w), axis=1)))
    if anchored and trial.still_load is not None:
        _, tau_now, g_now = trial.still_load
        dw = w - est.mass_kg * np.asarray(g_now, dtype=float)
        anchored = np.linalg.norm(np.asarray(tau_now, dtype=float) + np.cross(corners, dw), axis=1)
        worst = min(worst, float(np.max(anchored)))
    return worst


def torque_ceiling_nm(trial: Trial, hold_torque_nm: float, *, settled: bool) -> float:
    """The ceiling on COM-probe torques from the torque the hold carries now
    (``BehaviourConfig.torque_growth``, ``grip_free_share``; after a slip, ``settled``,
    the settled torque itself or ``slip_torque_share`` of the largest torque the grip held
    before, :attr:`Trial.held_torque_nm`, whichever is larger)."""
    cfg = trial.config
    if settled:
        return max(hold_torque_nm, cfg.slip_torque_share * trial.held_torque_nm)
    free = cfg.grip_free_share * trial.limits.ee1_max_torque_nm
    return max(cfg.torque_growth * hold_torque_nm, free)


def later_ceiling_nm(trial: Trial) -> float:
    """The torque ceiling of a later COM probe before any slip, N·m: ``later_torque_growth``
    × the largest torque the grip has held (:attr:`Trial.held_torque_nm`), or
    ``grip_free_share`` × the hand's limit, whichever is larger. The lift ceiling
    (:func:`torque_ceiling_nm`) trusts the grip up to ``grip_margin`` of the hand's limit,
    which a friction grip need not reach; once the first probe has found the COM, a turn
    past what the grip has shown it holds risks the grip for little (truss grasp 4, seeds 6
    and 7: the grip held 56.4 N·m and gave at 56.5; a later turn predicted at 61 N·m slipped
    it, and the touches after the re-lift were too few)."""
    cfg = trial.config
    free = cfg.grip_free_share * trial.limits.ee1_max_torque_nm
    return max(cfg.later_torque_growth * trial.held_torque_nm, free)


def return_to_lift(trial: Trial) -> None:
    """Turn the wrist back to the lift orientation (in steps of at most the robot's largest
    turn), so EE2 supports the object the way the operator lifted it."""
    if trial.R_lift is None:
        return
    est = trial.estimate
    if trial.slip_recoveries and est is not None:
        # After a slip the object sits differently in the hand: the lift pose is safe only
        # if its worst-case torque is under what the settled grip held.
        g_lift = trial.R_lift.inv().apply(trial.limits.gravity_world_mps2)
        if worst_torque_nm(trial, est, g_lift, anchored=True) > trial.torque_ceiling_nm:
            trial.emit("turn_refused", error="the lift pose could overload the settled grip")
            return
    turned = False
    for _ in range(_MAX_RETURN_STEPS):
        R_now = trial.robot.T_world_ee1().rotation
        rotvec = np.asarray((R_now.inv() * trial.R_lift).as_rotvec(), dtype=float)
        angle = float(np.linalg.norm(rotvec))
        if angle < _MIN_TURN_RAD:
            break
        step = min(1.0, trial.limits.max_wrist_turn_rad / angle)
        try:
            trial.turn(step * rotvec)
        except ReachLimitError as exc:
            trial.emit("turn_refused", rotvec_ee1_rad=rotvec, error=str(exc))
            break
        turned = True
    if turned:  # a still reading at the pose the support starts from (and a slip check)
        _settled_dwell(trial)


def _settled_dwell(trial: Trial) -> None:
    """After a wrist turn: ``turn_settle_s`` of reading while the object's wobble dies down
    (checked against the estimate's prediction and watched for slip, not fitted: the
    estimator rejected most of a dwell that began in the wobble, and a fit of dwells at two
    orientations then lost the COM along gravity), then the dwell, and a new estimate."""
    cfg = trial.config
    if cfg.turn_settle_s > 0:
        trial.read(cfg.turn_settle_s, predict=True)
    trial.read(cfg.dwell_s, dwell=True, predict=cfg.turn_settle_s <= 0)
    trial.fit_estimate()
