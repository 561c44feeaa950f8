"""MJCF of a RoboSimian-like dual-arm robot holding a catalogue object, generated in code.

The robot: a torso fixed in the paper's sitting pose (front end up, the two front limbs
reaching forward), two 7-DOF limbs from the public limb figures
(``shared/robosimian/limb-parameters.md``: joint origins, alternating roll/pitch axes, link
masses and inertias, capsule collision), an F/T sensor body in series after the last link of
each limb, and past each sensor

* on limb 1 (EE1) a two-jaw friction hand: two slide-jointed fingers squeezed by force
  actuators, each with a pad made of a grid of small spheres (stable patch contact; with
  the no-slip solver it holds by friction alone, so a large moment really slips it)
  standing ``MujocoConfig.pad_nub_height_m`` proud of a flat backing face (a textured
  rubber pad: a part that sinks between the spheres rests on the face); a
  grip whose contact is a line (a rod or tube lying across the pads) gets fine pads, a
  denser grid of the same spheres (:data:`FINE_PAD_ROWS` × :data:`FINE_PAD_COLS`), so the
  rod rests on sphere tops wherever it lies. For a grip on a round member the pads may
  instead be grooved (:class:`Groove`, off by default): the spheres lie on an arc around
  the rod, so each pad touches it along several lines (a V-groove gripper's fingers,
  chosen per grasp like exchangeable jaws);
* on limb 2 (EE2) a rounded support effector: a rod ending in a sphere.

The object is one free body with the catalogue mass, centre of mass and the inertia of its
solid primitives (the primitives are its collision geoms too). It rests on a support plane
placed under it; the plane stops colliding once the object is lifted.

Frames: the world is z up; each hand's sensor site has z along the hand's approach axis
(out of the wrist), and on EE1 x is the jaw (closing) axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit.errors import ConfigError
from heftkit.sim.mujoco.config import MujocoConfig
from heftkit.sim.objects import BoxPart, CylinderPart, Part, SimObject, SpherePart
from heftkit.spatial import Transform

__all__ = [
    "ARM_PREFIXES",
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
    "PALM_HALF_M",
    "TORSO_POSE",
    "Groove",
    "SceneSpec",
    "build_mjcf",
    "pad_sphere_positions",
    "part_inertia",
]

#: Limb name prefixes: the holding arm (EE1) and the supporting arm (EE2).
ARM_PREFIXES = ("a1_", "a2_")

#: Torso pose in the world (sitting: torso x up, limbs along world +x). Position, m.
TORSO_POSITION_M = (0.0, 0.0, 0.55)
#: Torso orientation: columns are the torso axes in the world.
_R_WORLD_TORSO = np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]]).T
TORSO_POSE = Transform(Rotation.from_matrix(_R_WORLD_TORSO), np.array(TORSO_POSITION_M))

_TORSO_MASS_KG = 46.658335
_TORSO_COM_M = (0.040288, -0.001937, -0.073574)
_TORSO_INERTIA = (1.272134, 2.568776, 3.086984, 0.008890, -0.139427, 0.000325)
_TORSO_BOXES = ((0.257, 0.50, 0.238), (0.93, 0.230, 0.238))

#: Front limb mounts in the torso (xyz, rpy); limb 2 mirrors limb 1 (y and yaw negated).
_MOUNT_XYZ = (0.29326, 0.20940, 0.03650)
_MOUNT_RPY = (0.0, -1.57080, -0.26180)

#: (origin xyz, rpy, axis) of joints 1-7 of one limb.
_JOINTS = (
    ((0.17203, 0.0, 0.0), (3.14159, 0.0, 0.0), (1.0, 0.0, 0.0)),
    ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, -1.0, 0.0)),
    ((0.28650, -0.11700, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0)),
    ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, -1.0, 0.0)),
    ((0.28650, -0.11700, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0)),
    ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, -1.0, 0.0)),
    ((0.19250, -0.11700, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0)),
)
_PITCH_LINK = (
    0.428770,
    (-0.050402, 0.012816, 0.0),
    (0.000670, 0.000955, 0.000726, 0.000062, 0.0, 0.0),
)
_ROLL_LINK = (
    4.078540,
    (0.066970, -0.090099, -0.000084),
    (0.010580, 0.025014, 0.031182, -0.008765, -0.000002, 0.000007),
)
_LINK7 = (
    3.1775,
    (-0.005260, 0.042308, 0.000088),
    (0.010977, 0.005330, 0.011405, 0.000702, 0.000026, -0.000028),
)
_LINK_RADIUS_M = 0.055
#: F/T adapter and sensor link on the wrist axis past link 7: offset (m) and mass (kg).
_FT_ADAPTER = (0.04, 0.253735)
_FT_SENSOR = (0.0263755, 0.195418)
_FT_RADIUS_M = 0.04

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
_PAD_SPHERE_RADIUS_M = 0.005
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

#: Collision bits: robot geoms collide with the object only; the object with the support.
_ROBOT_BITS = (1, 0)
_OBJECT_BITS = (2, 5)
_SUPPORT_BITS = (4, 2)
_ARMATURE = 0.05
#: Solver reference (time constant s, damping ratio) of the jaw coupling: stiff.
_JAW_COUPLING_SOLREF = "0.004 1"


def _fmt(v: object) -> str:
    return " ".join(f"{float(x):.9g}" for x in np.ravel(np.asarray(v, dtype=float)))


def _quat_rpy(rpy: tuple[float, float, float]) -> str:
    return _fmt(Rotation.from_euler("xyz", rpy).as_quat(scalar_first=True))


def _inertial(mass: float, com: object, fullinertia: object) -> str:
    return f'<inertial pos="{_fmt(com)}" mass="{mass:.9g}" fullinertia="{_fmt(fullinertia)}"/>'


def part_inertia(part: Part, mass_kg: float, about_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Inertia (3, 3) of a solid primitive of mass ``mass_kg`` about the point ``about_m``
    (3,) (object frame, kg·m²), by the parallel-axis theorem."""
    if isinstance(part, BoxPart):
        sq = np.square(part.extents_m)
        inertia_c = np.diag(mass_kg / 12.0 * (sq.sum() - sq))
        centre = np.asarray(part.center_m, dtype=float)
    elif isinstance(part, CylinderPart):
        a, b = np.asarray(part.start_m, dtype=float), np.asarray(part.end_m, dtype=float)
        length = float(np.linalg.norm(b - a))
        axis = (b - a) / length
        r2 = part.radius_m**2
        i_axial = 0.5 * mass_kg * r2
        i_radial = mass_kg * (3 * r2 + length**2) / 12.0
        inertia_c = i_radial * np.eye(3) + (i_axial - i_radial) * np.outer(axis, axis)
        centre = 0.5 * (a + b)
    else:
        inertia_c = 0.4 * mass_kg * part.radius_m**2 * np.eye(3)
        centre = np.asarray(part.center_m, dtype=float)
    d = centre - about_m
    out: NDArray[np.float64] = inertia_c + mass_kg * (d @ d * np.eye(3) - np.outer(d, d))
    return out


