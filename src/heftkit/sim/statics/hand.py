"""The second hand of a :class:`~heftkit.sim.statics.robot.StaticsRobot`: where it may go
and how it meets the object. Its start and path must lie in the second arm's reach and
outside the holding hand's clearance ball; a ray cast from where it really is finds the
contact on the object as it now hangs in the hand (:class:`~heftkit.sim.statics.contact.
SupportGeometry`), measured with noise; a push it then holds is kept in the object frame
(it moves with the object). :class:`_SecondHand` holds the methods on the state of the
statics world (:mod:`heftkit.sim.statics.world`) and the robot's hand poses.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from heftkit.behaviour.robot import WrenchStream
from heftkit.errors import CollisionError, ReachLimitError
from heftkit.sim.statics.contact import Contact, SupportGeometry
from heftkit.sim.statics.world import _Push, _StaticsWorld
from heftkit.spatial import Transform

__all__ = ["PATH_CHECK_STEP_M"]

Array = NDArray[np.float64]

#: Spacing of the reach checks along a path, m.
PATH_CHECK_STEP_M = 0.02


class _SecondHand(_StaticsWorld):
    """The second hand's moves and contacts (module docstring), a base of
    :class:`~heftkit.sim.statics.robot.StaticsRobot`, which sets up the state below."""

    _p_world_ee1: Array
    _p_world_ee2: Array
    _geometry: SupportGeometry
    _contact_rng: np.random.Generator

    if TYPE_CHECKING:

        def T_world_ee1(self) -> Transform:
            """The holding hand's sensor pose in the world, now (the robot's)."""
            ...

        def reachable(self, points_ee1_m: ArrayLike) -> NDArray[np.bool_]:
            """Mask of the points (EE1) the second hand reaches now (the robot's)."""
            ...

    def _to_object(self, p_ee1: Array) -> Array:
        return self._T_now().inverse().apply(p_ee1)

    def _world_to_ee1(self, p_world: Array, R_world_ee1: Rotation) -> Array:
        return np.asarray(R_world_ee1.inv().apply(p_world - self._p_world_ee1), dtype=float)

    def _cast(self, start: Array, u: Array, reach_m: float) -> Contact | None:
        clearance = self.config.reach.clearance_m
        if float(np.linalg.norm(start)) < clearance:
            raise CollisionError(
                f"start {np.round(start, 3).tolist()} (EE1) lies in the holding hand's "
                f"clearance ball ({clearance} m)"
            )
        if not self.reachable(start[None])[0]:
            raise ReachLimitError(f"start {np.round(start, 3).tolist()} (EE1) is out of reach")
        if self.dropped:
            return None
        return self._geometry.cast(start, u, reach_m, self._T_now())

    def _check_path(self, start: Array, u: Array, travel_m: float) -> None:
        s = float(np.clip(-(start @ u), 0.0, travel_m))
        if float(np.linalg.norm(start + s * u)) < self.config.reach.clearance_m:
            raise CollisionError(
                "the path runs through the holding hand's clearance ball; nothing moved"
            )
        k = max(int(np.ceil(travel_m / PATH_CHECK_STEP_M)), 1)
        pts = start + np.linspace(0.0, travel_m, k + 1)[:, None] * u
        ok = self.reachable(pts)
        if not ok.all():
            bad = pts[int(np.argmin(ok))]
            raise ReachLimitError(
                f"the path leaves the second arm's reach at {np.round(bad, 3).tolist()} (EE1)"
            )

    def _transit_to(self, start_ee1: Array) -> WrenchStream | None:
        target = self.T_world_ee1().apply(start_ee1)
        self._push = None
        dist = float(np.linalg.norm(target - self._p_world_ee2))
        stream = self._record(self._t + dist / self.config.hand_speed_m_s)
        self._p_world_ee2 = target
        return stream

    def _orient_ee2(self, u_ee1: Array) -> None:
        u_world = self._R_world_ee1.apply(u_ee1)
        self._R_world_ee2 = Rotation.align_vectors([u_world], [[0.0, 0.0, 1.0]])[0]

    def _measured(self, hit: Contact) -> tuple[Array, Array]:
        cfg = self.config
        point = hit.point_ee1_m + self._contact_rng.normal(size=3) * cfg.contact_point_noise_m
        tilt = self._contact_rng.normal(size=3) * cfg.contact_normal_noise_rad
        normal = Rotation.from_rotvec(tilt).apply(hit.normal_ee1)
        return point, normal / np.linalg.norm(normal)

    def _press(self, point_ee1: Array, force_ee1: Array) -> None:
        f_world = np.asarray(self._R_world_ee1.apply(force_ee1), dtype=float)
        self._push = _Push(self._to_object(point_ee1), f_world)
