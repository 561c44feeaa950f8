"""Where the object is at lift: the operator's grasp, and the object upright in the world,
turned about the vertical to extend forward from the holding hand."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from heftkit.errors import ConfigError
from heftkit.sim.objects import Grasp, SimObject

__all__ = ["forward_yaw", "resolve_grasp"]


def resolve_grasp(obj: SimObject, grasp: Grasp | int) -> Grasp:
    """``grasp`` itself, or ``obj.grasps[grasp]`` (ConfigError naming the valid range)."""
    if isinstance(grasp, Grasp):
        return grasp
    if not obj.grasps:
        raise ConfigError(f"object {obj.name!r} has no grasps")
    if not 0 <= grasp < len(obj.grasps):
        raise ConfigError(
            f"grasp index {grasp} out of range for {obj.name!r} (0..{len(obj.grasps) - 1})"
        )
    return obj.grasps[grasp]


#: A grasp's offset to the object's centre shorter than this (horizontally) orients the
#: object by the approach instead, m.
_MIN_YAW_OFFSET_M = 0.05


def forward_yaw(obj: SimObject, grasp: Grasp) -> Rotation:
    """The turn about the vertical that points the object forward (+x) from the hand: the
    horizontal offset from the grasp to the bounding-box centre, else the approach."""
    offset = obj.mesh.bounds.mean(axis=0) - grasp.point_m
    h = offset[:2] if np.linalg.norm(offset[:2]) >= _MIN_YAW_OFFSET_M else grasp.approach[:2]
    if np.linalg.norm(h) < 1e-9:
        return Rotation.identity()
    return Rotation.from_rotvec([0.0, 0.0, -float(np.arctan2(h[1], h[0]))])
