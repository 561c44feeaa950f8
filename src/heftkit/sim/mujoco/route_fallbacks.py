"""EE2's routes when no hand-made joint line to an approach start is clear: in along the
approach line on IK points seeded one by the next, the way an earlier guarded line went,
and back along the joint paths the arm travelled since EE1 last moved
(:class:`~heftkit.sim.mujoco.roadmap.Roadmap`), each checked with the same joint-line
collision checks as every route.

:class:`FallbackRoutes` is a base of :class:`~heftkit.sim.mujoco.routes.Ee2Routes`, which
implements the IK and clearance primitives it declares.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from itertools import pairwise

import numpy as np
from numpy.typing import NDArray

from heftkit.sim.mujoco.cartesian import LineTrace
from heftkit.sim.mujoco.engine import ARM_DOF
from heftkit.sim.mujoco.hands import TOOL_RADIUS_M
from heftkit.sim.mujoco.ik import ArmIK
from heftkit.sim.mujoco.roadmap import Roadmap

__all__ = ["ROUTE_CLEARANCE_M", "FallbackRoutes"]

Array = NDArray[np.float64]

#: Least distance of EE2's arm (links, sensor, rod and tool) from the object and the robot's
#: other bodies on a route, m (``joint_planner.JointPlanner``; its lines are checked at
#: ``MujocoConfig.route_max_step_rad``).
ROUTE_CLEARANCE_M = 0.005
#: Back-offs along the approach (m) from which an approach may come in along its line, and
#: the spacing of that line's IK points, m.
_LINE_IN_BACKOFFS_M = (0.06, 0.15, 0.3)
_LINE_IN_STEP_M = 0.03
#: How near (m) a sample of an earlier guarded line (``cartesian.LineTrace``) must have
#: come to an approach start for the approach to come the way that line went.
_FOLLOW_NEAR_M = 0.04
#: Roadmap nodes tried as the way onto it (nearest EE2's joints first) and as the way off
#: it (nearest the approach start first), and how near (m) the tool centre of a way off
#: must lie to the start's.
_ROADMAP_TRIES = 8
_ROADMAP_NEAR_M = 0.15
#: Edges of the roadmap, travelled already, are checked again only for contact (the
#: object may have settled a little in the hand since), m.
_TRAVELLED_CLEARANCE_M = 0.0
#: A roadmap route's via points are joined past their neighbours where the joint line is
#: clear: the farthest of this many evenly spaced later points is tried first.
_SHORTCUT_TRIES = 4


class FallbackRoutes(ABC):
    """The route families of an approach after the straight and by-home ones (a base of
    ``Ee2Routes``, which sets these attributes and implements the primitives below)."""

    ik: ArmIK
    q_home: Array
    """Both arms' joint angles (14,) with EE2 at its home pose, rad."""
    _lines: list[LineTrace]
    _roadmap: Roadmap

    @abstractmethod
    def _tool_ik(self, q: Array, front_w: Array, d_w: Array) -> Array | None:
        """Joint angles (14,) from ``q`` that put EE2's sphere front at ``front_w`` moving
        along ``d_w`` with its arm clear of the object, or None."""

    @abstractmethod
    def _clear_route(self, q0: Array, q1: Array, start_w: Array, d_w: Array) -> list[Array] | None:
        """Waypoints (each (14,)) from ``q0`` to ``q1`` whose joint-space lines keep EE2's
        arm clear of the object at their inner points, or None."""

    @abstractmethod
    def _backed_off(self, q0: Array) -> list[Array]:
        """Joint angles (each (14,)) with EE2 backed off along the last line from where it
        is (none before the first line)."""

    @abstractmethod
    def _route_clear(self, q0: Array, route: list[Array]) -> bool:
        """Whether every joint-space line of ``q0`` then ``route`` keeps EE2 clear."""

    @abstractmethod
    def _segment_clear(self, q0: Array, q1: Array, clearance_m: float = ROUTE_CLEARANCE_M) -> bool:
        """Whether EE2's arm stays ``clearance_m`` (m) clear along the joint-space line
        ``q0`` → ``q1`` (both (14,))."""

    def _line_in_route(self, q0: Array, start_w: Array, d_w: Array) -> list[Array] | None:
        """Waypoints (each (14,)) from ``q0`` to EE2 at ``start_w`` whose last part comes in
        along ``d_w`` from a point backed off by each of :data:`_LINE_IN_BACKOFFS_M`, on
        IK solutions each seeded by the one before (:data:`_LINE_IN_STEP_M` apart), the
        backed-off point reached straight, by home, or by home after leaving along the
        last line; the first whose joint-space lines keep EE2's arm clear, or None."""
        home = self._with_home_ee2(q0)
        leaves = self._backed_off(q0)
        for back_m in _LINE_IN_BACKOFFS_M:
            pre_w = start_w - back_m * d_w
            for seed in (home, q0):
                pre = self._tool_ik(seed, pre_w, d_w)
                if pre is None:
                    continue
                line = self._line_in(pre, pre_w, start_w, d_w)
                if line is None:
                    continue
                heads: list[list[Array]] = [[pre], [home, pre], *([lv, home, pre] for lv in leaves)]
                for head in heads:
                    if self._route_clear(q0, [*head, *line]):
                        return [*head, *line]
        return None

    def _earlier_line_route(self, q0: Array, start_w: Array, d_w: Array) -> list[Array] | None:
        """Waypoints (each (14,)) from ``q0`` to EE2 at ``start_w`` (3,) moving along
        ``d_w`` (3,) the way an earlier guarded line went: to the start of the line one of
        whose samples came nearest ``start_w`` (within :data:`_FOLLOW_NEAR_M`; straight or
        by the routes of :meth:`_clear_route`), along its samples to that one, then to
        ``start_w`` (IK seeded there); None when no line came so near or the route is not
        clear."""
        best: tuple[float, LineTrace, int] | None = None
        for trace in self._lines:
            for k, (front_w, _) in enumerate(trace.samples):
                gap = float(np.linalg.norm(front_w - start_w))
                if gap <= _FOLLOW_NEAR_M and (best is None or gap < best[0]):
                    best = (gap, trace, k)
        if best is None:
            return None
        _, trace, k = best
        along = [self._keep_ee1(q, q0) for _, q in trace.samples[: k + 1]]
        end = self._tool_ik(along[-1], start_w, d_w)
        if end is None:
            return None
        q_start = self._keep_ee1(trace.q_start, q0)
        heads = [[q_start]]
        head = self._clear_route(q0, q_start, trace.start_w, trace.d_w)
        if head is not None:
            heads.append(head)
        for h in heads:
            route = [*h, *along, end]
            if self._route_clear(q0, route):
                return route
        return None

    def _roadmap_route(self, q0: Array, start_w: Array, d_w: Array) -> list[Array] | None:
        """Waypoints (each (14,)) from ``q0`` to EE2 at ``start_w`` (3,) moving along
        ``d_w`` (3,) by the roadmap: onto it at one of the :data:`_ROADMAP_TRIES` nodes
        nearest ``q0`` on a clear joint line (or at ``q0``'s own node), along travelled
        edges (each checked again for contact only) to a node whose tool centre lies
        within :data:`_ROADMAP_NEAR_M` of the start's, then on a clear joint line to the
        start (IK seeded there); via points joined past their neighbours where clear
        (:meth:`_shortcut`). None when no such path is found."""
        rm = self._roadmap
        if not len(rm):
            return None
        entries = []
        for i in rm.nearest(q0, _ROADMAP_TRIES):
            node = rm.nodes[i]
            gap = float(np.max(np.abs(node - q0)))
            if gap <= rm.same_rad or self._segment_clear(q0, node):
                entries.append(i)
        if not entries:
            return None
        centre_w = start_w - TOOL_RADIUS_M * d_w
        centres = np.array(
            [self.ik.frame_pose(q, "a2_tool_center").translation_m for q in rm.nodes]
        )
        gaps = np.linalg.norm(centres - centre_w, axis=1)
        for j in np.argsort(gaps, kind="stable")[:_ROADMAP_TRIES]:
            if gaps[j] > _ROADMAP_NEAR_M:
                break
            exit_q = self._keep_ee1(rm.nodes[int(j)], q0)
            end = self._tool_ik(exit_q, start_w, d_w)
            if end is None or not self._segment_clear(exit_q, end):
                continue
            path = self._travelled_path(entries, int(j))
            if path is None:
                continue
            points = [q0, *(self._keep_ee1(rm.nodes[i], q0) for i in path)]
            if float(np.max(np.abs(points[1] - q0))) <= rm.same_rad:
                points.pop(1)
            return [*self._shortcut(points)[1:], end]
        return None

    def _travelled_path(self, entries: list[int], goal: int) -> list[int] | None:
        """Roadmap nodes of the shortest path from one of ``entries`` to ``goal`` whose
        edges are still free of contact (:data:`_TRAVELLED_CLEARANCE_M`; an edge that is
        not is dropped and the search runs again), or None."""
        rm = self._roadmap
        while True:
            path = rm.shortest(entries, goal)
            if path is None:
                return None
            bad = next(
                (
                    (a, b)
                    for a, b in pairwise(path)
                    if not self._segment_clear(rm.nodes[a], rm.nodes[b], _TRAVELLED_CLEARANCE_M)
                ),
                None,
            )
            if bad is None:
                return path
            rm.remove_edge(*bad)

    def _shortcut(self, points: list[Array]) -> list[Array]:
        """``points`` (each (14,)), a path whose consecutive points are joined clear, with
        via points dropped where a clear joint line joins farther ones (up to
        :data:`_SHORTCUT_TRIES` later points tried from each, the farthest first)."""
        out = [points[0]]
        i = 0
        while i < len(points) - 1:
            later = np.unique(np.linspace(i + 1, len(points) - 1, _SHORTCUT_TRIES).round())
            nxt = i + 1
            for j in (int(k) for k in later[::-1]):
                if j == i + 1 or self._segment_clear(points[i], points[j]):
                    nxt = j
                    break
            out.append(points[nxt])
            i = nxt
        return out

    def _line_in(self, q: Array, from_w: Array, to_w: Array, d_w: Array) -> list[Array] | None:
        """IK solutions (each (14,)) along the straight line of EE2's sphere front from
        ``from_w`` to ``to_w`` (world, m), each seeded by the one before (the first by
        ``q`` (14,)), the last at ``to_w``; None when a point has none."""
        n = max(int(np.ceil(float(np.linalg.norm(to_w - from_w)) / _LINE_IN_STEP_M)), 1)
        out: list[Array] = []
        for k in range(1, n + 1):
            found = self._tool_ik(q, from_w + (k / n) * (to_w - from_w), d_w)
            if found is None:
                return None
            q = found
            out.append(q)
        return out

    def _with_home_ee2(self, q: Array) -> Array:
        """``q`` (14,) with arm 2's joints at their home angles."""
        out = q.copy()
        out[ARM_DOF:] = self.q_home[ARM_DOF:]
        return out

    @staticmethod
    def _keep_ee1(q: Array, q_now: Array) -> Array:
        """``q`` (14,) with arm 1's joints of ``q_now`` (14,) (EE1 holds still)."""
        out = q.copy()
        out[:ARM_DOF] = q_now[:ARM_DOF]
        return out
