"""The probes of Fig. 8: turning the wrist to learn the COM, touching to learn the shape.

* :func:`com_probe` — wrist turns chosen by expected information gain about the COM
  (:func:`heftkit.estimation.propose_from_estimate`), skipping poses the wrist cannot turn
  to in one move, poses whose predicted EE1 torque would strain the grip, and poses the arm
  refuses (ReachLimitError); after each turn a still dwell and a new estimate.
* :func:`initial_shape_probes` — the first contacts a GPIS needs: guarded moves toward the
  COM estimate from reachable starts ``probe_start_m`` away (from below first, then
  sideways), a start found inside the object (CollisionError) moved farther out once.
* :func:`informative_shape_probe` — one touch at the most informative place of the fitted
  GPIS (:func:`heftkit.shape.next_touches`, greedy variance reduction), first among the
  candidates EE2 can reach.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit.behaviour.robot import GuardedMove
from heftkit.behaviour.trial import Trial
from heftkit.errors import (
    CollisionError,
    HeftkitError,
    InsufficientDataError,
    KernelRangeError,
    ReachLimitError,
)
from heftkit.estimation import NextPoseConfig, propose_from_estimate
from heftkit.shape import GPIS, MeshConfig, NextTouchConfig, extract_mesh, next_touches

__all__ = [
    "com_probe",
    "fit_surface",
    "guarded_touch",
    "informative_shape_probe",
    "initial_shape_probes",
]

Array = NDArray[np.float64]

#: A proposed pose nearer than this to the current one is no turn at all, rad.
_MIN_TURN_RAD = np.deg2rad(1.0)
#: Steps of the wrist's return to the lift orientation.
_MAX_RETURN_STEPS = 4
#: Proposals tried after the arm refuses one.
_MAX_REFUSED = 3
#: Grid resolution of the GPIS mesh whose vertices are shape-probe candidates.
_PROBE_MESH_RESOLUTION = 32
#: Candidates scored by next_touches (the reachable ones are kept, best first).
_PROBE_CANDIDATES = 8
#: Factor a start found inside the object is moved out by (once).
_RETRY_FACTOR = 1.5
#: Initial probes aim at these multiples of the COM estimate (EE1 frame), in turn.
_AIM_FRACTIONS = (1.0, 0.5)
#: ...and then points this far to either side of the COM across the approach, m.
_AIM_OFFSET_M = 0.12
#: Paths of touches must keep this far from the holding hand (EE1's origin), m.
_HAND_CLEARANCE_M = 0.15
#: Initial probes start at most this share of the guarded-move limit from their aim.
_START_SHARE = 0.9


def _aligned(trial: Trial) -> Rotation:
    """EE1's orientation in the estimator's world (gravity along −z)."""
    g = trial.limits.gravity_world_mps2 / np.linalg.norm(trial.limits.gravity_world_mps2)
    align, _ = Rotation.align_vectors([[0.0, 0.0, -1.0]], [g])
    out: Rotation = align * trial.robot.T_world_ee1().rotation
    return out


def com_probe(trial: Trial, n_turns: int) -> int:
    """Up to ``n_turns`` informative wrist turns, each followed by a dwell and an estimate.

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
        for prop in proposals:
            R_target = Rotation.from_quat(prop.quat_world_sensor_wxyz, scalar_first=True)
            rotvec = np.asarray((R_now.inv() * R_target).as_rotvec(), dtype=float)
            angle = float(np.linalg.norm(rotvec))
            if angle < _MIN_TURN_RAD or angle > limits.max_wrist_turn_rad:
                continue
            g_s = R_target.inv().apply([0.0, 0.0, -g])
            torque = float(np.linalg.norm(np.cross(est.com_m, est.mass_kg * g_s)))
            if torque > cfg.grip_margin * limits.ee1_max_torque_nm:
                continue
            try:
                trial.turn(rotvec)
            except ReachLimitError as exc:
                trial.emit("turn_refused", rotvec_ee1_rad=rotvec, error=str(exc))
                refused += 1
                if refused >= _MAX_REFUSED:
                    break
                continue
            trial.read(cfg.dwell_s, dwell=True)
            trial.fit_estimate()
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
            break
    return made


def return_to_lift(trial: Trial) -> None:
    """Turn the wrist back to the lift orientation (in steps of at most the robot's largest
    turn), so EE2 supports the object the way the operator lifted it."""
    if trial.R_lift is None:
        return
    for _ in range(_MAX_RETURN_STEPS):
        R_now = trial.robot.T_world_ee1().rotation
        rotvec = np.asarray((R_now.inv() * trial.R_lift).as_rotvec(), dtype=float)
        angle = float(np.linalg.norm(rotvec))
        if angle < _MIN_TURN_RAD:
            return
        step = min(1.0, trial.limits.max_wrist_turn_rad / angle)
        try:
            trial.turn(step * rotvec)
        except ReachLimitError as exc:
            trial.emit("turn_refused", rotvec_ee1_rad=rotvec, error=str(exc))
            return
    trial.read(trial.config.dwell_s, dwell=True)
    trial.fit_estimate()


