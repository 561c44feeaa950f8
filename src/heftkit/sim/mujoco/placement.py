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

__all__ = ["HandGrasp", "hand_grasp", "object_grasps", "placements"]

Array = NDArray[np.float64]

#: Nominal EE1 sensor positions in the world to try (in front of the right arm), m.
_EE1_POSITIONS_M = ((0.55, -0.40, 0.80), (0.60, -0.35, 0.70), (0.50, -0.45, 0.90))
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
