"""Touches of the second hand: a guarded move retried once from farther out, and the
columns straight up from below the shape probes make (:mod:`heftkit.behaviour.shape_probes`).

* :func:`guarded_touch` — a guarded move; a start found inside the object is moved out once.
* :func:`column_move` / :func:`column_touch` — a touch straight up through an aim from the
  lowest start EE2 reaches; a start inside the object restarts higher once.
* :func:`refine_from_below`, :func:`under_side_contact`, :func:`deeper_column` — more
  columns beside a contact whose push would not be straight up, under a contact met from
  the side, and beside a contact at the bottom of the arm's reach.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from heftkit.behaviour.robot import GuardedMove
from heftkit.behaviour.trial import Trial
from heftkit.errors import CollisionError, ReachLimitError

__all__ = [
    "PUSH_UP_CONE_DEG",
    "SAME_DIRECTION_M",
    "column_move",
    "column_touch",
    "deeper_column",
    "guarded_touch",
    "passes_hand",
    "refine_from_below",
    "under_side_contact",
]

Array = NDArray[np.float64]

#: Factor a start found inside the object is moved out by (once).
_RETRY_FACTOR = 1.5
#: Paths of touches must keep this far from the holding hand (EE1's origin), m.
_HAND_CLEARANCE_M = 0.15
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
#: A COM closer than this to the vertical through the hand has no horizontal direction, m.
SAME_DIRECTION_M = 0.01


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


def passes_hand(start: Array, u: Array, distance: float) -> bool:
    """Whether the straight path from ``start`` along ``u`` comes within the holding
    hand's clearance of EE1's origin."""
    s = float(np.clip(-start @ u, 0.0, distance))
    return float(np.linalg.norm(start + s * u)) < _HAND_CLEARANCE_M


def column_touch(trial: Trial, start: Array, up: Array, travel: float) -> GuardedMove | None:
    """A touch straight up from ``start`` (3,) (EE1, m), the lowest start EE2 reaches on its
    column (:func:`column_move`); a start inside the object is moved ``standoff_m`` *up*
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


def column_move(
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


def under_side_contact(
    trial: Trial, move: GuardedMove, up: Array, back: float, distance: float, com: Array
) -> Array | None:
    """While no touch from below has met the object and the COM's height is known (the columns
    were aimed at it and passed by; with the height unknown the lower columns come next
    instead — a post met from the side after a slip was then touched along its flank,
    stanchion grasp 1): one from below under a contact met from the side, ``_REFINE_M ·
    n_h`` inward of it (n_h the outward normal's horizontal part: a member's axis lies
    about that far in), starting at least ``standoff_m`` below it, then refined
    (:func:`refine_from_below`). The object is surely there, and its underside is
    below: a frame or lattice whose COM lies in air (truss grasp 4) let every aimed
    column pass between its members. Returns the column's aim (3,), EE1, m, when it met
    the object, else None."""
    normal = move.normal
    if normal is None or trial.touches >= trial.config.max_touches:
        return None
    n_h = normal - float(normal @ up) * up
    aim = move.end_m - _REFINE_M * n_h
    column = column_move(trial, aim, up, back, -trial.config.standoff_m, distance)
    if column is None:
        trial.emit("probe_skipped", aim_m=aim, direction=up, reason="no_column")
        return None
    trial.emit("under_side_contact", contact_m=move.end_m, start_m=column[0])
    below = guarded_touch(trial, column[0], up, column[1])
    if below is None or not below.contact:
        return None
    refine_from_below(trial, below, up, back, distance, com)
    return aim


def refine_from_below(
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
    (:func:`deeper_column`)."""
    standoff = trial.config.standoff_m
    for _ in range(_MAX_REFINES):
        normal = move.normal
        if normal is None or trial.touches >= trial.config.max_touches:
            return
        approach = move.end_m - standoff * up
        if not trial.robot.reachable(approach[None])[0]:
            # No room below to come at it: beside it, where the arm reaches deeper.
            column = deeper_column(trial, move.end_m, up, back, distance, com)
        elif float(-normal @ up) < np.cos(np.deg2rad(PUSH_UP_CONE_DEG)):
            n_h = normal - float(normal @ up) * up
            if float(np.linalg.norm(n_h)) < SAME_DIRECTION_M:
                return
            column = column_move(trial, move.end_m - _REFINE_M * n_h, up, back, back, distance)
        else:
            return  # pushed straight up here, from a reachable approach
        if column is None:
            return
        trial.emit("refine_touch", contact_m=move.end_m, start_m=column[0])
        nxt = guarded_touch(trial, column[0], up, column[1])
        if nxt is None or not nxt.contact:
            return
        move = nxt


def deeper_column(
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
    lowest = float(contact @ up) - trial.config.standoff_m + SAME_DIRECTION_M / 10
    best: tuple[Array, float] | None = None
    nearest = np.inf
    for k in range(1, _REFINE_RINGS + 1):
        for a in angles:
            aim = contact + k * _REFINE_SIDE_M * (np.cos(a) * h1 + np.sin(a) * h2)
            column = column_move(trial, aim, up, back, back, distance)
            if column is None or float(column[0] @ up) > lowest:
                continue
            off = aim - com
            gap = float(np.linalg.norm(off - float(off @ up) * up))
            if gap < nearest:
                best, nearest = column, gap
    return best
