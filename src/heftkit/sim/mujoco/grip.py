"""Where the two-jaw hand closes on an object at an operator grasp: a pinch-grip search.

An operator grasp is a surface point and an approach direction. A parallel-jaw hand can
only pinch a section that is thinner than its opening, so the search tries jaw axes and
hand approaches from a small set of directions (the object frame's axes, the axes of the
primitives near the point, the operator's approach and the grasp frame's axes), and pad
centres slid along the approach near the point. Each candidate is scored on the object's
solid (``SimObject.contains``; :mod:`.grip_score`) by sampling lines along the jaw axis:

* through a grid over each pad: where the closed jaw's plane meets the solid (contacts);
* through the fingers' plates between the pads and the palm: no solid past the jaw planes;
* in the palm and the wrist behind it: no solid at all;
* the open jaws start in free space.

The best candidate grips the widest patch of contacts on both jaws (grip moment), close to
the operator's point and approach. Round members (cylinders up to
``scene.MAX_GROOVE_RADIUS_M``) are also tried with the pad centres on the rod's axis and
the rod along the hand's approach or across it: such a grip gets grooved pads
(``scene.Groove``) that wrap the rod, and counts as a full patch. A kept grip whose
contact on the fine pad grid (``scene.FINE_PAD_ROWS`` × ``FINE_PAD_COLS``) covers at most
:data:`LINE_PATCH_SHARE` of the pads, on one part, is a *line grip* (a rod or tube across
the pads): the scene gives it fine pads (``MujocoConfig.fine_pads``). The search itself
samples the 3 × 3 pads, so the ranking of grips does not depend on it. Object frame
throughout; the hand frame has z along the approach and x along the jaw axis (``scene``
docstring).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit.errors import ConfigError
from heftkit.sim.mujoco.grip_score import (
    _STEP_M,
    JAW_CLEARANCE_M,
    _Candidate,
    _evaluate,
)
from heftkit.sim.mujoco.hands import (
    FINE_PAD_COLS,
    FINE_PAD_ROWS,
    GROOVE_HALF_LENGTH_M,
    HAND_PAD_DEPTH_M,
    JAW_HALF_OPEN_M,
    MAX_GROOVE_RADIUS_M,
    PAD_COLS,
    PAD_HALF_LENGTH_M,
    PAD_HALF_WIDTH_M,
    PAD_ROWS,
    Groove,
)
from heftkit.sim.objects import CylinderPart, SimObject
from heftkit.spatial import Transform

__all__ = ["LINE_PATCH_SHARE", "HandGrasp", "hand_grasp", "hand_grasps", "object_grasps"]

Array = NDArray[np.float64]

#: Pad-centre offsets along the approach from the operator point tried, m.
_OFFSETS_M = tuple(np.round(np.arange(-0.10, 0.101, 0.02), 3))
#: Pad-centre offsets across the approach (along the pad's width) tried, m.
_LATERAL_M = (0.0, 0.03, -0.03)
#: How far the point is pushed into the object before searching, m.
_INSET_M = 0.003
#: A grip is a line grip when the fine grid's samples touching the object, both pads
#: together, are at most this share of all of them (a rod across the pads: 10-30 of 70; a
#: face: 40-70).
LINE_PATCH_SHARE = 0.5
#: Score weights: alignment of the hand's approach with the operator's, and distance of the
#: pad centre from the operator point (per m).
_ALIGN_WEIGHT = 0.15
_OFFSET_WEIGHT = 1.0
#: Approaches from below (hand z against the object's up axis beyond this cosine) are not
#: tried: the object stands on a support.
_FROM_BELOW_COS = 0.7
_PARALLEL_COS = 0.999
#: A rod grip needs the rod's axis this close to perpendicular to the jaw axis and this
#: close to parallel to the hand's approach or width (cosines).
_ROD_PERP_COS = 0.05
_ROD_ALIGN_COS = 0.995
#: A rod grip's section between the jaws must be the rod's diameter within this, m (else
#: another part lies in the jaws).
_ROD_SECTION_TOL_M = 0.003
#: Quality of a grooved rod grip (a flat grip's is its patch share in [0, 1]): the groove
#: wraps the rod, as good a hold as a full flat patch.
_GROOVE_QUALITY = 1.0
#: Two ranked grips count as the same seat (:func:`hand_grasps`) when their hand origins lie
#: closer than this (m) and their hand frames differ by less than this turn (rad).
_SAME_SEAT_M = 0.01
_SAME_SEAT_RAD = 0.2


@dataclass(frozen=True)
class HandGrasp:
    """An operator grasp as the EE1 hand's pose on the object."""

    T_object_sensor: Transform
    """EE1 sensor frame in the object frame at the grasp."""
    thickness_m: float
    """Object thickness between the jaws, m."""
    label: str
    """The grasp's label."""
    contacts: int = 0
    """Pad samples (of both pads) touching the object when the jaws close."""
    groove: Groove | None = None
    """Grooved pads for a rod grip (the rod's axis in the hand frame, its radius); None:
    flat pads."""
    line_grip: bool = False
    """The grip touches the object along a line (at most :data:`LINE_PATCH_SHARE` of the
    fine pad grid: a rod or tube across the pads); such a grip gets fine pads
    (``scene.SceneSpec.fine_pads``)."""

    @property
    def preshape_m(self) -> float:
        """Slide travel of each jaw from fully open to the pre-grasp opening, m."""
        depth = self.groove.depth_m if self.groove is not None else 0.0
        return max(JAW_HALF_OPEN_M - 0.5 * self.thickness_m - JAW_CLEARANCE_M - depth, 0.0)


