"""Push directions into a measured contact that stay inside its friction cone (the
support's pushes, :mod:`heftkit.behaviour.support_ranking`): the cone's half-angle from the
robot's reported friction, the push nearest up and the candidate directions the support
scores."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from heftkit.behaviour.trial import Trial

__all__ = ["cone_directions", "push_cone_rad", "push_direction"]

Array = NDArray[np.float64]

#: Below this length of up's part along the surface (unit vectors) up points straight out
#: of it and any cone edge is as near: a dimensionless tolerance, only for exact degeneracy
#: (a distance tolerance here turned a 5e-7 tilt into an arbitrary edge).
_ANTIPARALLEL_TOL = 1e-12
#: Azimuths of each ring of push directions tried inside a contact's friction cone.
_CONE_AZIMUTHS = 12


def push_cone_rad(trial: Trial) -> float:
    """Half-angle of the cone about a contact's inward normal the pushes keep to, rad:
    ``atan(friction_share · μ)``, μ the robot's reported ``ee2_friction_coeff``."""
    mu = trial.limits.ee2_friction_coeff
    return float(np.arctan(trial.config.balance.friction_share * mu))


def push_direction(normal: Array, up: Array, cone_rad: float) -> Array:
    """The push (3,) into a contact of outward ``normal`` (3,) nearest ``up`` (3,) that stays
    within ``cone_rad`` of the inward normal (inside the friction cone: the hand does not
    slide): straight up where up lies within the cone (no sideways load on EE1), else
    the cone's edge toward up (a frictionless contact, cone 0: along the normal)."""
    inward = -normal / np.linalg.norm(normal)
    cos_up = float(np.clip(inward @ up, -1.0, 1.0))
    if cos_up >= np.cos(cone_rad):
        return up.copy()
    tangent = up - cos_up * inward
    size = float(np.linalg.norm(tangent))
    if size < _ANTIPARALLEL_TOL:  # up straight out of the surface: every edge is as near
        tangent = np.cross(inward, np.eye(3)[int(np.argmin(np.abs(inward)))])
        size = float(np.linalg.norm(tangent))
    d: Array = np.cos(cone_rad) * inward + np.sin(cone_rad) * tangent / size
    unit: Array = d / np.linalg.norm(d)
    return unit


def cone_directions(normal: Array, up: Array, cone_rad: float) -> Array:
    """Push directions (k, 3) inside the friction cone of a contact: first
    :func:`push_direction` (nearest up), then the inward normal and rings at the cone's
    edge and half-way (``_CONE_AZIMUTHS`` each); the support scores each by statics.
    Only the first for a frictionless contact (cone 0)."""
    first = push_direction(normal, up, cone_rad)
    if cone_rad <= 0:
        return first[None, :]
    inward = -normal / np.linalg.norm(normal)
    helper = np.eye(3)[int(np.argmin(np.abs(inward)))]
    e1 = np.cross(inward, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(inward, e1)
    phi = np.linspace(0.0, 2 * np.pi, _CONE_AZIMUTHS, endpoint=False)
    rows = [first[None, :], inward[None, :]]
    for angle in (cone_rad, 0.5 * cone_rad):
        ring = np.cos(angle) * inward + np.sin(angle) * (
            np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2
        )
        rows.append(ring)
    out: Array = np.vstack(rows)
    units: Array = out / np.linalg.norm(out, axis=1, keepdims=True)
    return units
