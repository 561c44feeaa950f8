"""Where the hand grips and where the object stands: an operator grasp as a hand pose.

The two-jaw hand closes along its sensor x axis, so at each operator grasp (a surface point
and an approach direction into the object) the jaw axis is the one of the grasp frame's two
axes across which the object is thinnest; the pads' centre goes a little into the object
along the approach, at the middle of that cross-section. The object is then placed, upright
on its support, so that this hand pose is one the arm reaches, with the object reaching
across in front of the robot toward the second arm: :func:`choose_placement` checks the
candidate placements on the IK model (grip, lift and the probe's wrist turns within reach
and joint limits, the robot clear of the object) and keeps the one whose underside EE2
reaches best.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit.sim.mujoco.config import MujocoConfig
from heftkit.sim.mujoco.engine import ARM_DOF
from heftkit.sim.mujoco.grip import HandGrasp, hand_grasp, object_grasps
from heftkit.sim.mujoco.ik import ArmIK
from heftkit.sim.objects import SimObject
from heftkit.spatial import Transform

__all__ = [
    "EE2_REACH_M",
    "HandGrasp",
    "choose_placement",
    "ee2_reach_share",
    "hand_grasp",
    "object_grasps",
    "placements",
]

Array = NDArray[np.float64]

#: Nominal EE1 sensor positions in the world to try (in front of the right arm, the
#: last two nearer the middle and higher, as in the statics simulator), m.
_EE1_POSITIONS_M = (
    (0.55, -0.40, 0.80),
    (0.60, -0.35, 0.70),
    (0.50, -0.45, 0.90),
    (0.55, -0.20, 0.95),
    (0.50, -0.10, 0.85),
)
#: EE2's reach: the shell of tool-centre distances from its shoulder (second joint), m.
#: The outer radius is where its IK starts to fail (sweeps: 10 % of the refused
#: approach starts lie nearer than 1.02 m, none of the reached ones farther than 0.95 m).
EE2_REACH_M = (0.25, 0.95)
#: The hands stay in front of the torso's front face (world x), m.
_TORSO_FRONT_X_M = 0.15
#: Turns about the vertical, away from the preferred one, to try (rad).
_YAW_OFFSETS_RAD = (0.0, 0.5, -0.5, 1.0, -1.0, 1.6, -1.6, np.pi)
#: Clearance the robot (torso, arm links, EE2) keeps from the object at the grasp, after the
#: lift and at the probe's wrist turns, when a placement is chosen, m.
_PLACEMENT_CLEARANCE_M = 0.02
#: Wrist turns (rotation vectors, EE1 frame, rad) a placement must allow: 20 deg about x, y.
_CHECK_TURNS_RAD = ((0.35, 0.0, 0.0), (-0.35, 0.0, 0.0), (0.0, 0.35, 0.0), (0.0, -0.35, 0.0))
#: Points along each checked joint path (share of the way) where the clearance is checked
#: too: the arm moves on straight joint-space lines, and the ends alone can pass while the
#: middle of a turn sweeps a link through the object.
_PATH_CHECK_SHARES = (1.0 / 3.0, 2.0 / 3.0)
#: Placements that pass compared before the best is kept: the most of the object's
#: underside in EE2's reach (share of its area), plus this weight per rad of joint-limit
#: margin.
_PLACEMENTS_COMPARED = 6
_MARGIN_WEIGHT_PER_RAD = 0.05


def _preferred_yaw(obj: SimObject, grasp: HandGrasp) -> float:
    """Yaw of the object that points its COM (seen from the grasp) toward world +y."""
    d = obj.com_m - grasp.T_object_sensor.translation_m
    if np.hypot(d[0], d[1]) < 1e-6:
        d = grasp.T_object_sensor.rotation.apply([0.0, 0.0, 1.0])
    return float(np.pi / 2 - np.arctan2(d[1], d[0]))


def placements(obj: SimObject, grasp: HandGrasp) -> list[Transform]:
    """Candidate world poses of the object (upright), best first, each putting the EE1
    sensor at one of the nominal hand positions."""
    yaw0 = _preferred_yaw(obj, grasp)
    out = []
    for dyaw in _YAW_OFFSETS_RAD:
        R = Rotation.from_rotvec([0.0, 0.0, yaw0 + dyaw])
        for p in _EE1_POSITIONS_M:
            origin = np.asarray(p) - R.apply(grasp.T_object_sensor.translation_m)
            out.append(Transform(R, origin))
    return out


def ee2_reach_share(
    obj: SimObject, T_world_object: Transform, shoulder_world_m: Array, lift_m: float
) -> float:
    """Share (by area, in [0, 1]) of the object's surface below its COM that lies in EE2's
    reach shell (:data:`EE2_REACH_M` around ``shoulder_world_m`` (3,), in front of the
    torso) once the object placed at ``T_world_object`` is lifted by ``lift_m`` (m): where
    the support arm can touch and push from below."""
    mesh = obj.mesh
    lifted = Transform(
        T_world_object.rotation, T_world_object.translation_m + np.array([0.0, 0.0, lift_m])
    )
    centres = lifted.apply(np.array(mesh.triangles_center, dtype=float))
    area = np.asarray(mesh.area_faces, dtype=float)
    com_z = float(lifted.apply(obj.com_m[None])[0, 2])
    below = centres[:, 2] < com_z
    if not below.any():
        return 0.0
    r = np.linalg.norm(centres - np.asarray(shoulder_world_m), axis=1)
    inside = (r >= EE2_REACH_M[0]) & (r <= EE2_REACH_M[1]) & (centres[:, 0] >= _TORSO_FRONT_X_M)
    return float(area[below & inside].sum() / area[below].sum())


def choose_placement(
    obj: SimObject,
    grasp: HandGrasp,
    ik: ArmIK,
    home: Array,
    clear_geoms: list[str],
    cfg: MujocoConfig,
) -> tuple[Transform, Array] | None:
    """The object's world pose and the grasp's joint angles (14,) of the placement kept.

    Of the first :data:`_PLACEMENTS_COMPARED` of :func:`placements` that pass
    :func:`_placement_margin` (from the arms at ``home`` (14,), rad, with ``clear_geoms``
    kept clear), the one with the largest :func:`ee2_reach_share` (EE2's shoulder where
    ``home`` puts it) plus :data:`_MARGIN_WEIGHT_PER_RAD` per rad of joint-limit margin.
    None when none passes.
    """
    chosen: tuple[float, Transform, Array] | None = None
    passing = 0
    shoulder = ik.body_position(home, "a2_link2")
    for T_world_object in placements(obj, grasp):
        found = _placement_margin(grasp, ik, T_world_object, home, clear_geoms, cfg)
        if found is None:
            continue
        passing += 1
        share = ee2_reach_share(obj, T_world_object, shoulder, cfg.lift_height_m)
        score = share + _MARGIN_WEIGHT_PER_RAD * found[0]
        if chosen is None or score > chosen[0]:
            chosen = (score, T_world_object, found[1])
        if passing >= _PLACEMENTS_COMPARED:
            break
    return None if chosen is None else (chosen[1], chosen[2])


def _placement_margin(
    grasp: HandGrasp,
    ik: ArmIK,
    T_world_object: Transform,
    home: Array,
    clear_geoms: list[str],
    cfg: MujocoConfig,
) -> tuple[float, Array] | None:
    """(joint-limit margin rad, grasp joint angles (14,)) when the arm grips the object
    placed at ``T_world_object``, lifts it and turns the wrist by the probe's turns, all
    within reach and joint limits and with ``clear_geoms`` clear of the object; else None."""
    lim = cfg.joint_limit_rad
    T_sensor = T_world_object @ grasp.T_object_sensor
    T_sensor_object = grasp.T_object_sensor.inverse()
    ik.set_object_pose(T_world_object)
    q = ik.solve_seeded(home, "a1_sensor", T_sensor, lim, avoid="a1_")
    if q is None or ik.collisions(q, clear_geoms, _PLACEMENT_CLEARANCE_M):
        return None
    q_grasp = q
    margin = lim - float(np.max(np.abs(q[:ARM_DOF])))
    lifted = Transform(
        T_sensor.rotation, T_sensor.translation_m + np.array([0.0, 0.0, cfg.lift_height_m])
    )
    poses = [lifted] + [
        Transform(lifted.rotation * Rotation.from_rotvec(rv), lifted.translation_m)
        for rv in _CHECK_TURNS_RAD
    ]
    q_lift = q
    for i, pose in enumerate(poses):
        ik.set_object_pose(pose @ T_sensor_object)
        q = ik.solve_seeded(q_lift, "a1_sensor", pose, lim)
        if q is None or ik.collisions(q, clear_geoms, _PLACEMENT_CLEARANCE_M):
            return None
        if not _path_clear(ik, q_lift, q, T_sensor_object, clear_geoms):
            return None
        if i == 0:
            q_lift = q
        margin = min(margin, lim - float(np.max(np.abs(q[:ARM_DOF]))))
    return margin, q_grasp


def _path_clear(
    ik: ArmIK, q0: Array, q1: Array, T_sensor_object: Transform, clear_geoms: list[str]
) -> bool:
    """Whether ``clear_geoms`` stay clear of the carried object at the inner points of the
    joint-space line from ``q0`` (14,) to ``q1`` (14,) (the object rides on EE1)."""
    for share in _PATH_CHECK_SHARES:
        q = q0 + share * (q1 - q0)
        ik.set_object_pose(ik.frame_pose(q, "a1_sensor") @ T_sensor_object)
        if ik.collisions(q, clear_geoms, _PLACEMENT_CLEARANCE_M):
            return False
    return True