def guarded_touch(
    trial: Trial, start: Array, direction: Array, distance: float
) -> GuardedMove | None:
    """A guarded move; a start inside the object is moved out once; None if refused."""
    for attempt in range(2):
        if trial.touches >= trial.config.max_touches:
            return None
        try:
            return trial.guarded(start, direction, distance)
        except CollisionError as exc:
            trial.emit("touch_collision", start_m=start, error=str(exc))
            if attempt:
                return None
            back = (_RETRY_FACTOR - 1.0) * distance
            start = start - back * direction
            distance = distance + back
        except ReachLimitError as exc:
            trial.emit("touch_refused", start_m=start, error=str(exc))
            return None
    return None


def _passes_hand(start: Array, u: Array, distance: float) -> bool:
    """Whether the straight path from ``start`` along ``u`` comes within the holding
    hand's clearance of EE1's origin."""
    s = float(np.clip(-start @ u, 0.0, distance))
    return float(np.linalg.norm(start + s * u)) < _HAND_CLEARANCE_M


def _directions(trial: Trial) -> list[Array]:
    """Approach directions (toward the COM): up from below, then sideways, then diagonals."""
    g = trial.gravity_ee1()
    up = -g / np.linalg.norm(g)
    helper = np.eye(3)[int(np.argmin(np.abs(up)))]
    h1 = np.cross(up, helper)
    h1 /= np.linalg.norm(h1)
    h2 = np.cross(up, h1)
    main = [up, h1, -h1, h2, -h2]
    diag = [(up + s1 * h) / np.sqrt(2.0) for h in (h1, h2) for s1 in (1.0, -1.0)]
    return main + diag + [-up]


def initial_shape_probes(trial: Trial) -> int:
    """Guarded moves toward the COM estimate until ``initial_probes`` contacts are known.

    Returns the number of contacts found.
    """
    cfg = trial.config
    est = trial.estimate
    if est is None:
        raise InsufficientDataError("shape probes aim at the COM estimate: estimate first")
    # Starts no farther from the aim than a guarded move can travel.
    reach = trial.limits.max_guarded_distance_m
    back = min(cfg.probe_start_m, _START_SHARE * reach)
    distance = reach
    # Aim at the COM; on a miss (it may lie in air, e.g. a truss) between it and the hand,
    # which holds the object, then to its sides.
    for u in _directions(trial):
        a = np.cross(u, np.eye(3)[int(np.argmin(np.abs(u)))])
        a /= np.linalg.norm(a)
        b = np.cross(u, a)
        targets = [est.com_m * f for f in _AIM_FRACTIONS]
        targets += [est.com_m + s * _AIM_OFFSET_M * v for v in (a, b) for s in (1.0, -1.0)]
        for c in targets:
            if len(trial.contacts) >= cfg.initial_probes or trial.touches >= cfg.max_touches:
                return len(trial.contacts)
            start = c - back * u
            if _passes_hand(start, u, distance) or not trial.robot.reachable(start[None])[0]:
                continue
            move = guarded_touch(trial, start, u, distance)
            if move is not None and move.contact:
                break
    return len(trial.contacts)


def fit_surface(trial: Trial) -> GPIS:
    """A GPIS from every contact and free point so far (EE1 frame), refitted from scratch
    (a dozen contacts fit in milliseconds, and a refit never leaves the domain). The
    grasp point (``BehaviourConfig.grasp_point_ee1_m``: the hand holds the object there,
    so it lies on the surface) enters as a surface point without a normal."""
    pts, nrm = trial.contact_arrays()
    free = trial.free_array()
    grasp = np.asarray(trial.config.grasp_point_ee1_m, dtype=float)[None]
    gp = GPIS()
    try:
        gp.fit(pts, nrm, free_m=free if len(free) else None, cloud_m=grasp)
    except KernelRangeError:
        gp = GPIS().fit(pts, nrm, cloud_m=grasp)
    return gp


def informative_shape_probe(trial: Trial, gp: GPIS) -> bool:
    """One touch at the most informative reachable place; True when a touch was made."""
    cfg = trial.config
    try:
        mesh = extract_mesh(
            gp, config=MeshConfig(resolution=_PROBE_MESH_RESOLUTION, with_sigma=False)
        )
        cands = next_touches(
            gp,
            mesh,
            NextTouchConfig(count=_PROBE_CANDIDATES, standoff_m=cfg.standoff_m),
            keep_out_m=np.zeros(3),
        )
    except HeftkitError as exc:
        trial.emit("shape_probe_none", error=str(exc))
        return False
    for cand in cands:
        ok = trial.robot.reachable(np.vstack([cand.start_m, cand.point_m]))
        if not np.all(ok) or _passes_hand(cand.start_m, cand.approach, 3.0 * cfg.standoff_m):
            continue
        trial.emit("shape_probe", point_m=cand.point_m, sigma_m=cand.sigma_m, rank=cand.rank)
        move = guarded_touch(trial, cand.start_m, cand.approach, 3.0 * cfg.standoff_m)
        if move is not None:
            return True
    return False
