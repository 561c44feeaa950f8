"""EE2's routes around the held object: the approach to a touch or push start, the back-off
from a contact, and the retract home, each on joint-space lines whose inner points keep
EE2's arm clear of the object (straight, by home, by points backed off along the approach
or the last line, the way an earlier guarded line went, back along the joint paths the arm
travelled since EE1 last moved (:class:`~heftkit.sim.mujoco.roadmap.Roadmap`), or the way
the last approach came), and, where none of those is clear, a path planned by
:class:`~heftkit.sim.mujoco.joint_planner.JointPlanner` (OMPL RRTConnect), whose collision
checks every route's lines share.

:class:`Ee2Routes` is a base of :class:`~heftkit.sim.mujoco.motion.Motion`: the routes
plan with its IK and move with its joint-space moves and Cartesian tracking. The families
tried after the straight and by-home ones live in
:mod:`~heftkit.sim.mujoco.route_fallbacks`.
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Callable
from itertools import pairwise

import numpy as np
from numpy.typing import NDArray

from heftkit.errors import ReachLimitError
from heftkit.sim.mujoco.cartesian import A2_LINKS, TICK_S, LineTrace
from heftkit.sim.mujoco.config import MujocoConfig
from heftkit.sim.mujoco.engine import Engine
from heftkit.sim.mujoco.hands import TOOL_RADIUS_M
from heftkit.sim.mujoco.ik import ArmIK
from heftkit.sim.mujoco.joint_planner import JointPlanner
from heftkit.sim.mujoco.roadmap import Roadmap
from heftkit.sim.mujoco.route_fallbacks import ROUTE_CLEARANCE_M, FallbackRoutes
from heftkit.sim.objects import SimObject
from heftkit.spatial import Transform

__all__ = ["ROUTE_CLEARANCE_M", "Ee2Routes"]

Array = NDArray[np.float64]

#: Back-offs along the approach (m) of the via points an EE2 approach may route through.
_APPROACH_BACKOFFS_M = (0.15, 0.3)
#: Two configurations this close (rad, largest joint) are one node of the travelled
#: roadmap (``roadmap.Roadmap``): the end of one motion and the start of the next.
ROADMAP_SAME_RAD = 1e-3
#: Starts backed off along the approach line (m) an approach goes to when no route reaches
#: the asked start, and the spacing (m) of the points checked outside the object on the
#: line from there to the asked start.
_START_BACKOFFS_M = (0.04, 0.1)
_OUTSIDE_STEP_M = 0.01
#: Spacing (m) of the IK points on which a support push's line is checked for the rod
#: before the approach (``Ee2Routes._push_line_clear``).
_PUSH_CHECK_STEP_M = 0.02
#: Largest lag (rad, any joint) of the arm behind its reference at the end of the
#: retract's back-off with which the retract's joint route starts at once (more: it settles
#: first; the back-off leaves a just released push's arm springing back).
_RETRACT_LAG_RAD = 0.01


class Ee2Routes(FallbackRoutes):
    """EE2's approach, back-off and retract routes (a base of ``Motion``, which sets these
    attributes when it builds the scene and implements the motion primitives below)."""

    obj: SimObject
    cfg: MujocoConfig
    engine: Engine
    ik: ArmIK
    planner: JointPlanner
    """EE2's joint-space planner; its checks are every route's (:meth:`_segment_clear`)."""
    q_home: Array
    """Both arms' joint angles (14,) with EE2 at its home pose, rad."""
    watch_slip: Callable[[], None]
    _a2_geoms: list[str]
    _last_line_w: Array | None
    _push_hold: tuple[Array, float, Array] | None
    _way_back: list[Array]
    _line_start_q: Array | None
    _lines: list[LineTrace]
    _roadmap: Roadmap

    @abstractmethod
    def _solve(
        self,
        q: Array,
        site: str,
        target: Transform,
        *,
        avoid: str | None = None,
        orientation: bool = True,
        iters: int | None = None,
        accept: Callable[[Array], bool] | None = None,
    ) -> Array | None:
        """IK for ``site`` at ``target`` from ``q`` (14,) and perturbed seeds (the first
        converged solution ``accept`` takes, when given), or None."""

    @abstractmethod
    def _track(self, target: Transform) -> None:
        """One differential-IK tick of EE2's tool centre toward ``target`` (world)."""

    @abstractmethod
    def _move_q(
        self,
        q_goal: Array,
        what: str,
        *,
        allow_ee2: bool = False,
        check_slip: bool = True,
        speed_rad_s: float | None = None,
        settle: bool = True,
    ) -> None:
        """A watched joint-space move to ``q_goal`` (14,), then settling (unless not
        ``settle``)."""

    @abstractmethod
    def _settle(self) -> None:
        """Settle where the robot is (adaptive, see ``Motion``)."""

    @abstractmethod
    def _leave_contact(self) -> None:
        """Back EE2 off the object along the last line while it touches it."""

    @abstractmethod
    def _a2_touching(self) -> bool:
        """Whether EE2 touches the object now."""

    @abstractmethod
    def unload(self) -> Array | None:
        """Let go of a held push; the contact force's direction (3,) before, or None."""

    @abstractmethod
    def _tool_target(self, point_w: Array, d_w: Array) -> Transform:
        """Tool-centre pose whose sphere touches ``point_w`` (3,) moving along ``d_w`` (3,)."""

    def approach(self, start_w: Array, d_w: Array, *, push_to_w: Array | None = None) -> Array:
        """Move EE2 (clear of the object) to where its sphere's front is at ``start_w``
        (3,), to move on along ``d_w`` (3,), or farther back on that line; returns the
        start (3,) (world, m) it went to. ``push_to_w`` (3,), a support push's point: the
        arm configuration at the start is chosen so that its rod stays clear along the
        line to it where one does (:meth:`_start_ik`).

        EE2 first backs off any contact it still has (a guarded move ends touching the
        object), then follows a joint-space route whose inner points keep the arm clear of
        the object: straight, else by its home pose, else by home and a point backed off
        along the approach, else to that point and in; each for the IK solution from
        where EE2 is, then for the one from its home; then a path the joint planner finds
        to either solution (:meth:`_planned`); then in along the approach line, the
        way an earlier guarded line went, or back the way the arm went
        (:meth:`_roadmap_route`). When none reaches ``start_w``, the same for starts
        backed off along the line by :data:`_START_BACKOFFS_M` while the line from there
        to ``start_w`` stays outside the object (the motion that follows comes in along
        it: chair g0 of seed 0, shape probes and support pushes refused because the IK
        solution at the start itself left a link within 5 mm of the frame). No clear
        route: :class:`ReachLimitError` (the one for ``start_w``), after the back-off only
        (no approach motion)."""
        self._push_hold = None
        self._leave_contact()
        eng = self.engine
        self._sync_object()
        q_now = eng.q_ref.copy()
        first: ReachLimitError | None = None
        for back_m in (0.0, *_START_BACKOFFS_M):
            s_w = start_w - back_m * d_w
            if back_m > 0.0 and not self._outside_object(s_w, start_w):
                break
            try:
                route, q = self._route_to(q_now, s_w, d_w, push_to_w)
            except ReachLimitError as exc:
                first = first or exc
                continue
            # the way back, should the retract find no clear route of its own
            self._way_back = [*reversed([q_now, *route[:-1]])]
            self._line_start_q = q.copy()
            self._travel(route, "the EE2 approach")
            return s_w
        assert first is not None
        raise first

    def _start_ik(
        self, q: Array, start_w: Array, d_w: Array, push_to_w: Array | None = None
    ) -> Array | None:
        """Joint angles (14,) from ``q`` (14,) with EE2's sphere front at ``start_w`` (3,)
        moving along ``d_w`` (3,): the first IK solution, unless it leaves the arm nearer
        the object than :data:`ROUTE_CLEARANCE_M`, then the first that does not (a route
        ends there: its last joint line's inner points lie as near; chair g0 and
        hand_truck g0 of seed 0 refused most approaches so, a link 1-5 mm off the
        object at the start's first solution); None when none converges.

        With ``push_to_w`` (3,), a support push's point: when that choice would run the
        rod into the object on the line to the point (:meth:`_push_line_clear`), the first
        clear solution whose line keeps the rod clear, where one converges (else the same
        choice). The lines track the tool's position only, their IK keeping the links (not
        the rod) off the object, so the configuration at the start decides where the rod
        goes: seed-3 stanchion g4 and seed-1 stanchion g4 (session 15) refused two and
        three support pushes up under the base disc, the rod, angled up from the tool,
        meeting the disc's rim."""
        target = self._tool_target(start_w, d_w)
        q1 = self._solve(q, "a2_tool_center", target, avoid="a2_", orientation=False)
        if q1 is None or self.planner.valid(q1):
            chosen = q1
        else:
            clear = self._solve(
                q,
                "a2_tool_center",
                target,
                avoid="a2_",
                orientation=False,
                accept=self.planner.valid,
            )
            chosen = q1 if clear is None else clear
        if push_to_w is None or chosen is None:
            return chosen
        if self._push_line_clear(chosen, start_w, push_to_w, d_w):
            return chosen

        def clear_line(q_try: Array) -> bool:
            return bool(self.planner.valid(q_try)) and self._push_line_clear(
                q_try, start_w, push_to_w, d_w
            )

        better = self._solve(
            q, "a2_tool_center", target, avoid="a2_", orientation=False, accept=clear_line
        )
        return chosen if better is None else better

    def _push_line_clear(self, q: Array, start_w: Array, end_w: Array, d_w: Array) -> bool:
        """Whether EE2's rod keeps :data:`ROUTE_CLEARANCE_M` from the object on the line
        of its sphere front from ``start_w`` to ``end_w`` (each (3,), world, m) along
        ``d_w`` (3,), started from ``q`` (14,): IK points :data:`_PUSH_CHECK_STEP_M` apart,
        each from the one before, solved as the line's ticks track (position only, the
        links kept off the object). True where a point does not converge (the line then
        strains and says so itself)."""
        length = float((end_w - start_w) @ d_w)
        n = max(int(np.ceil(length / _PUSH_CHECK_STEP_M)), 1)
        for k in range(1, n + 1):
            target = self._tool_target(start_w + (k / n) * length * d_w, d_w)
            try:
                res = self.ik.solve(q, "a2_tool_center", target, avoid=A2_LINKS, orientation=False)
            except ReachLimitError:  # the QP had no solution there
                return True
            if not res.converged:
                return True
            q = self._keep_ee1(res.q, q)
            if self.ik.collisions(q, ["a2_rod"], ROUTE_CLEARANCE_M):
                return False
        return True

    def _outside_object(self, a_w: Array, b_w: Array) -> bool:
        """Whether the segment ``a_w`` → ``b_w`` (each (3,), world, m) lies outside the
        object at points :data:`_OUTSIDE_STEP_M` apart."""
        n = max(int(np.ceil(float(np.linalg.norm(b_w - a_w)) / _OUTSIDE_STEP_M)), 1)
        pts = a_w + np.linspace(0.0, 1.0, n + 1)[:, None] * (b_w - a_w)
        local = self.engine.object_pose().inverse().apply(pts)
        return not bool(np.any(self.obj.contains(local)))

    def _arm_clear(self) -> bool:
        """Whether EE2's arm at its reference keeps :data:`ROUTE_CLEARANCE_M` from the
        object where it is now (the joint planner's validity check)."""
        self._sync_object()
        return bool(self.planner.valid(self.engine.q_ref.copy()))

    def _route_to(
        self, q_now: Array, start_w: Array, d_w: Array, push_to_w: Array | None = None
    ) -> tuple[list[Array], Array]:
        """The route (waypoints, each (14,)) from ``q_now`` (14,) to EE2 at ``start_w``
        (3,) moving along ``d_w`` (3,) and its last joint angles (14,) (the families of
        :meth:`approach`; ``push_to_w`` as there).

        Raises
        ------
        ReachLimitError
            No IK solution at the start, or no clear route to it.
        """
        q = self._start_ik(q_now, start_w, d_w, push_to_w)
        if q is None:
            raise ReachLimitError(
                f"EE2 approach start {np.round(start_w, 3).tolist()} (world) is out of reach "
                "or not clear of the object"
            )
        route = self._clear_route(q_now, q, start_w, d_w)
        q_home: Array | None = None
        if route is None:
            # the IK from where EE2 is may end in an arm configuration no clear route
            # reaches; the one from EE2's home may (chair g0 of the seed-0 sweep: each
            # support push refused after the touches, the same push from home was clear)
            q_home = self._start_ik(self._with_home_ee2(q_now), start_w, d_w, push_to_w)
            if q_home is not None:
                route = self._clear_route(q_now, q_home, start_w, d_w)
                q = q_home if route is not None else q
        if route is None:
            # no hand-made route: plan one (OMPL RRTConnect, session 10), to either
            # IK solution (hand_truck g0, g1, g3 of seed 0 refused most shape probes and
            # every support push as unroutable)
            for goal in (q, q_home):
                if goal is not None and (planned := self._planned(q_now, goal)) is not None:
                    route, q = planned, planned[-1]
                    break
        if route is None:
            # both IK solutions may sit in arm configurations that no joint-space line
            # from a clear pose reaches: come in along the approach line instead, each
            # point's IK seeded by the last (stanchion g4 of the seed-0 sweep: each
            # support push refused, the touches that found those points had come in so)
            route = self._line_in_route(q_now, start_w, d_w)
            q = route[-1] if route is not None else q
        if route is None:
            # the start may lie on the way an earlier guarded line went (a support push at
            # a point a touch found: chair g4 of seed 0 refused its push at the point its
            # touch from below had reached)
            route = self._earlier_line_route(q_now, start_w, d_w)
            q = route[-1] if route is not None else q
        if route is None:
            # the way the arm went before: back along the motions it made since EE1 last
            # moved (each clear, as travelled) to the one nearest the start (chair g0 of
            # seed 0: every support push at the point its first touch had reached was
            # refused, that touch's line clear at every sample but its start not reachable
            # on one clear joint line from where a refused shape probe had left EE2)
            route = self._roadmap_route(q_now, start_w, d_w)
            q = route[-1] if route is not None else q
        if route is None:
            raise ReachLimitError(
                f"EE2 approach start {np.round(start_w, 3).tolist()} (world): no route of the "
                "arm to it stays clear of the object (straight, by home, by a backed-off "
                "point, along an earlier guarded line, or the way the arm went before)"
            )
        return route, q

    def _travel(self, route: list[Array], what: str, *, allow_ee2: bool = False) -> None:
        """Joint-space moves through ``route`` (each (14,)), settling at the last only;
        each move completed is an edge of the roadmap (a collision ends the route there,
        and leaves none), the first joined to the last node the roadmap recorded."""
        for k, waypoint in enumerate(route, start=1):
            before = self.engine.q_ref.copy()
            self._roadmap.trail(before, 0.0)  # joined to where the ticks left the arm
            self._move_q(waypoint, what, allow_ee2=allow_ee2, settle=k == len(route))
            self._roadmap.add_path([before, waypoint])

    def _clear_route(self, q0: Array, q1: Array, start_w: Array, d_w: Array) -> list[Array] | None:
        """Waypoints (each (14,)) from ``q0`` to ``q1`` whose joint-space lines keep EE2's
        arm clear of the object at their inner points, or None."""
        home = self._with_home_ee2(q0)
        pres = [
            pre
            for back_m in _APPROACH_BACKOFFS_M
            if (pre := self._tool_ik(home, start_w - back_m * d_w, d_w)) is not None
        ]
        # EE2 may sit close to the object after a touch: leave along the last line first
        leaves = self._backed_off(q0)
        routes: list[list[Array]] = [[q1], [home, q1], *([home, p, q1] for p in pres)]
        routes += [[p, q1] for p in pres]  # in along the approach line from where EE2 is
        routes += [[lv, home, q1] for lv in leaves]
        routes += [[lv, home, p, q1] for lv in leaves for p in pres]
        for route in routes:
            if self._route_clear(q0, route):
                return route
        return None

    def _tool_ik(self, q: Array, front_w: Array, d_w: Array) -> Array | None:
        """Joint angles (14,) from ``q`` that put EE2's sphere front at ``front_w`` moving
        along ``d_w`` with its arm clear of the object, or None."""
        target = self._tool_target(front_w, d_w)
        return self._solve(q, "a2_tool_center", target, avoid="a2_", orientation=False)

    def _backed_off(self, q0: Array) -> list[Array]:
        """Joint angles (each (14,)) with EE2 backed off along the last line from where it
        is, by each of the approach back-offs (none before the first line)."""
        d_w = self._last_line_w
        if d_w is None:
            return []
        centre = self.engine.site_pose("a2_", "tool_center").translation_m
        out = []
        for back_m in _APPROACH_BACKOFFS_M:
            q = self._tool_ik(q0, centre - back_m * d_w + TOOL_RADIUS_M * d_w, d_w)
            if q is not None:
                out.append(q)
        return out

    def _route_clear(self, q0: Array, route: list[Array]) -> bool:
        """Whether every joint-space line of ``q0`` then ``route`` keeps EE2 clear (near
        its two ends free of contact only: ``joint_planner.END_SLACK_RAD``)."""
        ends = (q0, route[-1])
        return all(self.planner.line_clear(a, b, ends=ends) for a, b in pairwise([q0, *route]))

    def _segment_clear(self, q0: Array, q1: Array, clearance_m: float = ROUTE_CLEARANCE_M) -> bool:
        """Whether EE2's arm (links, sensor, rod, tool) stays ``clearance_m`` (m) clear of
        the object (fixed, held by EE1) and the robot's other bodies along the joint-space
        line ``q0`` → ``q1`` (both (14,)), at points ``MujocoConfig.route_max_step_rad``
        apart (:meth:`JointPlanner.line_clear`; session 9 checked the object only, every
        0.1 rad: stanchion g1 of seed 0 ran its tool into the object on 12 approaches
        whose routes had passed that check)."""
        return self.planner.line_clear(q0, q1, clearance_m)

    def _sync_object(self) -> None:
        """Put the object of the IK model and of the planner where it is now."""
        pose = self.engine.object_pose()
        self.ik.set_object_pose(pose)
        self.planner.set_object_pose(pose)

    def _planned(self, q0: Array, q1: Array) -> list[Array] | None:
        """The joint planner's clear path from ``q0`` to ``q1`` (each (14,); its
        waypoints after ``q0``, EE1's joints those of ``q0``), or None when it finds none
        within ``MujocoConfig.route_plan_time_s``."""
        try:
            return self.planner.plan(q0, self._keep_ee1(q1, q0))
        except ReachLimitError:
            return None

    def retract(self, d_w: Array | None, backoff_m: float) -> None:
        """Let go of a held push (:meth:`unload`), back EE2 off by ``backoff_m`` (m) out
        of the contact, then return it to its home pose.

        The back-off goes along the contact force EE2 measured before letting go (the
        way out of the surface) when it points back against ``d_w`` (3,), the last
        approach; else along ``-d_w``. Back along the push alone, a push that ended 60°
        off its line dragged the tool along the face it pressed on, and the sensor body
        behind it ran into the chair's frame (chair grasp 4, seed 0: a ``collision`` at
        the retract). Without a held push or a contact, with the arm clear of the object
        (``ROUTE_CLEARANCE_M``; a line given up at the edge of the reach went back to its
        start, which its approach reached clear), there is nothing to back off from: the
        routes home start where EE2 is, their backed-off family checked like the rest.
        Backing off unchecked from there, hand_truck g3 of seed 0 (session 13) ran its
        tool into the frame 0.12 m under its approach start; no route from there was
        clear, and the unchecked way back ran link 6 into the frame (a collision ending
        the trial). An arm nearer the object than the clearance still backs off first
        (truss g0 of seed 1, after a guarded line that ran its rod into the truss and
        went back: without the back-off no route home was clear, and the unchecked way
        back ran the rod into it)."""
        held = self._push_hold is not None
        away_w = self.unload()
        self._push_hold = None
        eng = self.engine
        if d_w is not None and (held or self._a2_touching() or not self._arm_clear()):
            back_w = -d_w if away_w is None or float(away_w @ d_w) >= 0.0 else away_w
            centre = eng.site_pose("a2_", "tool_center").translation_m
            tick = eng.steps_for(TICK_S)
            n = int(np.ceil(backoff_m / (self.cfg.move_speed_mps * TICK_S)))
            for i in range(1, n + 1):
                p = centre + (i / n) * backoff_m * back_w
                self._track(self._tool_target(p + TOOL_RADIUS_M * d_w, d_w))
                eng.step(tick)
            if float(np.max(np.abs(eng.q - eng.q_ref))) > _RETRACT_LAG_RAD:
                # the arm lags its reference at the back-off's end, and the route's checks
                # hold for the reference: settle onto it first (hand_truck g3 of seed 0,
                # session 10: 27 mrad behind, link 7 met the nose plate 22 ms into the
                # route, 12 mm off it on the reference; a collision ending the trial)
                self._settle()
        self._sync_object()
        q_now = eng.q_ref.copy()
        home = self._with_home_ee2(q_now)
        route = self._retract_route(q_now, home)
        if route is None:
            # no clear way home: a clear pose is what the protocol asks for, and EE2 is
            # in one (the next approach plans its own route from here); settled, like
            # every motion's end (unsettled, the arm's spring-back after the push let go
            # read as a slip in the next reading: hand_truck g3, seed 1, session 6)
            self._settle()
            return
        self._travel(route, "the EE2 retract", allow_ee2=True)

    def _retract_route(self, q0: Array, home: Array) -> list[Array] | None:
        """Waypoints (each (14,)) from ``q0`` to EE2's home that keep the arm clear of the
        object: straight, else by points backed off farther along the last line, or away
        from the object's COM, down or toward EE2's side, else back the way the last
        approach came (its line's start, its via points). When none is found clear: None
        if EE2's arm is clear of the object where it is (:data:`ROUTE_CLEARANCE_M`; it
        stays there: hand_truck g3 of the seed-0 sweep, round 6, ran its rod into the
        frame on the way back and ended the trial as a collision), else the way back (it
        was clear on the way in; the collision watch still acts)."""
        routes: list[list[Array]] = [[home], *([q, home] for q in self._backed_off(q0))]
        centre = self.engine.site_pose("a2_", "tool_center").translation_m
        com = self.engine.object_pose().apply(self.obj.com_m[None])[0]
        for away in (centre - com, [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]):
            d = np.asarray(away, dtype=float) / max(float(np.linalg.norm(away)), 1e-9)
            for back_m in _APPROACH_BACKOFFS_M:
                q = self._tool_ik(q0, centre + (back_m + TOOL_RADIUS_M) * d, -d)
                if q is not None:
                    routes.append([q, home])
        way_back = [home]
        if self._line_start_q is not None:
            back = [self._keep_ee1(self._line_start_q, q0)]
            back += [self._keep_ee1(q, q0) for q in self._way_back]
            way_back = [*back, home]
            routes.append(way_back)
        for route in routes:
            if self._route_clear(q0, route):
                return route
        planned = self._planned(q0, home)  # session 10: a planned way home
        if planned is not None:
            return planned
        if not self._a2_touching() and self.planner.valid(q0):
            return None
        return way_back
