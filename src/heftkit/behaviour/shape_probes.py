"""The shape probes of Fig. 8: touching the held object with the second hand.

* :func:`initial_shape_probes` — the first contacts a GPIS needs: guarded moves from
  below at the places a support would balance the object (from the lowest start EE2
  reaches), then toward the COM estimate from the side, each start found inside the
  object moved out once.
* :func:`informative_shape_probe` — one touch at the most informative place of the fitted
  GPIS (:func:`heftkit.shape.next_touches`, greedy variance reduction), first among the
  candidates EE2 can reach.
* :func:`fit_surface` — the GPIS of every contact and free point so far.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from heftkit.behaviour.robot import GuardedMove
from heftkit.behaviour.trial import Trial
from heftkit.errors import (
    CollisionError,
    HeftkitError,
    InsufficientDataError,
    KernelRangeError,
    ReachLimitError,
)
from heftkit.estimation import PayloadEstimate
from heftkit.shape import GPIS, MeshConfig, NextTouchConfig, extract_mesh, next_touches

__all__ = [
    "MIN_LIFT_COS",
    "PUSH_UP_CONE_DEG",
    "fit_surface",
    "guarded_touch",
    "informative_shape_probe",
    "initial_shape_probes",
]

Array = NDArray[np.float64]

#: Half-width of the COM box a column from below is lowered by when the COM's height is
#: unobserved, in standard deviations.
_COM_SIGMAS = 3.0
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
#: Spacing of the columns from below tried beside the first aims when all of them missed,
#: m: under the diameter of the thinnest member a column must not pass beside (a
#: hand-truck's 24 mm cross bars, a truss's 20 mm diagonals), so a member crossing the row
#: of columns is met by one of them.
_BESIDE_M = 0.015
#: Columns tried on each side of each of the first aims, at ``k · _BESIDE_M``, k = 1 … this.
_BESIDE_STEPS = 2
#: Initial probes start at most this share of the guarded-move limit from their aim.
_START_SHARE = 0.9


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


def _beside_targets(trial: Trial, est: PayloadEstimate) -> list[Array]:
    """Aims (EE1, m) beside the first ``_FIRST_BELOW`` balancing places
    (:func:`_below_targets`), at ``±k · _BESIDE_M`` (k = 1 … ``_BESIDE_STEPS``) across
    the vertical plane through the hand and the COM; the place under the COM first.

    A frame held by one of its members (a hand-truck by its top bar) hangs with its
    members near the vertical plane through the hand and its COM, which is where the
    first columns are aimed; but the COM lies off the frame by what hangs off it (a nose
    plate, wheels), and a slip tilts the frame too: the columns then passed 16–33 mm beside
    the truck's 24 mm cross bars (hand_truck grasp 1 after its injected slip: all twelve
    touches free). A row of columns across that plane, closer than a member's diameter,
    meets a member that crosses it. None when the COM lies on the hand's vertical (within
    ``_SAME_DIRECTION_M``): there is no such plane (a stanchion held by its cap: the rows
    met the post and the base's rim instead)."""
    g = trial.gravity_ee1()
    up = -g / np.linalg.norm(g)
    c = np.asarray(est.com_m, dtype=float)
    c_h = c - float(c @ up) * up
    r = float(np.linalg.norm(c_h))
    if r <= _SAME_DIRECTION_M:
        return []
    first = _below_targets(trial, est)[:_FIRST_BELOW]
    side = np.cross(up, c_h / r)
    side /= np.linalg.norm(side)
    steps = [s * k * _BESIDE_M for k in range(1, _BESIDE_STEPS + 1) for s in (1.0, -1.0)]
    # the first places are 2 c_h, 1.5 c_h, c_h: the one under the COM first
    return [aim + d * side for aim in first[::-1] for d in steps]


def _column_touch(trial: Trial, start: Array, up: Array, travel: float) -> GuardedMove | None:
    """A touch straight up from ``start`` (3,) (EE1, m), the lowest start EE2 reaches on its
    column (:func:`_column_move`); a start inside the object is moved ``standoff_m`` *up*
    once (there is no room below it: the object's lowest part lies at the bottom of the
    arm's reach, and an underside to push on may lie above it — a hand-truck's nose plate
    under its cross bars); None if refused."""
    if trial.touches >= trial.config.max_touches:
        return None
    try:
        return trial.guarded(start, up, travel)
    except CollisionError as exc:
        trial.emit("touch_collision", start_m=start, error=str(exc))
    except ReachLimitError as exc:
        trial.emit("touch_refused", start_m=start, error=str(exc))
        return None
    rise = trial.config.standoff_m
    if travel - rise < _MIN_COLUMN_M:
        return None
    start = start + rise * up
    if not trial.robot.reachable(start[None])[0] or trial.touches >= trial.config.max_touches:
        return None
    try:
        return trial.guarded(start, up, travel - rise)
    except (CollisionError, ReachLimitError) as exc:
        trial.emit("touch_refused", start_m=start, error=str(exc))
        return None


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
    # Beside the first aims, across the vertical plane through the hand and the COM: only
    # while no touch from below has met the object, and with the COM's height known (else
    # the aims are no nearer the object than the lower columns that come next: truss
    # grasp 1 on seed 0, after a grip slip, spent its touches on the rows).
    beside = [] if low else [(up, c, 0.0) for c in _beside_targets(trial, est)]
    # Under the balancing places first, then toward the COM, then beside the first columns,
    # then (COM height unknown) lower under the balancing places, then the rest from below
    # (around the balancing places, a ring around the hand), then around the COM.
    plan: list[tuple[Array, Array, float | None]] = [*below[:_FIRST_BELOW], *toward, *beside]
    plan += [*low[:_FIRST_BELOW], *below[_FIRST_BELOW:], *around, *low[_FIRST_BELOW:]]
    n_beside = {id(entry) for entry in beside}
    # Aims that met the object, from below and from the side apart: a side touch that met
    # the object says nothing of an underside to push on (truss grasp 4: the side touch
    # toward the COM met a member, and the columns from below 0.12 m from the COM were
    # skipped or not by rounding, the trial then ended out_of_reach).
    met: dict[bool, list[Array]] = {True: [], False: []}
    for entry in plan:
        u, c, extra = entry
        if len(trial.contacts) >= cfg.initial_probes or trial.touches >= cfg.max_touches:
            break
        if id(entry) in n_beside and met[True]:
            continue  # the rows beside the first columns are for when all of them missed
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
        if extra is not None:
            move = _column_touch(trial, start, u, travel)
        else:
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
