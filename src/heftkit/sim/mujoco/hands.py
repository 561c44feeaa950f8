"""The two hands' MJCF: EE1's two-jaw friction hand (slide-jointed fingers whose pads
are grids of small spheres, flat, fine or grooved, :class:`Groove`) and EE2's rounded
support effector (a rod ending in a sphere). Frames: each hand's sensor site has z along
the hand's approach axis (out of the wrist); on EE1 x is the jaw (closing) axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from heftkit.errors import ConfigError
from heftkit.sim.mujoco.mjcf_text import fmt, inertial, robot_geom

__all__ = [
    "FINE_PAD_COLS",
    "FINE_PAD_ROWS",
    "FINGER_INNER_END_M",
    "GROOVE_ANGLES_RAD",
    "GROOVE_HALF_LENGTH_M",
    "GROOVE_LINES",
    "HAND_PAD_DEPTH_M",
    "JAW_HALF_OPEN_M",
    "MAX_GROOVE_RADIUS_M",
    "PAD_COLS",
    "PAD_HALF_LENGTH_M",
    "PAD_HALF_WIDTH_M",
    "PAD_ROWS",
    "PAD_SPHERE_RADIUS_M",
    "PALM_HALF_M",
    "TOOL_CENTER_M",
    "TOOL_RADIUS_M",
    "Groove",
    "gripper_hand",
    "pad_sphere_positions",
    "tool_hand",
]

# The EE1 hand, in its sensor frame (z out of the wrist, x the jaw axis).
#: Half sizes of the palm box (x jaw axis, y, z approach), m; it spans z in [0, 2 * z].
PALM_HALF_M = (0.05, 0.045, 0.02)
_PALM_MASS_KG = 0.6
_FINGER_LENGTH_M = 0.13
_FINGER_HALF_THICKNESS_M = 0.004
_FINGER_HALF_WIDTH_M = 0.035
_FINGER_MASS_KG = 0.15
#: Armature (reflected drive mass) of each jaw slide, kg: a heavy drive keeps the stiff
#: squeeze from chattering at the physics rate.
_FINGER_ARMATURE_KG = 10.0
#: Largest half opening of the jaws (the inner pad surface at qpos 0), m.
JAW_HALF_OPEN_M = 0.1
PAD_SPHERE_RADIUS_M = 0.005
#: Pad spheres along the approach (rows) and across it (columns).
PAD_ROWS = 3
PAD_COLS = 3
#: The same for fine pads (a line grip, ``SceneSpec.fine_pads``), over the same area. At
#: 11.7 mm × 14 mm spacing a rod or tube of 10-18 mm radius lying across the pad rests on a
#: line of spheres near their tops (normals within ~20° of the jaw axis) wherever it lies;
#: between the 35 mm rows of the 3 × 3 grid it sinks and touches only their flanks at
#: 40-55°, the rod pinches that crept out of place in the probe turns (docs/benchmarks.md,
#: MuJoCo, session 7). Not for every grip: a flat face touches every sphere, and 70 pad
#: contacts cost 6× the step time of 18 (pallet g0: 708 against 107 µs/step).
FINE_PAD_ROWS = 7
FINE_PAD_COLS = 5
#: Half length (along the approach) and half width of the pads' sphere grid, m.
PAD_HALF_LENGTH_M = 0.035
PAD_HALF_WIDTH_M = 0.028
#: Angles of a grooved pad's sphere lines around the rod, from the jaw axis, rad: the rod
#: sits against the two flanks at ±45° and the bottom of the groove (three contact lines a
#: pad, six around the rod; the wedge also blocks the rod tilting in the groove).
GROOVE_ANGLES_RAD = tuple(np.radians((-45.0, 0.0, 45.0)).tolist())
#: Half length of a grooved pad along the rod, m, and its sphere lines across it: longer
#: than a flat pad, since a rod's load about the jaw axis is carried by friction over the
#: pad's length alone (truss g1: 100 N·m about the jaw axis).
GROOVE_HALF_LENGTH_M = 0.045
GROOVE_LINES = 5
#: Largest rod radius a grooved pad is made for, m (a thicker member is pinched flat).
MAX_GROOVE_RADIUS_M = 0.03
#: Where the fingers leave the palm, along the approach from the EE1 sensor origin, m.
FINGER_INNER_END_M = 2 * PALM_HALF_M[2]
#: Depth of the pads' centre past the EE1 sensor origin along the approach, m.
HAND_PAD_DEPTH_M = 2 * PALM_HALF_M[2] + _FINGER_LENGTH_M - PAD_HALF_LENGTH_M - 0.005

# The EE2 support effector.
_ROD_LENGTH_M = 0.10
_ROD_RADIUS_M = 0.02
#: Radius of EE2's support sphere, m.
TOOL_RADIUS_M = 0.035
#: Distance of the support sphere's centre from the EE2 sensor origin along its z, m.
TOOL_CENTER_M = _ROD_LENGTH_M + TOOL_RADIUS_M
_TOOL_MASS_KG = 0.5


@dataclass(frozen=True)
class Groove:
    """A grooved pad pair for a rod: the rod's axis in the hand frame and its radius."""

    axis: str
    """The rod's direction in the EE1 hand frame: ``"z"`` (along the approach) or ``"y"``
    (across it); the jaws close along x."""
    radius_m: float
    """The rod's radius, m (the groove's arc has this radius plus the pad spheres')."""

    def __post_init__(self) -> None:
        if self.axis not in ("y", "z"):
            raise ConfigError(f"Groove.axis must be one of ('y', 'z'), got {self.axis!r}")
        if not 0.0 < self.radius_m <= MAX_GROOVE_RADIUS_M:
            raise ConfigError(
                f"Groove.radius_m must be in (0, {MAX_GROOVE_RADIUS_M}], got {self.radius_m}"
            )

    @property
    def depth_m(self) -> float:
        """How far the groove's outer sphere lines stand in front of its bottom line, m."""
        arc = self.radius_m + PAD_SPHERE_RADIUS_M
        return float(arc * (1.0 - np.cos(max(abs(a) for a in GROOVE_ANGLES_RAD))))


