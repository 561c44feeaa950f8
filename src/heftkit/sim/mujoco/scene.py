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
  denser grid of the same spheres, so the rod rests on sphere tops wherever it lies. For a
  grip on a round member the pads may instead be grooved (off by default): the spheres lie
  on an arc around the rod, so each pad touches it along several lines (a V-groove
  gripper's fingers, chosen per grasp like exchangeable jaws);
* on limb 2 (EE2) a rounded support effector: a rod ending in a sphere.

Both hands are built in :mod:`heftkit.sim.mujoco.hands`. The object
(:mod:`heftkit.sim.mujoco.object_body`) is one free body with the catalogue mass, centre of
mass and the inertia of its solid primitives (the primitives are its collision geoms too).
It rests on a support plane placed under it; the plane stops colliding once the object is
lifted.

Frames: the world is z up; each hand's sensor site has z along the hand's approach axis
(out of the wrist), and on EE1 x is the jaw (closing) axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from heftkit.sim.mujoco.config import MujocoConfig
from heftkit.sim.mujoco.hands import Groove, gripper_hand, tool_hand
from heftkit.sim.mujoco.mjcf_text import ROBOT_BITS, SUPPORT_BITS, fmt, inertial, robot_geom
from heftkit.sim.mujoco.object_body import object_inertia, part_geom
from heftkit.sim.objects import SimObject
from heftkit.spatial import Transform

__all__ = ["ARM_PREFIXES", "TORSO_POSE", "SceneSpec", "build_mjcf"]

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

_ARMATURE = 0.05
#: Solver reference (time constant s, damping ratio) of the jaw coupling: stiff.
_JAW_COUPLING_SOLREF = "0.004 1"


def _quat_rpy(rpy: tuple[float, float, float]) -> str:
    return fmt(Rotation.from_euler("xyz", rpy).as_quat(scalar_first=True))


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


def _limb(prefix: str, mirror: bool, cfg: MujocoConfig, hand: str) -> str:
    sy = -1.0 if mirror else 1.0
    mxyz = (_MOUNT_XYZ[0], sy * _MOUNT_XYZ[1], _MOUNT_XYZ[2])
    mrpy = (_MOUNT_RPY[0], _MOUNT_RPY[1], sy * _MOUNT_RPY[2])
    lim = cfg.joint_limit_rad
    out = [f'<body name="{prefix}mount" pos="{fmt(mxyz)}" quat="{_quat_rpy(mrpy)}">']
    closing = ["</body>"]
    for i, (xyz, rpy, axis) in enumerate(_JOINTS):
        k = i + 1
        pos = (xyz[0], sy * xyz[1], xyz[2])
        mass, com, inertia = _LINK7 if k == 7 else (_PITCH_LINK if k % 2 else _ROLL_LINK)
        com_m = (com[0], sy * com[1], com[2])
        ixx, iyy, izz, ixy, ixz, iyz = inertia
        full = (ixx, iyy, izz, sy * ixy, ixz, sy * iyz)
        out.append(f'<body name="{prefix}link{k}" pos="{fmt(pos)}" quat="{_quat_rpy(rpy)}">')
        out.append(
            f'<joint name="{prefix}j{k}" axis="{fmt(axis)}" range="{-lim:.6g} {lim:.6g}" '
            'limited="true" '
            f'damping="{cfg.joint_damping_nms_per_rad:.6g}" armature="{_ARMATURE}"/>'
        )
        out.append(inertial(mass, com_m, full))
        if k < 7:
            nxt = _JOINTS[k][0]
            end = (nxt[0], sy * nxt[1], nxt[2])
            if np.linalg.norm(end) > 0:
                out.append(
                    robot_geom(
                        f"{prefix}link{k}_g",
                        f'type="capsule" fromto="0 0 0 {fmt(end)}" size="{_LINK_RADIUS_M}"',
                    )
                )
        closing.append("</body>")
    # link 7 -> F/T adapter -> sensor link; the hand hangs from the sensor link.
    out.append(
        robot_geom(
            f"{prefix}link7_g",
            f'type="capsule" fromto="0 0 0 {_FT_ADAPTER[0]:.6g} 0 0" size="{_LINK_RADIUS_M}"',
        )
    )
    out.append(f'<body name="{prefix}ft_adapter" pos="{_FT_ADAPTER[0]:.6g} 0 0">')
    out.append(inertial(_FT_ADAPTER[1], (0.01, 0, 0), (1e-4, 1e-4, 1e-4, 0, 0, 0)))
    out.append(f'<body name="{prefix}ft" pos="{_FT_SENSOR[0]:.6g} 0 0">')
    out.append(inertial(_FT_SENSOR[1], (0.01, 0, 0), (1e-4, 1e-4, 1e-4, 0, 0, 0)))
    out.append(
        robot_geom(
            f"{prefix}ft_g",
            f'type="cylinder" fromto="0 0 0 0.02 0 0" size="{_FT_RADIUS_M}"',
        )
    )
    # The hand body: its frame is the sensor frame (z along link x, x along link y).
    q_hand = fmt(
        Rotation.from_matrix(np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0]])).as_quat(scalar_first=True)
    )
    out.append(f'<body name="{prefix}hand" pos="0.02 0 0" quat="{q_hand}">')
    out.append(f'<site name="{prefix}sensor" pos="0 0 0"/>')
    out.append(hand)
    out.append("</body></body></body>")
    out.extend(closing[::-1])
    return "\n".join(out)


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
    geoms = "\n".join(part_geom(p, f"obj_{i}") for i, p in enumerate(obj.parts))
    if spec.mocap_object:
        obj_body = (
            f'<body name="object" mocap="true" pos="{fmt(T.translation_m)}" '
            f'quat="{fmt(T.quat_wxyz())}">{geoms}</body>'
        )
        support = ""
    else:
        obj_body = (
            f'<body name="object" pos="{fmt(T.translation_m)}" quat="{fmt(T.quat_wxyz())}">'
            f'<freejoint name="object_free"/>{inertial(obj.mass_kg, obj.com_m, full)}'
            f"{geoms}</body>"
        )
        support = (
            f'<geom name="support" type="plane" size="3 3 0.1" '
            f'pos="0 0 {spec.support_height_m:.9g}" '
            f'contype="{SUPPORT_BITS[0]}" conaffinity="{SUPPORT_BITS[1]}" '
            f'friction="{cfg.object_friction:.6g} 0.005 0.0001"/>'
        )
    joints = not spec.mocap_object
    fine = spec.fine_pads and cfg.fine_pads
    torso_geoms = "\n".join(
        robot_geom(f"torso_g{i}", f'type="box" size="{fmt(0.5 * np.asarray(b))}"')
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
  <default class="pad"><geom contype="{ROBOT_BITS[0]}" conaffinity="{ROBOT_BITS[1]}"
    friction="{cfg.pad_friction:.6g} {cfg.pad_torsional_friction_m:.6g} {
        cfg.pad_rolling_friction_m:.6g}"
    condim="{cfg.pad_condim}" solref="{cfg.pad_solref_s:.6g} 1" rgba="0.1 0.1 0.1 1"/></default>
</default>
<worldbody>
{support}
<body name="torso" pos="{fmt(TORSO_POSE.translation_m)}" quat="{fmt(TORSO_POSE.quat_wxyz())}">
{inertial(_TORSO_MASS_KG, _TORSO_COM_M, _TORSO_INERTIA)}
{torso_geoms}
{
        _limb(
            a1,
            False,
            cfg,
            gripper_hand(
                a1,
                joints,
                spec.groove,
                fine=fine,
                jaw_damping_ns_per_m=cfg.jaw_damping_ns_per_m,
                pad_nub_height_m=cfg.pad_nub_height_m,
            ),
        )
    }
{_limb(a2, True, cfg, tool_hand(a2))}
</body>
{obj_body}
</worldbody>
{equality}
<actuator>{"".join(actuators)}</actuator>
<sensor>{sensors if joints else ""}</sensor>
</mujoco>
"""