def _part_volume(part: Part) -> float:
    if isinstance(part, BoxPart):
        return float(np.prod(part.extents_m))
    if isinstance(part, CylinderPart):
        length = float(np.linalg.norm(np.subtract(part.end_m, part.start_m)))
        return float(np.pi * part.radius_m**2 * length)
    return float(4.0 / 3.0 * np.pi * part.radius_m**3)


def object_inertia(obj: SimObject) -> NDArray[np.float64]:
    """Inertia (3, 3) of ``obj`` about its centre of mass (object frame, kg·m²): its parts
    weighted by volume and relative density (overlaps counted twice, a small error on
    inertia only), scaled to the catalogue mass."""
    weights = np.array(
        [_part_volume(p) * float(getattr(p, "relative_density", 1.0)) for p in obj.parts]
    )
    masses = obj.mass_kg * weights / weights.sum()
    total = sum(
        (part_inertia(p, float(m), obj.com_m) for p, m in zip(obj.parts, masses, strict=True)),
        np.zeros((3, 3)),
    )
    # Keep it a valid inertia for MuJoCo (triangle inequality) after the overlap error.
    return np.asarray(total, dtype=float)


def _part_geom(part: Part, name: str) -> str:
    common = (
        f'name="{name}" contype="{_OBJECT_BITS[0]}" conaffinity="{_OBJECT_BITS[1]}" class="object"'
    )
    if isinstance(part, BoxPart):
        return (
            f'<geom {common} type="box" pos="{_fmt(part.center_m)}" '
            f'size="{_fmt(0.5 * np.asarray(part.extents_m))}"/>'
        )
    if isinstance(part, CylinderPart):
        return (
            f'<geom {common} type="cylinder" fromto="{_fmt(part.start_m)} {_fmt(part.end_m)}" '
            f'size="{part.radius_m:.9g}"/>'
        )
    assert isinstance(part, SpherePart)
    return f'<geom {common} type="sphere" pos="{_fmt(part.center_m)}" size="{part.radius_m:.9g}"/>'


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
        arc = self.radius_m + _PAD_SPHERE_RADIUS_M
        return float(arc * (1.0 - np.cos(max(abs(a) for a in GROOVE_ANGLES_RAD))))