def object_grasps(obj: SimObject) -> list[tuple[Array, Array, str]]:
    """(point (3,), approach (3,), label) of each operator grasp of ``obj`` (object frame):
    its ``grasps`` when it has them, else the single catalogue grasp."""
    grasps = getattr(obj, "grasps", ())
    if grasps:
        return [(np.asarray(g.point_m), np.asarray(g.approach), str(g.label)) for g in grasps]
    return [(obj.grasp_point_m, -obj.grasp_normal, "catalogue grasp")]


def _unit(v: Array) -> Array:
    out: Array = np.asarray(v, dtype=float) / float(np.linalg.norm(v))
    return out


def _directions(obj: SimObject, point: Array, approach: Array) -> list[Array]:
    """Candidate directions (unit (3,), one per line): object axes, axes of the cylinders
    near the point, the approach and the grasp frame's axes."""
    cands = [np.eye(3)[i] for i in range(3)] + [approach]
    up = np.array([0.0, 0.0, 1.0]) if abs(approach[2]) < _PARALLEL_COS else np.eye(3)[0]
    x = _unit(up - (up @ approach) * approach)
    cands += [x, np.cross(approach, x)]
    for part in obj.parts:
        if isinstance(part, CylinderPart):
            a, b = np.asarray(part.start_m, float), np.asarray(part.end_m, float)
            axis = _unit(b - a)
            w = point - a
            radial = w - (w @ axis) * axis
            if (
                np.linalg.norm(radial) < part.radius_m + 0.03
                and -0.03 < w @ axis < (b - a) @ axis + 0.03
            ):
                cands.append(axis)
                perp = np.cross(axis, approach)
                if np.linalg.norm(perp) > 1e-6:
                    cands += [_unit(perp), _unit(np.cross(perp, axis))]
    out: list[Array] = []
    for c in cands:
        c = _unit(c)
        if all(abs(c @ o) < _PARALLEL_COS for o in out):
            out.append(c)
    return out


def _rods_near(obj: SimObject, point: Array) -> list[CylinderPart]:
    """The cylinders of ``obj`` thin enough for a grooved pad passing within reach of the
    operator point (3,) (object frame)."""
    out = []
    for part in obj.parts:
        if isinstance(part, CylinderPart) and part.radius_m <= MAX_GROOVE_RADIUS_M:
            a, b = np.asarray(part.start_m, float), np.asarray(part.end_m, float)
            axis = _unit(b - a)
            w = point - a
            along = float(w @ axis)
            radial = float(np.linalg.norm(w - along * axis))
            reach = max(abs(o) for o in _OFFSETS_M) + part.radius_m
            if radial < reach and -reach < along < float((b - a) @ axis) + reach:
                out.append(part)
    return out


