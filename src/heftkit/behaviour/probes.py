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

from collections.abc import Iterator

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
from heftkit.estimation import (
    NextPoseConfig,
    PayloadEstimate,
    PoseProposal,
    propose_from_estimate,
)
from heftkit.shape import GPIS, MeshConfig, NextTouchConfig, extract_mesh, next_touches

__all__ = [
    "MIN_LIFT_COS",
    "PUSH_UP_CONE_DEG",
    "com_probe",
    "fit_surface",
    "guarded_touch",
    "informative_shape_probe",
    "initial_shape_probes",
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
#: An initial probe is skipped when one of its kind (from below, or from the side) already
#: met the object at an aim nearer than this, m: under the aims' spacing
#: (``_AIM_OFFSET_M``), so a neighbour at exactly that spacing is a place of its own (at
#: ``< _AIM_OFFSET_M`` it was skipped or not by floating-point rounding).
_MET_NEAR_M = 0.5 * _AIM_OFFSET_M
#: A COM closer than this to the vertical through the hand has no horizontal direction, m.
_SAME_DIRECTION_M = 0.01
#: Touches from below tried before the ones toward the COM from the side.
_FIRST_BELOW = 3
#: Radius of the ring of touches from below around the holding hand, at least, m.
_RING_M = 0.2
#: Paths of touches must keep this far from the holding hand (EE1's origin), m.
_HAND_CLEARANCE_M = 0.15
#: Half-width of the COM box the worst-case torque is taken over, in standard deviations.
_COM_SIGMAS = 3.0
#: Least cosine between a contact's inward normal and up for a push there to lift (the
#: support only pushes where it does; touches from below refine steeper contacts).
MIN_LIFT_COS = 0.5
#: A contact is pushed straight up when up lies within this angle of its inward normal,
#: deg (inside any friction cone of μ ≥ 0.27); touches from below refine contacts outside.
PUSH_UP_CONE_DEG = 15.0
#: Refining touches from below per contact from below.
_MAX_REFINES = 2
#: Inward shift of a refining touch from below per unit of the contact normal's horizontal
#: part, m (about the radius of a frame's tube or chord).
_REFINE_M = 0.015
#: Horizontal directions, ring spacing (m) and rings of the columns tried beside a
#: contact from below that has no reachable approach.
_REFINE_DIRECTIONS = 8
_REFINE_SIDE_M = 0.04
_REFINE_RINGS = 3
#: Spacing of the start heights and path checks of a touch from below, m.
_COLUMN_STEP_M = 0.01
#: Shortest path a touch from below is made with, m.
_MIN_COLUMN_M = 0.1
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
        ceiling = min(trial.torque_ceiling_nm, cfg.grip_margin * limits.ee1_max_torque_nm)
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
            break
    return made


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


def _below_targets(trial: Trial, est: PayloadEstimate) -> list[Array]:
    """Points at the COM's height (EE1 frame) to touch from below, best first.

    A vertical push at horizontal offset ``p`` from the hand balances the object's torque
    when ``p ≈ c_h · W / s`` (``c_h`` the COM's horizontal offset, W the weight, s the
    push), i.e. ``2 c_h`` for an equal share: so first under ``2 c_h`` and around it, then
    under the COM, then a ring around the hand (the object surely is there: the hand holds
    it), so a frame or lattice whose COM lies in air is still met.
    """
    g = trial.gravity_ee1()
    up = -g / np.linalg.norm(g)
    c = np.asarray(est.com_m, dtype=float)
    height = float(c @ up)
    c_h = c - height * up
    r = float(np.linalg.norm(c_h))
    helper = np.eye(3)[int(np.argmin(np.abs(up)))]
    if r > _SAME_DIRECTION_M:
        h = c_h / r
    else:
        h = np.cross(up, helper)
        h /= np.linalg.norm(h)
    side = np.cross(up, h)
    ring = max(r, _RING_M)
    horizontal = [2.0 * c_h, 1.5 * c_h, c_h, 2.5 * c_h]
    horizontal += [2.0 * c_h + s * _AIM_OFFSET_M * side for s in (1.0, -1.0)]
    horizontal += [c_h + s * _AIM_OFFSET_M * side for s in (1.0, -1.0)]
    horizontal += [ring * v for v in (side, -side, -h, h)]
    return [q + height * up for q in horizontal]


def _column_move(
    trial: Trial, aim: Array, up: Array, below_m: float, above_m: float, distance: float
) -> tuple[Array, float] | None:
    """The start and length of a touch straight up through ``aim`` (3,) (EE1): from the
    lowest point EE2 reaches between ``below_m`` under the aim and ``above_m`` over it
    (an arm whose reach ends above the aim's start still touches the underside from
    there), as far as the path stays reachable and clear of the holding hand; None when
    no start leaves a path of at least ``_MIN_COLUMN_M``."""
    heights = np.arange(-below_m, above_m + _COLUMN_STEP_M, _COLUMN_STEP_M)
    starts = aim + heights[:, None] * up
    ok = np.asarray(trial.robot.reachable(starts), dtype=bool)
    for start in starts[ok]:
        if float(np.linalg.norm(start)) < _HAND_CLEARANCE_M:
            continue
        s = np.arange(0.0, distance + _COLUMN_STEP_M / 2, _COLUMN_STEP_M)
        path = start + s[:, None] * up
        good = np.asarray(trial.robot.reachable(path), dtype=bool)
        good &= np.linalg.norm(path, axis=1) >= _HAND_CLEARANCE_M
        bad = np.flatnonzero(~good)
        travel = float(s[bad[0] - 1]) if len(bad) else distance
        if travel >= _MIN_COLUMN_M:
            return start, travel
    return None


def initial_shape_probes(trial: Trial) -> int:
    """Guarded moves until ``initial_probes`` contacts are known: first up from below at
    the places a support would balance the object (:func:`_below_targets`), then toward
    the COM from the side.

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
    g = trial.gravity_ee1()
    up = -g / np.linalg.norm(g)
    targets = _below_targets(trial, est)
    # The COM's height is unobserved until a tilt (σ of metres, e.g. after a slip with no
    # admissible turn left): touches from below then also start that much lower, so an
    # object hanging far below the hand is still met from beneath.
    sigma_up = float(np.sqrt(max(float(up @ est.com_cov_m2 @ up), 0.0)))
    lower = min(_COM_SIGMAS * sigma_up, cfg.com_extent_m)
    below = [(up, c, 0.0) for c in targets]
    low = [(up, c, lower) for c in targets] if lower > _AIM_OFFSET_M else []
    # Then from the side toward the COM (a solid object is met there); on a miss (it may
    # lie in air, e.g. a truss) between it and the hand, which holds the object, then to
    # its sides.
    toward: list[tuple[Array, Array, float | None]] = []
    around: list[tuple[Array, Array, float | None]] = []
    for u in _directions(trial)[1:]:
        a = np.cross(u, np.eye(3)[int(np.argmin(np.abs(u)))])
        a /= np.linalg.norm(a)
        b = np.cross(u, a)
        toward.append((u, np.asarray(est.com_m, dtype=float), None))
        around += [(u, est.com_m * f, None) for f in _AIM_FRACTIONS[1:]]
        around += [
            (u, est.com_m + s * _AIM_OFFSET_M * v, None) for v in (a, b) for s in (1.0, -1.0)
        ]
    # Under the balancing places first, then toward the COM, then (COM height unknown)
    # lower under the balancing places, then the rest from below (around the balancing
    # places, a ring around the hand), then around the COM.
    plan: list[tuple[Array, Array, float | None]] = [*below[:_FIRST_BELOW], *toward]
    plan += [*low[:_FIRST_BELOW], *below[_FIRST_BELOW:], *around, *low[_FIRST_BELOW:]]
    # Aims that met the object, from below and from the side apart: a side touch that met
    # the object says nothing of an underside to push on (truss grasp 4: the side touch
    # toward the COM met a member, and the columns from below 0.12 m from the COM were
    # skipped or not by rounding, the trial then ended out_of_reach).
    met: dict[bool, list[Array]] = {True: [], False: []}
    for u, c, extra in plan:
        if len(trial.contacts) >= cfg.initial_probes or trial.touches >= cfg.max_touches:
            break
        from_below = extra is not None
        if any(float(np.linalg.norm(c - m)) < _MET_NEAR_M for m in met[from_below]):
            trial.emit("probe_skipped", aim_m=c, direction=u, reason="met_near")
            continue  # this kind of touch already met the object near here
        if extra is not None:  # from below, from the lowest start EE2 reaches
            column = _column_move(trial, c, u, back + extra, back, distance)
            if column is None:
                trial.emit("probe_skipped", aim_m=c, direction=u, reason="no_column")
                continue
            start, travel = column
        else:
            start, travel = c - back * u, distance
            if _passes_hand(start, u, travel) or not trial.robot.reachable(start[None])[0]:
                trial.emit("probe_skipped", aim_m=c, direction=u, reason="unreachable")
                continue
        move = guarded_touch(trial, start, u, travel)
        if move is not None and move.contact:
            met[from_below].append(c)
            if extra is not None:
                _refine_from_below(trial, move, up, back, distance, est.com_m)
            elif not met[True] and not low:
                under = _under_side_contact(trial, move, up, back, distance, est.com_m)
                if under is not None:
                    met[True].append(under)
    return len(trial.contacts)


def _under_side_contact(
    trial: Trial, move: GuardedMove, up: Array, back: float, distance: float, com: Array
) -> Array | None:
    """While no touch from below has met the object and the COM's height is known (the columns
    were aimed at it and passed by; with the height unknown the lower columns come next
    instead — a post met from the side after a slip was then touched along its flank,
    stanchion grasp 1): one from below under a contact met from the side, ``_REFINE_M ·
    n_h`` inward of it (n_h the outward normal's horizontal part: a member's axis lies
    about that far in), starting at least ``standoff_m`` below it, then refined
    (:func:`_refine_from_below`). The object is surely there, and its underside is
    below: a frame or lattice whose COM lies in air (truss grasp 4) let every aimed
    column pass between its members. Returns the column's aim (3,), EE1, m, when it met
    the object, else None."""
    normal = move.normal
    if normal is None or trial.touches >= trial.config.max_touches:
        return None
    n_h = normal - float(normal @ up) * up
    aim = move.end_m - _REFINE_M * n_h
    column = _column_move(trial, aim, up, back, -trial.config.standoff_m, distance)
    if column is None:
        trial.emit("probe_skipped", aim_m=aim, direction=up, reason="no_column")
        return None
    trial.emit("under_side_contact", contact_m=move.end_m, start_m=column[0])
    below = guarded_touch(trial, column[0], up, column[1])
    if below is None or not below.contact:
        return None
    _refine_from_below(trial, below, up, back, distance, com)
    return aim


def _refine_from_below(
    trial: Trial, move: GuardedMove, up: Array, back: float, distance: float, com: Array
) -> None:
    """Up to ``_MAX_REFINES`` more touches from below beside a contact whose push would
    not be straight up, or that EE2 cannot come at from ``standoff_m`` below.

    A ray from below that meets a round or square member off its centre line lands on its
    flank (the normal partly sideways, the push then along it, loading EE1 sideways); the
    member's underside lies against the normal's horizontal part: for a cylinder of
    radius r the axis is ``r · n_h`` away. So one more touch ``_REFINE_M · n_h`` inward,
    until the inward normal lies within ``PUSH_UP_CONE_DEG`` of up. A contact at the
    bottom of the arm's reach is touched again beside it where the arm reaches deepest
    (:func:`_deeper_column`)."""
    standoff = trial.config.standoff_m
    for _ in range(_MAX_REFINES):
        normal = move.normal
        if normal is None or trial.touches >= trial.config.max_touches:
            return
        approach = move.end_m - standoff * up
        if not trial.robot.reachable(approach[None])[0]:
            # No room below to come at it: beside it, where the arm reaches deeper.
            column = _deeper_column(trial, move.end_m, up, back, distance, com)
        elif float(-normal @ up) < np.cos(np.deg2rad(PUSH_UP_CONE_DEG)):
            n_h = normal - float(normal @ up) * up
            if float(np.linalg.norm(n_h)) < _SAME_DIRECTION_M:
                return
            column = _column_move(trial, move.end_m - _REFINE_M * n_h, up, back, back, distance)
        else:
            return  # pushed straight up here, from a reachable approach
        if column is None:
            return
        trial.emit("refine_touch", contact_m=move.end_m, start_m=column[0])
        nxt = guarded_touch(trial, column[0], up, column[1])
        if nxt is None or not nxt.contact:
            return
        move = nxt


def _deeper_column(
    trial: Trial, contact: Array, up: Array, back: float, distance: float, com: Array
) -> tuple[Array, float] | None:
    """The touch from below beside ``contact`` (3,) whose start lies at least
    ``standoff_m`` below it: among rings of columns around it (radii ``k · _REFINE_SIDE_M``,
    k = 1 … ``_REFINE_RINGS``, ``_REFINE_DIRECTIONS`` horizontal directions), the one
    nearest the vertical through the COM estimate ``com`` (3,) (the object is more
    likely there); None when none has."""
    helper = np.eye(3)[int(np.argmin(np.abs(up)))]
    h1 = np.cross(up, helper)
    h1 /= np.linalg.norm(h1)
    h2 = np.cross(up, h1)
    angles = np.linspace(0.0, 2.0 * np.pi, _REFINE_DIRECTIONS, endpoint=False)
    lowest = float(contact @ up) - trial.config.standoff_m + _SAME_DIRECTION_M / 10
    best: tuple[Array, float] | None = None
    nearest = np.inf
    for k in range(1, _REFINE_RINGS + 1):
        for a in angles:
            aim = contact + k * _REFINE_SIDE_M * (np.cos(a) * h1 + np.sin(a) * h2)
            column = _column_move(trial, aim, up, back, back, distance)
            if column is None or float(column[0] @ up) > lowest:
                continue
            off = aim - com
            gap = float(np.linalg.norm(off - float(off @ up) * up))
            if gap < nearest:
                best, nearest = column, gap
    return best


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