@dataclass(frozen=True)
class SceneSpec:
    """What goes into one scene."""

    obj: SimObject
    """The held object."""
    T_world_object: Transform
    """Pose of the object frame in the world at the start (resting on its support)."""
    support_height_m: float
    """Height of the support plane under the object, m."""
    mocap_object: bool = False
    """Build the IK model: the object a fixed mocap body, no hand joints, no support."""
    groove: Groove | None = None
    """Grooved pads for a rod grip; None (default): flat pads."""
    fine_pads: bool = False
    """Flat pads of the fine grid (:data:`FINE_PAD_ROWS` × :data:`FINE_PAD_COLS`) for a line
    grip, when ``MujocoConfig.fine_pads`` allows it; False (default): the 3 × 3 grid."""


def _robot_geom(body: str, extra: str) -> str:
    return (
        f'<geom name="{body}" contype="{_ROBOT_BITS[0]}" conaffinity="{_ROBOT_BITS[1]}" {extra}/>'
    )


def _limb(prefix: str, mirror: bool, cfg: MujocoConfig, hand: str) -> str:
    sy = -1.0 if mirror else 1.0
    mxyz = (_MOUNT_XYZ[0], sy * _MOUNT_XYZ[1], _MOUNT_XYZ[2])
    mrpy = (_MOUNT_RPY[0], _MOUNT_RPY[1], sy * _MOUNT_RPY[2])
    lim = cfg.joint_limit_rad
    out = [f'<body name="{prefix}mount" pos="{_fmt(mxyz)}" quat="{_quat_rpy(mrpy)}">']
    closing = ["</body>"]
    for i, (xyz, rpy, axis) in enumerate(_JOINTS):
        k = i + 1
        pos = (xyz[0], sy * xyz[1], xyz[2])
        mass, com, inertia = _LINK7 if k == 7 else (_PITCH_LINK if k % 2 else _ROLL_LINK)
        com_m = (com[0], sy * com[1], com[2])
        ixx, iyy, izz, ixy, ixz, iyz = inertia
        full = (ixx, iyy, izz, sy * ixy, ixz, sy * iyz)
        out.append(f'<body name="{prefix}link{k}" pos="{_fmt(pos)}" quat="{_quat_rpy(rpy)}">')
        out.append(
            f'<joint name="{prefix}j{k}" axis="{_fmt(axis)}" range="{-lim:.6g} {lim:.6g}" '
            'limited="true" '
            f'damping="{cfg.joint_damping_nms_per_rad:.6g}" armature="{_ARMATURE}"/>'
        )
        out.append(_inertial(mass, com_m, full))
        if k < 7:
            nxt = _JOINTS[k][0]
            end = (nxt[0], sy * nxt[1], nxt[2])
            if np.linalg.norm(end) > 0:
                out.append(
                    _robot_geom(
                        f"{prefix}link{k}_g",
                        f'type="capsule" fromto="0 0 0 {_fmt(end)}" size="{_LINK_RADIUS_M}"',
                    )
                )
        closing.append("</body>")
    # link 7 -> F/T adapter -> sensor link; the hand hangs from the sensor link.
    out.append(
        _robot_geom(
            f"{prefix}link7_g",
            f'type="capsule" fromto="0 0 0 {_FT_ADAPTER[0]:.6g} 0 0" size="{_LINK_RADIUS_M}"',
        )
    )
    out.append(f'<body name="{prefix}ft_adapter" pos="{_FT_ADAPTER[0]:.6g} 0 0">')
    out.append(_inertial(_FT_ADAPTER[1], (0.01, 0, 0), (1e-4, 1e-4, 1e-4, 0, 0, 0)))
    out.append(f'<body name="{prefix}ft" pos="{_FT_SENSOR[0]:.6g} 0 0">')
    out.append(_inertial(_FT_SENSOR[1], (0.01, 0, 0), (1e-4, 1e-4, 1e-4, 0, 0, 0)))
    out.append(
        _robot_geom(
            f"{prefix}ft_g",
            f'type="cylinder" fromto="0 0 0 0.02 0 0" size="{_FT_RADIUS_M}"',
        )
    )
    # The hand body: its frame is the sensor frame (z along link x, x along link y).
    q_hand = _fmt(
        Rotation.from_matrix(np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0]])).as_quat(scalar_first=True)
    )
    out.append(f'<body name="{prefix}hand" pos="0.02 0 0" quat="{q_hand}">')
    out.append(f'<site name="{prefix}sensor" pos="0 0 0"/>')
    out.append(hand)
    out.append("</body></body></body>")
    out.extend(closing[::-1])
    return "\n".join(out)


