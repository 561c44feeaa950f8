"""A ray-casting guarded move on a known mesh: the simulated EE2 touch.

Implements :class:`heftkit.behaviour.touch.Toucher` for the confirming-touch loop
(:func:`heftkit.behaviour.plan_with_confirmation`) on a catalogue object or any mesh.

A move that starts inside the solid is a collision (:class:`heftkit.errors.CollisionError`),
never a free path nor the inside-out contact a ray cast from inside finds (the exit face,
its normal along the travel); a contact whose normal does not oppose the travel is rejected
the same way.
"""

from __future__ import annotations

import numpy as np
import trimesh
from numpy.typing import NDArray

from heftkit._rays import contains, first_hits
from heftkit._validation import as_array, as_unit_vectors, check_positive
from heftkit.behaviour.touch import Touch
from heftkit.errors import CollisionError, InvalidValueError
from heftkit.sim.objects import SimObject
from heftkit.spatial import Transform

__all__ = ["MeshToucher"]

Array = NDArray[np.float64]

#: A guarded move's direction must have length 1 within this (the planner's are exact).
DIRECTION_TOLERANCE = 1e-6


class MeshToucher:
    """Touch a mesh along straight guarded moves (noise-free; frame of the mesh given).

    Parameters
    ----------
    mesh
        Watertight mesh in the frame the touches are asked in (e.g. EE1), m.
    """

    def __init__(self, mesh: trimesh.Trimesh) -> None:
        if len(mesh.faces) == 0:
            raise InvalidValueError("MeshToucher needs a mesh with faces")
        self.mesh = mesh
        self.n_touches = 0
        """Touches made so far."""

    @classmethod
    def from_object(cls, obj: SimObject, T_frame_object: Transform | None = None) -> MeshToucher:
        """Touch a catalogue object placed by ``T_frame_object`` (identity by default)."""
        mesh = obj.mesh.copy()
        if T_frame_object is not None:
            mesh.apply_transform(T_frame_object.as_matrix())
        return cls(mesh)

    def touch(self, start_m: Array, direction: Array, max_distance_m: float) -> Touch | None:
        """The first surface point along the ray within ``max_distance_m``, with its normal.

        Raises
        ------
        InvalidValueError
            ``direction`` is not a unit vector.
        CollisionError
            ``start_m`` lies inside the mesh, or the surface met faces along the travel
            (an inside-out contact); nothing is recorded as touched or free.
        """
        start = as_array(start_m, (3,), "start_m")
        u = as_unit_vectors(direction, (3,), "direction", DIRECTION_TOLERANCE)
        check_positive(max_distance_m, "max_distance_m")
        if bool(contains(self.mesh, start[None])[0]):
            raise CollisionError(
                f"guarded move starts inside the object at {np.round(start, 4).tolist()}"
            )
        self.n_touches += 1
        hits, _, tri = first_hits(self.mesh, [start], [u])
        if len(hits) == 0:
            return None
        hit = np.asarray(hits[0], dtype=float)
        if float(np.linalg.norm(hit - start)) > max_distance_m:
            return None
        normal = np.array(self.mesh.face_normals[tri[0]], dtype=float)
        if float(normal @ u) >= 0:
            raise CollisionError(
                f"contact at {np.round(hit, 4).tolist()} has a normal along the travel "
                "(an inside-out contact): rejected"
            )
        return Touch(hit, normal)
