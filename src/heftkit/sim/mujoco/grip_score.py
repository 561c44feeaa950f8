"""How well one pinch grip holds: a candidate of the grip search (:mod:`.grip`) scored on
the object's solid (``SimObject.contains``) by sampling lines along the jaw axis:

* through a grid over each pad: where the closed jaw's plane meets the solid (contacts);
* through the fingers' plates between the pads and the palm: no solid past the jaw planes;
* in the palm and the wrist behind it: no solid at all;
* the open jaws start in free space.

A candidate's quality is the widest patch of contacts it grips on both jaws (grip moment).
Object frame throughout; the hand frame has z along the approach and x along the jaw axis
(``scene`` docstring).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product

import numpy as np
from numpy.typing import NDArray

from heftkit.sim.mujoco.hands import (
    FINGER_INNER_END_M,
    HAND_PAD_DEPTH_M,
    JAW_HALF_OPEN_M,
    PAD_COLS,
    PAD_HALF_LENGTH_M,
    PAD_HALF_WIDTH_M,
    PAD_ROWS,
    PALM_HALF_M,
    Groove,
)
from heftkit.sim.objects import SimObject

__all__ = ["JAW_CLEARANCE_M"]

Array = NDArray[np.float64]

#: Sampling step along the jaw axis, m.
_STEP_M = 0.002
#: Clearance each jaw keeps from the object before closing, m.
JAW_CLEARANCE_M = 0.005
#: A pad sample counts as a contact when the solid reaches this close to the jaw plane, m.
_CONTACT_TOL_M = 0.003
#: Solid allowed past a jaw plane behind the pads (the finger plate sits behind the pad
#: spheres), m.
_FINGER_TOL_M = 0.006
#: Samples per pad (along the approach, across it): the pad's spheres.
_PAD_GRID = (PAD_ROWS, PAD_COLS)
#: Samples of the palm and wrist volume (hand frame, m): the palm box grown by this margin
#: and the wrist cylinder behind it (radius, length).
_PALM_MARGIN_M = 0.005
_WRIST_RADIUS_M = 0.05
_WRIST_LENGTH_M = 0.15
#: Fewest contact samples on each pad for a grip.
_MIN_CONTACTS = 2


@dataclass(frozen=True)
class _Candidate:
    score: float
    R_object_hand: Array
    origin: Array
    thickness: float
    contacts: int
    groove: Groove | None = None


def _evaluate(
    obj: SimObject,
    j: Array,
    h: Array,
    centre: Array,
    grid: tuple[int, int] = _PAD_GRID,
) -> _Candidate | None:
    """Score the grip with jaw axis ``j``, approach ``h`` and pad centre near ``centre``,
    sampling each pad on ``grid`` (rows along the approach, columns across; default the
    3 × 3 pads)."""
    y = np.cross(h, j)
    reach = JAW_HALF_OPEN_M + 0.03
    t = np.arange(-reach, reach + 1e-9, _STEP_M)
    nu, nv = grid
    pu = np.linspace(-PAD_HALF_LENGTH_M, PAD_HALF_LENGTH_M, nu)
    pv = np.linspace(-PAD_HALF_WIDTH_M, PAD_HALF_WIDTH_M, nv)
    pad_uv = np.array(list(product(pu, pv)))
    finger_u = np.linspace(FINGER_INNER_END_M - HAND_PAD_DEPTH_M, -PAD_HALF_LENGTH_M, 3)
    finger_uv = np.array(list(product(finger_u, pv)))
    uv = np.vstack([pad_uv, finger_uv])

    def solid(c: Array) -> NDArray[np.bool_]:
        base = c + uv[:, :1] * h + uv[:, 1:] * y  # (s, 3)
        pts = base[:, None, :] + t[None, :, None] * j  # (s, n, 3)
        inside: NDArray[np.bool_] = obj.contains(pts.reshape(-1, 3)).reshape(len(uv), len(t))
        return inside

    zero = len(t) // 2
    # Re-centre on the section at the pad centre (a cheap first test: one line).
    row = obj.contains(centre + t[:, None] * j)
    if not row[zero]:
        return None
    lo = zero
    while lo > 0 and row[lo - 1]:
        lo -= 1
    hi = zero
    while hi < len(t) - 1 and row[hi + 1]:
        hi += 1
    mid = 0.5 * (t[lo] + t[hi])
    centre = centre + mid * j
    mask = solid(centre)
    half = JAW_HALF_OPEN_M - JAW_CLEARANCE_M
    window = np.abs(t) <= half
    outside = (np.abs(t) > half) & (np.abs(t) <= JAW_HALF_OPEN_M + 0.02)
    if mask[:, outside].any():
        return None  # the open jaws or fingers would start inside the object
    pad = mask[: len(pad_uv)] & window
    if not pad.any():
        return None
    t_a = max(float(t[row_mask].max()) for row_mask in pad if row_mask.any())
    t_b = max(float(-t[row_mask].min()) for row_mask in pad if row_mask.any())
    finger = mask[len(pad_uv) :] & window
    if finger.any():
        ft = t[np.nonzero(finger)[1]]
        if ft.max() > t_a + _FINGER_TOL_M or -ft.min() > t_b + _FINGER_TOL_M:
            return None
    hits_a = [r.any() and t[r].max() >= t_a - _CONTACT_TOL_M for r in pad]
    hits_b = [r.any() and -t[r].min() >= t_b - _CONTACT_TOL_M for r in pad]
    if sum(hits_a) < _MIN_CONTACTS or sum(hits_b) < _MIN_CONTACTS:
        return None
    thickness = t_a + t_b
    if thickness > 2 * half:
        return None
    centre = centre + 0.5 * (t_a - t_b) * j
    origin = centre - HAND_PAD_DEPTH_M * h
    # Palm and wrist must be free.
    R = np.column_stack([j, y, h])
    ph = np.asarray(PALM_HALF_M) + _PALM_MARGIN_M
    palm = np.array(
        list(
            product(
                np.linspace(-ph[0], ph[0], 5),
                np.linspace(-ph[1], ph[1], 5),
                np.linspace(0.0, 2 * ph[2], 3),
            )
        )
    )
    ang = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    wz = np.linspace(-_WRIST_LENGTH_M, 0.0, 6)
    wrist = np.array(
        [(_WRIST_RADIUS_M * np.cos(a), _WRIST_RADIUS_M * np.sin(a), z) for a in ang for z in wz]
        + [(0.0, 0.0, z) for z in wz]
    )
    if obj.contains(origin + np.vstack([palm, wrist]) @ R.T).any():
        return None
    radius = np.linalg.norm(pad_uv, axis=1) + 0.01
    q_max = float(radius.sum())
    quality = min(float(radius[hits_a].sum()), float(radius[hits_b].sum())) / q_max
    return _Candidate(quality, R, origin, thickness, int(sum(hits_a) + sum(hits_b)))
