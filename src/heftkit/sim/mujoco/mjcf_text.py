"""MJCF text helpers shared by the scene's builders: number formatting, inertial and
robot-geom elements, and the collision bits that keep the robot, the object and its
support apart (robot geoms collide with the object only; the object with the support)."""

from __future__ import annotations

import numpy as np

__all__ = ["OBJECT_BITS", "ROBOT_BITS", "SUPPORT_BITS", "fmt", "inertial", "robot_geom"]

#: Collision bits: robot geoms collide with the object only; the object with the support.
ROBOT_BITS = (1, 0)
OBJECT_BITS = (2, 5)
SUPPORT_BITS = (4, 2)


def fmt(v: object) -> str:
    return " ".join(f"{float(x):.9g}" for x in np.ravel(np.asarray(v, dtype=float)))


def inertial(mass: float, com: object, fullinertia: object) -> str:
    return f'<inertial pos="{fmt(com)}" mass="{mass:.9g}" fullinertia="{fmt(fullinertia)}"/>'


def robot_geom(body: str, extra: str) -> str:
    return f'<geom name="{body}" contype="{ROBOT_BITS[0]}" conaffinity="{ROBOT_BITS[1]}" {extra}/>'