def _rod_centre(
    rod: CylinderPart, j: Array, h: Array, centre: Array
) -> tuple[Array, Groove] | None:
    """Where the pads of a grooved grip of ``rod`` (jaw axis ``j``, approach ``h``) sit:
    the point (3,) of the rod's axis nearest ``centre`` (3,), kept a pad length inside
    its ends, and the groove; None when the rod does not lie across the jaws along the
    hand's approach or width."""
    a, b = np.asarray(rod.start_m, float), np.asarray(rod.end_m, float)
    length = float(np.linalg.norm(b - a))
    axis = (b - a) / length
    y = np.cross(h, j)
    if abs(axis @ j) > _ROD_PERP_COS:
        return None
    if abs(axis @ h) >= _ROD_ALIGN_COS:
        groove_axis = "z"
    elif abs(axis @ y) >= _ROD_ALIGN_COS:
        groove_axis = "y"
    else:
        return None
    half = GROOVE_HALF_LENGTH_M
    if length < 2 * half:
        return None
    s = float(np.clip((centre - a) @ axis, half, length - half))
    return a + s * axis, Groove(groove_axis, rod.radius_m)


def _rod_candidate(
    obj: SimObject, j: Array, h: Array, centre: Array, groove: Groove
) -> _Candidate | None:
    """The grooved grip with the pads at ``centre`` (3,) on a rod's axis, or None when it
    fails :func:`_evaluate`'s checks or another part lies in the jaws."""
    cand = _evaluate(obj, j, h, centre)
    if cand is None or abs(cand.thickness - 2 * groove.radius_m) > _ROD_SECTION_TOL_M:
        return None
    return _Candidate(
        _GROOVE_QUALITY,
        cand.R_object_hand,
        cand.origin,
        2 * groove.radius_m,
        cand.contacts,
        groove,
    )


def hand_grasp(obj: SimObject, index: int, *, grooves: bool = False) -> HandGrasp:
    """The EE1 hand's pose for grasp ``index`` of ``obj``: the best pinch grip near the
    operator's grasp point (module docstring); with ``grooves`` (default False, as
    ``MujocoConfig.grooved_pads``) round members are also tried with grooved pads.

    Raises
    ------
    ConfigError
        If the index is out of range, or no pinch grip near the point fits the hand.
    """
    return hand_grasps(obj, index, grooves=grooves)[0]


def hand_grasps(
    obj: SimObject, index: int, *, grooves: bool = False, count: int = 1
) -> list[HandGrasp]:
    """Up to ``count`` (>= 1) pinch grips for grasp ``index`` of ``obj``, best first
    (:func:`hand_grasp` is the first), each a different seat of the hand: a grip whose hand
    origin lies within :data:`_SAME_SEAT_M` of a better one's and whose frame is turned less
    than :data:`_SAME_SEAT_RAD` from it is left out. The robot re-seats on the next one when
    a grip fails its set-up check (``MujocoConfig.reseat_grips``).

    Raises
    ------
    ConfigError
        If the index or ``count`` is out of range, or no pinch grip near the point fits the
        hand.
    """
    if count < 1:
        raise ConfigError(f"count must be >= 1, got {count}")
    grasps = object_grasps(obj)
    if not 0 <= index < len(grasps):
        raise ConfigError(f"grasp index must be in [0, {len(grasps) - 1}], got {index}")
    point, approach, label = grasps[index]
    approach = _unit(approach)
    base = point + _INSET_M * approach
    dirs = _directions(obj, point, approach)
    rods = _rods_near(obj, point) if grooves else []
    scored: list[tuple[float, _Candidate]] = []
    for j in dirs:
        hs: list[Array] = []
        for d in [*dirs, approach]:
            p = d - (d @ j) * j
            if np.linalg.norm(p) < 1e-6:
                continue
            for h in (_unit(p), -_unit(p)):
                if h[2] > _FROM_BELOW_COS:
                    continue
                if all(h @ o < _PARALLEL_COS for o in hs):
                    hs.append(h)
        for h in hs:
            y = np.cross(h, j)
            seen: set[tuple[float, ...]] = set()
            for s, w in product(_OFFSETS_M, _LATERAL_M):
                centre = base + s * h + w * y
                found = [_evaluate(obj, j, h, centre)]
                for rod in rods:
                    on_rod = _rod_centre(rod, j, h, centre)
                    if on_rod is None:
                        continue
                    key = tuple(np.round(on_rod[0], 3).tolist())
                    if key not in seen:
                        seen.add(key)
                        found.append(_rod_candidate(obj, j, h, *on_rod))
                for cand in found:
                    if cand is None:
                        continue
                    # distance of the grip from the operator's point, along and across
                    d = cand.origin + HAND_PAD_DEPTH_M * h - base
                    penalty = _OFFSET_WEIGHT * (abs(float(d @ h)) + abs(float(d @ y)))
                    score = cand.score + _ALIGN_WEIGHT * float(h @ approach) - penalty
                    scored.append((score, cand))
    if not scored:
        raise ConfigError(
            f"{obj.name} grasp {index} ({label}): no pinch grip near the grasp point fits the "
            f"hand (opening {2 * (JAW_HALF_OPEN_M - JAW_CLEARANCE_M):.3f} m)"
        )
    kept: list[_Candidate] = []
    # stable sort: among equal scores the first found wins, as before
    for _, cand in sorted(scored, key=lambda sc: -sc[0]):
        if len(kept) == count:
            break
        if any(_same_seat(cand, k) for k in kept):
            continue
        kept.append(cand)
    return [
        HandGrasp(
            Transform(Rotation.from_matrix(c.R_object_hand), c.origin),
            c.thickness,
            label,
            c.contacts,
            c.groove,
            c.groove is None and _is_line_grip(obj, c),
        )
        for c in kept
    ]