def pad_sphere_positions(groove: Groove | None, *, fine: bool = False) -> NDArray[np.float64]:
    """Centres (n, 3) of one pad's spheres in the finger frame of the +x jaw (x the inward
    depth: 0 for the flat pad's plane, negative toward the other jaw; y across, z along the
    approach from the pad centre), m. Flat: a grid over the pad (:data:`PAD_ROWS` ×
    :data:`PAD_COLS`, or with ``fine`` :data:`FINE_PAD_ROWS` × :data:`FINE_PAD_COLS`);
    grooved: lines along the rod on an arc around it (``Groove``; ``fine`` ignored)."""
    n_rows, n_cols = (FINE_PAD_ROWS, FINE_PAD_COLS) if fine else (PAD_ROWS, PAD_COLS)
    rows = np.linspace(-PAD_HALF_LENGTH_M, PAD_HALF_LENGTH_M, n_rows)
    cols = np.linspace(-PAD_HALF_WIDTH_M, PAD_HALF_WIDTH_M, n_cols)
    r = PAD_SPHERE_RADIUS_M
    if groove is None:
        return np.array([(r, y, z) for z in rows for y in cols])
    arc = groove.radius_m + r
    along = np.linspace(-GROOVE_HALF_LENGTH_M, GROOVE_HALF_LENGTH_M, GROOVE_LINES)
    out = []
    for a in GROOVE_ANGLES_RAD:
        depth, across = r - arc * (1.0 - np.cos(a)), arc * np.sin(a)
        for t in along:
            out.append((depth, t, across) if groove.axis == "y" else (depth, across, t))
    return np.array(out)


