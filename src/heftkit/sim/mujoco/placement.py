"""Where the hand grips and where the object stands: an operator grasp as a hand pose.

The two-jaw hand closes along its sensor x axis, so at each operator grasp (a surface point
and an approach direction into the object) the jaw axis is the one of the grasp frame's two
axes across which the object is thinnest; the pads' centre goes a little into the object
along the approach, at the middle of that cross-section. The object is then placed, upright
on its support, so that this hand pose is one the arm reaches, with the object reaching
across in front of the robot toward the second arm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit.errors import ConfigError
from heftkit.sim.mujoco.scene import HAND_PAD_DEPTH_M, JAW_HALF_OPEN_M
from heftkit.sim.objects import SimObject
from heftkit.spatial import Transform

__all__ = ["HandGrasp", "hand_grasp", "object_grasps", "placements"]

Array = NDArray[np.float64]

#: Sampling step along rays through the object when measuring its thickness, m.
_STEP_M = 0.002
#: How deep the pads' centre goes into the object past the grasp point (at most), m.
_PAD_DEPTH_INTO_M = 0.03
#: Clearance each jaw keeps from the object before closing, m.
_JAW_CLEARANCE_M = 0.005
#: Nominal EE1 sensor positions in the world to try (in front of the right arm), m.
_EE1_POSITIONS_M = ((0.55, -0.40, 0.80), (0.60, -0.35, 0.70), (0.50, -0.45, 0.90))
#: Turns about the vertical, away from the preferred one, to try (rad).
_YAW_OFFSETS_RAD = (0.0, 0.5, -0.5, 1.0, -1.0, 1.6, -1.6, np.pi)
_VERTICAL_COS = 0.99


@dataclass(frozen=True)
class HandGrasp:
    """An operator grasp as the EE1 hand's pose on the object."""

    T_object_sensor: Transform
    """EE1 sensor frame in the object frame at the grasp."""
    thickness_m: float
    """Object thickness between the jaws, m."""
    label: str
    """The grasp's label."""

    @property
    def preshape_m(self) -> float:
        """Slide travel of each jaw from fully open to the pre-grasp opening, m."""
        return max(JAW_HALF_OPEN_M - 0.5 * self.thickness_m - _JAW_CLEARANCE_M, 0.0)


def object_grasps(obj: SimObject) -> list[tuple[Array, Array, str]]:
    """(point (3,), approach (3,), label) of each operator grasp of ``obj`` (object frame):
    its ``grasps`` when it has them, else the single catalogue grasp."""
    grasps = getattr(obj, "grasps", ())
    if grasps:
        return [(np.asarray(g.point_m), np.asarray(g.approach), str(g.label)) for g in grasps]
    return [(obj.grasp_point_m, -obj.grasp_normal, "catalogue grasp")]


def _run(obj: SimObject, centre: Array, axis: Array, reach_m: float) -> tuple[float, float]:
    """Extent (−a, +b) along ``axis`` of the solid run through ``centre``."""
    s = np.arange(0.0, reach_m, _STEP_M)
    plus = obj.contains(centre + np.outer(s, axis))
    minus = obj.contains(centre - np.outer(s, axis))
    b = s[np.argmin(plus)] if not plus.all() else reach_m
    a = s[np.argmin(minus)] if not minus.all() else reach_m
    return float(a), float(b)


def _grasp_axes(approach: Array) -> tuple[Array, Array]:
    up = np.array([0.0, 0.0, 1.0]) if abs(approach[2]) < _VERTICAL_COS else np.array([1.0, 0, 0])
    x = up - (up @ approach) * approach
    x /= np.linalg.norm(x)
    return x, np.cross(approach, x)


def hand_grasp(obj: SimObject, index: int) -> HandGrasp:
    """The EE1 hand's pose for grasp ``index`` of ``obj``.

    Raises
    ------
    ConfigError
        If the index is out of range, or the object is too thick for the jaws there.
    """
    grasps = object_grasps(obj)
    if not 0 <= index < len(grasps):
        raise ConfigError(f"grasp index must be in [0, {len(grasps) - 1}], got {index}")
    point, approach, label = grasps[index]
    approach = approach / np.linalg.norm(approach)
    probe = point + _STEP_M * approach
    _, depth_run = _run(obj, probe, approach, 2 * _PAD_DEPTH_INTO_M)
    depth = min(_PAD_DEPTH_INTO_M, 0.5 * depth_run)
    centre = point + depth * approach
    best: tuple[float, Array, Array, Array] | None = None
    for x in _grasp_axes(approach):
        a, b = _run(obj, centre, x, JAW_HALF_OPEN_M)
        thick = a + b
        mid = centre + 0.5 * (b - a) * x
        if best is None or thick < best[0]:
            best = (thick, x, np.cross(approach, x), mid)
    assert best is not None
    thick, x, y, mid = best
    if thick > 2 * (JAW_HALF_OPEN_M - _JAW_CLEARANCE_M):
        raise ConfigError(
            f"{obj.name} grasp {index} ({label}): {thick:.3f} m thick between the jaws, "
            f"more than the hand opens ({2 * (JAW_HALF_OPEN_M - _JAW_CLEARANCE_M):.3f} m)"
        )
    R = Rotation.from_matrix(np.column_stack([x, y, approach]))
    origin = mid - HAND_PAD_DEPTH_M * approach
    return HandGrasp(Transform(R, origin), thick, label)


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