def _is_line_grip(obj: SimObject, cand: _Candidate) -> bool:
    """Whether the flat grip ``cand`` touches ``obj`` along a line that fine pads can take:
    at most :data:`LINE_PATCH_SHARE` of the fine pad grid's samples on the object, all of
    one part (:func:`_parts_between_fine_pads`; where the fine grid's samples fail
    :func:`_evaluate`'s checks, at most that share of the searched 3 × 3 samples). Fine
    pads among several parts — a truss's diagonals at a node beside the chord — put
    spheres between those parts: they hook the object by shape, and a weakened grip no
    longer slips (truss g2, docs/benchmarks.md, MuJoCo, session 7)."""
    R = cand.R_object_hand
    j, h = R[:, 0], R[:, 2]
    centre = cand.origin + HAND_PAD_DEPTH_M * h
    fine = _evaluate(obj, j, h, centre, (FINE_PAD_ROWS, FINE_PAD_COLS))
    if fine is None:
        return cand.contacts <= LINE_PATCH_SHARE * 2 * PAD_ROWS * PAD_COLS
    if _parts_between_fine_pads(obj, j, h, centre) > 1:
        return False
    return fine.contacts <= LINE_PATCH_SHARE * 2 * FINE_PAD_ROWS * FINE_PAD_COLS


def _parts_between_fine_pads(obj: SimObject, j: Array, h: Array, centre: Array) -> int:
    """How many of ``obj``'s parts the fine pads' sample lines (along the jaw axis ``j``,
    within the open jaws, approach ``h``, pad centre ``centre`` (3,)) pass through."""
    y = np.cross(h, j)
    half = JAW_HALF_OPEN_M
    t = np.arange(-half, half + 1e-9, _STEP_M)
    pu = np.linspace(-PAD_HALF_LENGTH_M, PAD_HALF_LENGTH_M, FINE_PAD_ROWS)
    pv = np.linspace(-PAD_HALF_WIDTH_M, PAD_HALF_WIDTH_M, FINE_PAD_COLS)
    uv = np.array(list(product(pu, pv)))
    base = centre + uv[:, :1] * h + uv[:, 1:] * y
    pts = (base[:, None, :] + t[None, :, None] * j).reshape(-1, 3)
    return sum(bool(part.contains(pts).any()) for part in obj.parts)


def _same_seat(a: _Candidate, b: _Candidate) -> bool:
    """Whether two grips seat the hand at (nearly) the same pose."""
    near = float(np.linalg.norm(a.origin - b.origin)) < _SAME_SEAT_M
    turn = Rotation.from_matrix(a.R_object_hand.T @ b.R_object_hand).magnitude()
    return near and float(turn) < _SAME_SEAT_RAD