def pad_sphere_positions(groove: Groove | None, *, fine: bool = False) -> NDArray[np.float64]:
    """Centres (n, 3) of one pad's spheres in the finger frame of the +x jaw (x the inward
    depth: 0 for the flat pad's plane, negative toward the other jaw; y across, z along the
    approach from the pad centre), m. Flat: a grid over the pad (:data:`PAD_ROWS` ×
    :data:`PAD_COLS`, or with ``fine`` :data:`FINE_PAD_ROWS` × :data:`FINE_PAD_COLS`);
    grooved: lines along the rod on an arc around it (``Groove``; ``fine`` ignored)."""
    n_rows, n_cols = (FINE_PAD_ROWS, FINE_PAD_COLS) if fine else (PAD_ROWS, PAD_COLS)
    rows = np.linspace(-PAD_HALF_LENGTH_M, PAD_HALF_LENGTH_M, n_rows)
    cols = np.linspace(-PAD_HALF_WIDTH_M, PAD_HALF_WIDTH_M, n_cols)
    r = _PAD_SPHERE_RADIUS_M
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


def _gripper_hand(
    prefix: str,
    with_joints: bool,
    groove: Groove | None = None,
    *,
    fine: bool = False,
    jaw_damping_ns_per_m: float = 20000.0,
    pad_nub_height_m: float = 2 * _PAD_SPHERE_RADIUS_M,
) -> str:
    ph = PALM_HALF_M
    lines = [
        _inertial(_PALM_MASS_KG, (0, 0, ph[2]), (2e-3, 2e-3, 2e-3, 0, 0, 0)),
        _robot_geom(f"{prefix}palm", f'type="box" pos="0 0 {ph[2]:.6g}" size="{_fmt(ph)}"'),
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
            _inertial(
                _FINGER_MASS_KG, (0, 0, z0 + 0.5 * _FINGER_LENGTH_M), (1e-4, 1e-4, 1e-5, 0, 0, 0)
            )
        )
        off = _FINGER_HALF_THICKNESS_M + 2 * _PAD_SPHERE_RADIUS_M
        lines.append(
            _robot_geom(
                f"{body}_g",
                f'type="box" pos="{sign * off:.6g} 0 {z0 + 0.5 * _FINGER_LENGTH_M:.6g}" '
                f'size="{_FINGER_HALF_THICKNESS_M} {_FINGER_HALF_WIDTH_M} '
                f'{0.5 * _FINGER_LENGTH_M:.6g}"',
            )
        )
        if groove is None and pad_nub_height_m < 2 * _PAD_SPHERE_RADIUS_M:
            # the pad's flat backing: the spheres stand pad_nub_height_m proud of it
            back = 2 * _PAD_SPHERE_RADIUS_M - pad_nub_height_m
            lines.append(
                f'<geom name="{body}_pad_backing" class="pad" type="box" '
                f'size="{0.5 * back:.6g} {_FINGER_HALF_WIDTH_M} '
                f'{PAD_HALF_LENGTH_M + _PAD_SPHERE_RADIUS_M:.6g}" '
                f'pos="{sign * (pad_nub_height_m + 0.5 * back):.6g} 0 {pad_z:.6g}"/>'
            )
        for i, (x, y, z) in enumerate(pads):
            lines.append(
                f'<geom name="{body}_pad{i}" class="pad" type="sphere" '
                f'size="{_PAD_SPHERE_RADIUS_M}" '
                f'pos="{sign * x:.6g} {y:.6g} {pad_z + z:.6g}"/>'
            )
        lines.append("</body>")
    return "\n".join(lines)