def gripper_hand(
    prefix: str,
    with_joints: bool,
    groove: Groove | None = None,
    *,
    fine: bool = False,
    jaw_damping_ns_per_m: float = 20000.0,
    pad_nub_height_m: float = 2 * PAD_SPHERE_RADIUS_M,
) -> str:
    ph = PALM_HALF_M
    lines = [
        inertial(_PALM_MASS_KG, (0, 0, ph[2]), (2e-3, 2e-3, 2e-3, 0, 0, 0)),
        robot_geom(f"{prefix}palm", f'type="box" pos="0 0 {ph[2]:.6g}" size="{fmt(ph)}"'),
    ]
    z0 = 2 * ph[2]
    pads = pad_sphere_positions(groove, fine=fine)
    pad_z = HAND_PAD_DEPTH_M
    for side, sign in (("a", 1.0), ("b", -1.0)):
        body = f"{prefix}finger_{side}"
        lines.append(f'<body name="{body}" pos="{sign * JAW_HALF_OPEN_M:.6g} 0 0">')
        if with_joints:
            lines.append(
                f'<joint name="{body}_slide" type="slide" axis="{-sign:.1f} 0 0" '
                f'range="0 {JAW_HALF_OPEN_M - 0.003:.6g}" limited="true" '
                f'damping="{jaw_damping_ns_per_m:.6g}" armature="{_FINGER_ARMATURE_KG}"/>'
            )
        lines.append(
            inertial(
                _FINGER_MASS_KG, (0, 0, z0 + 0.5 * _FINGER_LENGTH_M), (1e-4, 1e-4, 1e-5, 0, 0, 0)
            )
        )
        off = _FINGER_HALF_THICKNESS_M + 2 * PAD_SPHERE_RADIUS_M
        lines.append(
            robot_geom(
                f"{body}_g",
                f'type="box" pos="{sign * off:.6g} 0 {z0 + 0.5 * _FINGER_LENGTH_M:.6g}" '
                f'size="{_FINGER_HALF_THICKNESS_M} {_FINGER_HALF_WIDTH_M} '
                f'{0.5 * _FINGER_LENGTH_M:.6g}"',
            )
        )
        if groove is None and pad_nub_height_m < 2 * PAD_SPHERE_RADIUS_M:
            # the pad's flat backing: the spheres stand pad_nub_height_m proud of it
            back = 2 * PAD_SPHERE_RADIUS_M - pad_nub_height_m
            lines.append(
                f'<geom name="{body}_pad_backing" class="pad" type="box" '
                f'size="{0.5 * back:.6g} {_FINGER_HALF_WIDTH_M} '
                f'{PAD_HALF_LENGTH_M + PAD_SPHERE_RADIUS_M:.6g}" '
                f'pos="{sign * (pad_nub_height_m + 0.5 * back):.6g} 0 {pad_z:.6g}"/>'
            )
        for i, (x, y, z) in enumerate(pads):
            lines.append(
                f'<geom name="{body}_pad{i}" class="pad" type="sphere" '
                f'size="{PAD_SPHERE_RADIUS_M}" '
                f'pos="{sign * x:.6g} {y:.6g} {pad_z + z:.6g}"/>'
            )
        lines.append("</body>")
    return "\n".join(lines)


def tool_hand(prefix: str) -> str:
    return "\n".join(
        [
            inertial(_TOOL_MASS_KG, (0, 0, 0.07), (1e-3, 1e-3, 2e-4, 0, 0, 0)),
            robot_geom(
                f"{prefix}rod",
                f'type="capsule" fromto="0 0 0.01 0 0 {_ROD_LENGTH_M}" size="{_ROD_RADIUS_M}"',
            ),
            robot_geom(
                f"{prefix}tool",
                f'type="sphere" pos="0 0 {TOOL_CENTER_M:.6g}" size="{TOOL_RADIUS_M}"',
            ),
            f'<site name="{prefix}tool_center" pos="0 0 {TOOL_CENTER_M:.6g}"/>',
        ]
    )
