"""The second hand against the object: ray-cast guarded contacts and Coulomb friction at
the support.

Rays are cast in the object's own frame (the mesh is never moved): the start and direction
are mapped through the object's present pose in EE1, so a slipped object is met where it
really is.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from heftkit._rays import first_hits
from heftkit.errors import CollisionError
from heftkit.sim.objects import SimObject
from heftkit.spatial import Transform

if TYPE_CHECKING:
    from heftkit.sim.statics.config import StaticsConfig

__all__ = ["Contact", "Support", "SupportGeometry"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Contact:
    """Where a straight move meets the surface (EE1 frame)."""

    point_ee1_m: Array
    """Contact point (3,), m."""
    normal_ee1: Array
    """Outward unit surface normal (3,), opposing the travel direction."""
    distance_m: float
    """Distance travelled from the start, m."""


@dataclass(frozen=True)
class Support:
    """The settled support contact of a push (EE1 frame)."""

    point_ee1_m: Array
    """Where the hand ends up touching (3,), m."""
    force_ee1_n: Array | None
    """Force (3,) the hand exerts on the object, N; None when it lost the surface."""
    slid: bool
    """True when the push left the friction cone and the hand slid."""


class SupportGeometry:
    """Ray casts and friction on one object's mesh (object frame)."""

    def __init__(self, obj: SimObject) -> None:
        self.object = obj

    def cast(
        self, start_ee1: Array, u_ee1: Array, reach_m: float, T_ee1_object: Transform
    ) -> Contact | None:
        """The first surface point along the ray within ``reach_m``, or None (free).

        Raises
        ------
        CollisionError
            The start lies inside the object, or the surface met faces along the travel
            (an inside-out contact).
        """
        T_inv = T_ee1_object.inverse()
        start = T_inv.apply(start_ee1)
        u = np.asarray(T_inv.rotation.apply(u_ee1), dtype=float)
        if self.object.contains(start[None])[0]:
            raise CollisionError(
                f"the guarded move starts inside the object at "
                f"{np.round(start_ee1, 4).tolist()} (EE1); nothing moved"
            )
        mesh = self.object.mesh
        hits, _, tri = first_hits(mesh, [start], [u])
        if len(hits) == 0:
            return None
        hit = np.asarray(hits[0], dtype=float)
        dist = float(np.linalg.norm(hit - start))
        if dist > reach_m:
            return None
        normal = np.array(mesh.face_normals[tri[0]], dtype=float)
        if float(normal @ u) >= 0:
            raise CollisionError(
                "the surface met faces along the travel (an inside-out contact); nothing moved"
            )
        return Contact(
            T_ee1_object.apply(hit), np.asarray(T_ee1_object.rotation.apply(normal)), dist
        )

    def push_force(
        self,
        hit: Contact,
        d_ee1: Array,
        force_n: float,
        T_ee1_object: Transform,
        config: StaticsConfig,
    ) -> Support:
        """The settled push of ``force_n`` along ``d_ee1`` at ``hit`` under Coulomb friction.

        Inside the friction cone (``tan θ ≤ μ``, θ between the push and the inward normal)
        the hand pushes with the commanded force where it met the surface. Outside, it slides
        ``config.slide_m`` along the tangential part of the push (to the nearest surface
        point there) and pushes with what the cone allows there: the commanded force's
        normal part and μ times it tangentially (less than commanded), or loses the surface
        when the push no longer points into it.
        """
        mu = config.support_friction
        n = hit.normal_ee1
        inward = float(-(d_ee1 @ n))
        tangential = d_ee1 + inward * n
        t_size = float(np.linalg.norm(tangential))
        if inward > 0 and t_size <= mu * inward:
            return Support(hit.point_ee1_m, force_n * d_ee1, False)
        if t_size == 0:
            return Support(hit.point_ee1_m, None, True)
        target = hit.point_ee1_m + config.slide_m * tangential / t_size
        T_inv = T_ee1_object.inverse()
        mesh = self.object.mesh
        closest, _, tri = mesh.nearest.on_surface(T_inv.apply(target)[None])
        point = T_ee1_object.apply(np.array(closest[0]))
        n2 = np.asarray(
            T_ee1_object.rotation.apply(np.array(mesh.face_normals[tri[0]])), dtype=float
        )
        inward2 = float(-(d_ee1 @ n2))
        if inward2 <= 0:
            return Support(point, None, True)
        tan2 = d_ee1 + inward2 * n2
        t2 = float(np.linalg.norm(tan2))
        if t2 <= mu * inward2:
            return Support(point, force_n * d_ee1, True)
        f = force_n * inward2 * (-n2 + mu * tan2 / t2)
        return Support(point, f, True)