def _tool_hand(prefix: str) -> str:
    return "\n".join(
        [
            _inertial(_TOOL_MASS_KG, (0, 0, 0.07), (1e-3, 1e-3, 2e-4, 0, 0, 0)),
            _robot_geom(
                f"{prefix}rod",
                f'type="capsule" fromto="0 0 0.01 0 0 {_ROD_LENGTH_M}" size="{_ROD_RADIUS_M}"',
            ),
            _robot_geom(
                f"{prefix}tool",
                f'type="sphere" pos="0 0 {TOOL_CENTER_M:.6g}" size="{TOOL_RADIUS_M}"',
            ),
            f'<site name="{prefix}tool_center" pos="0 0 {TOOL_CENTER_M:.6g}"/>',
        ]
    )


def build_mjcf(spec: SceneSpec, cfg: MujocoConfig) -> str:
    """The MJCF text of the scene (robot, object, support) for ``spec``."""
    a1, a2 = ARM_PREFIXES
    obj = spec.obj
    inertia = object_inertia(obj)
    full = (
        inertia[0, 0],
        inertia[1, 1],
        inertia[2, 2],
        inertia[0, 1],
        inertia[0, 2],
        inertia[1, 2],
    )
    T = spec.T_world_object
    geoms = "\n".join(_part_geom(p, f"obj_{i}") for i, p in enumerate(obj.parts))
    if spec.mocap_object:
        obj_body = (
            f'<body name="object" mocap="true" pos="{_fmt(T.translation_m)}" '
            f'quat="{_fmt(T.quat_wxyz())}">{geoms}</body>'
        )
        support = ""
    else:
        obj_body = (
            f'<body name="object" pos="{_fmt(T.translation_m)}" quat="{_fmt(T.quat_wxyz())}">'
            f'<freejoint name="object_free"/>{_inertial(obj.mass_kg, obj.com_m, full)}'
            f"{geoms}</body>"
        )
        support = (
            f'<geom name="support" type="plane" size="3 3 0.1" '
            f'pos="0 0 {spec.support_height_m:.9g}" '
            f'contype="{_SUPPORT_BITS[0]}" conaffinity="{_SUPPORT_BITS[1]}" '
            f'friction="{cfg.object_friction:.6g} 0.005 0.0001"/>'
        )
    joints = not spec.mocap_object
    fine = spec.fine_pads and cfg.fine_pads
    torso_geoms = "\n".join(
        _robot_geom(f"torso_g{i}", f'type="box" size="{_fmt(0.5 * np.asarray(b))}"')
        for i, b in enumerate(_TORSO_BOXES)
    )
    actuators = []
    if joints:
        for p in ARM_PREFIXES:
            for k in range(1, 8):
                lim = cfg.joint_torque_limit_nm
                # P servo in MuJoCo (force kp·(ctrl − q), clipped); the controller puts
                # the feed-forward, integral and velocity terms into ctrl once per tick.
                kp = cfg.joint_kp_nm_per_rad
                actuators.append(
                    f'<general name="{p}m{k}" joint="{p}j{k}" ctrllimited="false" '
                    f'gainprm="{kp:.9g}" biastype="affine" biasprm="0 {-kp:.9g} 0" '
                    f'forcelimited="true" forcerange="{-lim:.6g} {lim:.6g}"/>'
                )
        for side in ("a", "b"):
            actuators.append(
                f'<motor name="{a1}grip_{side}" joint="{a1}finger_{side}_slide" '
                f'ctrlrange="0 {4 * cfg.grip_force_n:.6g}"/>'
            )
    # The jaws move as a mirrored pair (rack and pinion): a load along the jaw axis is
    # carried by the linkage, not by the squeeze.
    equality = (
        f'<equality><joint joint1="{a1}finger_a_slide" joint2="{a1}finger_b_slide" '
        f'polycoef="0 1 0 0 0" solref="{_JAW_COUPLING_SOLREF}"/></equality>'
        if joints
        else ""
    )
    sensors = "".join(
        f'<force name="{p}force" site="{p}sensor"/><torque name="{p}torque" site="{p}sensor"/>'
        for p in ARM_PREFIXES
    )
    option_flags = (
        f'timestep="{cfg.timestep_s:.6g}" integrator="implicitfast" cone="elliptic" '
        f'impratio="{cfg.impratio:.6g}" '
        f'noslip_iterations="{cfg.noslip_iterations}" gravity="0 0 -9.80665"'
    )
    return f"""<mujoco model="robosimian_like">
<compiler angle="radian" inertiafromgeom="false"/>
<option {option_flags}/>
<default>
  <geom friction="{cfg.object_friction:.6g} 0.005 0.0001" solref="0.004 1"
    solimp="0.95 0.99 0.001"/>
  <default class="object"><geom rgba="0.7 0.5 0.3 1"/></default>
  <default class="pad"><geom contype="{_ROBOT_BITS[0]}" conaffinity="{_ROBOT_BITS[1]}"
    friction="{cfg.pad_friction:.6g} {cfg.pad_torsional_friction_m:.6g} {
        cfg.pad_rolling_friction_m:.6g}"
    condim="{cfg.pad_condim}" solref="{cfg.pad_solref_s:.6g} 1" rgba="0.1 0.1 0.1 1"/></default>
</default>
<worldbody>
{support}
<body name="torso" pos="{_fmt(TORSO_POSE.translation_m)}" quat="{_fmt(TORSO_POSE.quat_wxyz())}">
{_inertial(_TORSO_MASS_KG, _TORSO_COM_M, _TORSO_INERTIA)}
{torso_geoms}
{
        _limb(
            a1,
            False,
            cfg,
            _gripper_hand(
                a1,
                joints,
                spec.groove,
                fine=fine,
                jaw_damping_ns_per_m=cfg.jaw_damping_ns_per_m,
                pad_nub_height_m=cfg.pad_nub_height_m,
            ),
        )
    }
{_limb(a2, True, cfg, _tool_hand(a2))}
</body>
{obj_body}
</worldbody>
{equality}
<actuator>{"".join(actuators)}</actuator>
<sensor>{sensors if joints else ""}</sensor>
</mujoco>
"""
