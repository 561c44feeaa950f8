"""Where the hand grips and where the object stands: an operator grasp as a hand pose.

The two-jaw hand closes along its sensor x axis, so at each operator grasp (a surface point
and an approach direction into the object) the jaw axis is the one of the grasp frame's two
axes across which the object is thinnest; the pads' centre goes a little into the object
along the approach, at the middle of that cross-section. The object is then placed, upright
on its support, so that this hand pose is one the arm reaches, with the object reaching
across in front of the robot toward the second arm.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit.sim.mujoco.grip import HandGrasp, hand_grasp, object_grasps
from heftkit.sim.objects import SimObject
from heftkit.spatial import Transform

__all__ = [
    "EE2_REACH_M",
    "HandGrasp",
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
