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

import dataclasses

import numpy as np
from numpy.typing import NDArray

from heftkit.behaviour.columns import (
    PUSH_UP_CONE_DEG,
    SAME_DIRECTION_M,
    column_move,
    column_touch,
    guarded_touch,
    passes_hand,
    refine_from_below,
    under_side_contact,
)
from heftkit.behaviour.trial import Trial
from heftkit.errors import HeftkitError, InsufficientDataError, KernelRangeError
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
#: Initial probes aim at these multiples of the COM estimate (EE1 frame), in turn.
_AIM_FRACTIONS = (1.0, 0.5)
#: ...and then points this far to either side of the COM across the approach, m.
_AIM_OFFSET_M = 0.12
#: An initial probe is skipped when one of its kind (from below, or from the side) already
#: met the object at an aim nearer than this, m: under the aims' spacing
#: (``_AIM_OFFSET_M``), so a neighbour at exactly that spacing is a place of its own (at
#: ``< _AIM_OFFSET_M`` it was skipped or not by floating-point rounding).
_MET_NEAR_M = 0.5 * _AIM_OFFSET_M
#: Touches from below tried before the ones toward the COM from the side.
_FIRST_BELOW = 3
#: Radius of the ring of touches from below around the holding hand, at least, m.
_RING_M = 0.2
#: Least cosine between a contact's inward normal and up for a push there to lift (the
#: support only pushes where it does; touches from below refine steeper contacts).
MIN_LIFT_COS = 0.5
#: Spacing of the columns from below tried beside the first aims when all of them missed,
#: m: under the diameter of the thinnest member a column must not pass beside (a
#: hand-truck's 24 mm cross bars, a truss's 20 mm diagonals), so a member crossing the row
#: of columns is met by one of them.
_BESIDE_M = 0.015
#: Columns tried on each side of each of the first aims, at ``k · _BESIDE_M``, k = 1 … this.
_BESIDE_STEPS = 2
#: Initial probes start at most this share of the guarded-move limit from their aim.
_START_SHARE = 0.9
#: How far a slip the watch caught is taken to have moved the COM in the hand, m (the
#: robot stops a slip within centimetres): the spread added to the COM estimate from
#: before the slip where it fixes the height of the one-pose estimate after it, and the
#: height's standard deviation the aims then take.
_SLIP_SHIFT_M = 0.03
#: ... done only when that height is pinned to within this standard deviation, m (the
#: line of the one-pose estimate crosses the COM's place before the slip, or the one
#: before the slip was known along it).
_SLIP_HEIGHT_MAX_STD_M = 0.1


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
    if r > SAME_DIRECTION_M:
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
    ``SAME_DIRECTION_M``): there is no such plane (a stanchion held by its cap: the rows
    met the post and the base's rim instead)."""
    g = trial.gravity_ee1()
    up = -g / np.linalg.norm(g)
    c = np.asarray(est.com_m, dtype=float)
    c_h = c - float(c @ up) * up
    r = float(np.linalg.norm(c_h))
    if r <= SAME_DIRECTION_M:
        return []
    first = _below_targets(trial, est)[:_FIRST_BELOW]
    side = np.cross(up, c_h / r)
    side /= np.linalg.norm(side)
    steps = [s * k * _BESIDE_M for k in range(1, _BESIDE_STEPS + 1) for s in (1.0, -1.0)]
    # the first places are 2 c_h, 1.5 c_h, c_h: the one under the COM first
    return [aim + d * side for aim in first[::-1] for d in steps]


def _aim_after_slip(trial: Trial, est: PayloadEstimate) -> PayloadEstimate:
    """The estimate the initial probes aim with: ``est`` itself, or, after a slip whose
    one-pose estimate leaves the COM's height unknown (σ along gravity above
    ``_AIM_OFFSET_M / _COM_SIGMAS``), ``est`` with its COM moved along gravity to the
    point of that line nearest (Mahalanobis) the COM estimated before the slip
    (:attr:`Trial.com_before_slip`, its covariance plus ``_SLIP_SHIFT_M``² per axis) and
    the height's variance ``_SLIP_SHIFT_M``², when that point is pinned within
    ``_SLIP_HEIGHT_MAX_STD_M``.

    A slip moves the object a little in the hand, so the COM before it lies near the
    line after it; with the height unknown the columns from below were aimed at the
    height of the hand (stanchion grasp 0, MuJoCo seed 0: after a slip in the 42° probe
    turn, with no admissible turn left, every touch aimed 0.36 m above the post's base
    met nothing, and the trial ran out of time)."""
    before = trial.com_before_slip
    if trial.slip_recoveries == 0 or before is None:
        return est
    g = trial.gravity_ee1()
    up = -g / np.linalg.norm(g)
    cov = np.asarray(est.com_cov_m2, dtype=float)
    var_up = max(float(up @ cov @ up), 0.0)
    if _COM_SIGMAS * np.sqrt(var_up) <= _AIM_OFFSET_M:
        return est
    com0, cov0 = before
    W = np.linalg.inv(np.asarray(cov0, dtype=float) + _SLIP_SHIFT_M**2 * np.eye(3))
    c = np.asarray(est.com_m, dtype=float)
    info = float(up @ W @ up)
    if info <= 0.0 or 1.0 / info > _SLIP_HEIGHT_MAX_STD_M**2:
        return est
    h = float(up @ W @ (np.asarray(com0, dtype=float) - c)) / info
    com = c + h * up
    aimed = cov + (_SLIP_SHIFT_M**2 - var_up) * np.outer(up, up)
    trial.emit("probe_aim_after_slip", com_m=com, height_shift_m=h, height_std_m=info**-0.5)
    return dataclasses.replace(est, com_m=com, com_cov_m2=aimed)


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
    est = _aim_after_slip(trial, est)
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
            column = column_move(trial, c, u, back + extra, back, distance)
            if column is None:
                trial.emit("probe_skipped", aim_m=c, direction=u, reason="no_column")
                continue
            start, travel = column
        else:
            start, travel = c - back * u, distance
            if passes_hand(start, u, travel) or not trial.robot.reachable(start[None])[0]:
                trial.emit("probe_skipped", aim_m=c, direction=u, reason="unreachable")
                continue
        if extra is not None:
            move = column_touch(trial, start, u, travel)
        else:
            move = guarded_touch(trial, start, u, travel)
        if move is not None and move.contact:
            met[from_below].append(c)
            if extra is not None:
                refine_from_below(trial, move, up, back, distance, est.com_m)
            elif not met[True] and not low:
                under = under_side_contact(trial, move, up, back, distance, est.com_m)
                if under is not None:
                    met[True].append(under)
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
        if not np.all(ok) or passes_hand(cand.start_m, cand.approach, 3.0 * cfg.standoff_m):
            continue
        trial.emit("shape_probe", point_m=cand.point_m, sigma_m=cand.sigma_m, rank=cand.rank)
        move = guarded_touch(trial, cand.start_m, cand.approach, 3.0 * cfg.standoff_m)
        if move is not None:
            return True
    return False
