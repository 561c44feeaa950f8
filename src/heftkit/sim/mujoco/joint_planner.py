"""A joint-space motion planner for one arm (EE2's 7 joints): OMPL's RRTConnect, then OMPL's
path simplification, with every state checked by MuJoCo's own collision detection.

The state space is the arm's joints within ±``joint_limit_rad``; the other arm's joints
stay where they are. A state is valid when none of the arm's geoms (its links, F/T sensor,
tool rod and tool) comes within ``clearance_m`` of an obstacle geom (the held object and
the robot's other bodies: torso, the other arm), by ``mj_collision`` on a private copy of
the kinematic (IK) model whose contact filter only pairs the arm's geoms with the
obstacles and whose margin on the arm's geoms is the clearance. A joint-space line is
valid when its states are, checked no farther apart than ``max_step_rad`` in any joint
(OMPL's motion validator, at a resolution set from it, and :meth:`JointPlanner.line_clear`).

Seeded: OMPL's random numbers are re-seeded before each query from the planner's seed and
the query's index, so a trial that asks the same queries gets the same routes.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass
from itertools import pairwise

import mujoco
import numpy as np
from numpy.typing import NDArray
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from heftkit.errors import InvalidValueError, ReachLimitError
from heftkit.spatial import Transform

__all__ = ["JointPlanner", "PlanStats"]

Array = NDArray[np.float64]

#: Contact-filter bits of the planner's model copy: the moving arm's geoms collide only
#: with the obstacles' (MuJoCo pairs two geoms when contype of one meets conaffinity of
#: the other).
_MOVING_BITS = (1, 0)
_OBSTACLE_BITS = (0, 1)
#: States this near either end of a query or line (rad, largest joint) need only be free
#: of contact, not the whole clearance: a touch or push starts with the tool millimetres
#: off the surface (and the arm may end a motion as near), and its last few centimetres in
#: (or first out) come as near (session 9's routes did not check their ends at all).
END_SLACK_RAD = 0.05
#: OMPL seeds must be positive and fit its 32-bit seed generator.
_SEED_MODULUS = 2**31 - 1
#: Spread of consecutive queries' OMPL seeds (a prime, so trial seeds do not overlap).
_SEED_STRIDE = 7919

ou.setLogLevel(ou.LOG_NONE)  # OMPL's console output would interleave with the CLI's


@dataclass(frozen=True)
class PlanStats:
    """One planner query, for measurement."""

    solved: bool
    """Whether a valid path was returned."""
    time_s: float
    """Wall time of the query (search, simplification and validation), s."""
    waypoints: int
    """Waypoints of the returned path after the start (0 when not solved)."""
    checks: int = 0
    """State validity checks of the search (OMPL's calls of the validity checker)."""


class JointPlanner:
    """RRTConnect + path simplification over one arm's joints, validity by MuJoCo.

    Parameters
    ----------
    model
        The kinematic model (the object a mocap body, qpos the 14 arm joints); copied, the
        copy's contact filter and margins changed.
    dofs
        The planned arm's joints in the 14-joint configuration (7 of them).
    moving_geoms
        The planned arm's geoms that must stay clear.
    object_geoms
        The object's geoms, which they must stay clear of.
    robot_geoms
        The robot's other bodies' geoms (torso, the other arm), which they must stay clear
        of too, but for the pairs already within ``clearance_m`` at ``q_rest``.
    q_rest
        A configuration (14,) at which a moving geom within ``clearance_m`` of a robot geom
        is its neighbour by construction (a shoulder link and the torso): that pair is not
        checked, rad.
    clearance_m
        Least distance of a moving geom from an obstacle, m (> 0).
    max_step_rad
        Largest joint step between checked states of a joint-space line, rad (> 0).
    joint_limit_rad
        Symmetric joint range ± of the planned joints, rad (> 0).
    max_checks
        Most state validity checks of one query's search (> 0): the search's budget. A
        count, not a time, so a query gets the same answer on a loaded machine as on an
        idle one (a wall-clock budget made the same trial refuse routes under load that it
        found alone).
    time_s
        Wall-clock backstop of one query's search, s (> 0), far above what ``max_checks``
        takes; a query it stops is not reproducible.
    seed
        Seed of the queries' random numbers (the trial's).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        *,
        dofs: slice,
        moving_geoms: list[str],
        object_geoms: list[str],
        robot_geoms: list[str],
        q_rest: Array,
        clearance_m: float,
        max_step_rad: float,
        joint_limit_rad: float,
        max_checks: int,
        time_s: float,
        seed: int,
    ) -> None:
        for name, value in (
            ("clearance_m", clearance_m),
            ("max_step_rad", max_step_rad),
            ("joint_limit_rad", joint_limit_rad),
            ("max_checks", max_checks),
            ("time_s", time_s),
        ):
            if not value > 0:
                raise InvalidValueError(f"JointPlanner.{name} must be > 0, got {value!r}")
        self.model = copy.deepcopy(model)
        self.data = mujoco.MjData(self.model)
        m = self.model
        m.geom_contype[:] = 0
        m.geom_conaffinity[:] = 0
        self._moving = {m.geom(g).id for g in moving_geoms}
        self._obstacles = {m.geom(g).id for g in [*object_geoms, *robot_geoms]}
        for g in self._moving:
            m.geom_contype[g], m.geom_conaffinity[g] = _MOVING_BITS
            m.geom_margin[g] = clearance_m
            m.geom_gap[g] = 0.0
        for g in self._obstacles:
            m.geom_contype[g], m.geom_conaffinity[g] = _OBSTACLE_BITS
        self.dofs = dofs
        self.clearance_m = clearance_m
        self.max_step_rad = max_step_rad
        self.joint_limit_rad = joint_limit_rad
        self.max_checks = int(max_checks)
        self.time_s = time_s
        self.seed = seed
        self.stats: list[PlanStats] = []
        """Every query so far, in order."""
        self._ignored: set[tuple[int, int]] = set()
        robot = {m.geom(g).id for g in robot_geoms}
        self._ignored = {p for p in self._close_pairs(q_rest, clearance_m) if p[1] in robot}
        self._queries = 0
        self._checks = 0

    # --- validity -------------------------------------------------------------------
    def set_object_pose(self, T_world_object: Transform) -> None:
        """Move the object (the model's mocap body) to its current pose."""
        self.data.mocap_pos[0] = T_world_object.translation_m
        self.data.mocap_quat[0] = T_world_object.quat_wxyz()

    def _close_pairs(self, q: Array, clearance_m: float) -> list[tuple[int, int]]:
        """(moving, obstacle) geom id pairs nearer than ``clearance_m`` at ``q`` (14,),
        pairs of :attr:`_ignored` left out."""
        d = self.data
        d.qpos[:] = q
        mujoco.mj_kinematics(self.model, d)
        mujoco.mj_collision(self.model, d)
        if d.ncon == 0:
            return []
        contacts = d.contact
        out = []
        for k in np.flatnonzero(contacts.dist[: d.ncon] < clearance_m):
            a, b = int(contacts.geom1[k]), int(contacts.geom2[k])
            pair = (a, b) if a in self._moving else (b, a)
            if pair not in self._ignored:
                out.append(pair)
        return out

    def _cl(self, clearance_m: float | None) -> float:
        """A clearance asked for (m), at most the planner's (its default)."""
        return self.clearance_m if clearance_m is None else min(clearance_m, self.clearance_m)

    def collisions(self, q: Array, clearance_m: float | None = None) -> list[str]:
        """Names of the moving geoms nearer than ``clearance_m`` (default the planner's)
        to an obstacle at ``q`` (14,)."""
        names = {self.model.geom(a).name for a, _ in self._close_pairs(q, self._cl(clearance_m))}
        return sorted(names)

    def valid(self, q: Array, clearance_m: float | None = None) -> bool:
        """Whether the arm is clear (``clearance_m``, default the planner's) at ``q`` (14,)."""
        return not self._close_pairs(q, self._cl(clearance_m))

    def valid_between(
        self, q: Array, ends: tuple[Array, Array], clearance_m: float | None = None
    ) -> bool:
        """Whether ``q`` (14,) is clear (:meth:`valid`), or, within :data:`END_SLACK_RAD`
        of one of ``ends`` (each (14,)), free of contact."""
        near = min(float(np.max(np.abs(q - e))) for e in ends) <= END_SLACK_RAD
        return self.valid(q, 0.0 if near else clearance_m)

    def line_clear(
        self,
        q0: Array,
        q1: Array,
        clearance_m: float | None = None,
        *,
        ends: tuple[Array, Array] | None = None,
    ) -> bool:
        """Whether the joint-space line ``q0`` → ``q1`` (each (14,)) is clear at its inner
        points and ``q1`` (:meth:`valid_between` the ``ends`` of the whole route, each
        (14,); default the line's own), checked at most :attr:`max_step_rad` apart in every
        joint."""
        n = max(int(np.ceil(float(np.max(np.abs(q1 - q0))) / self.max_step_rad)), 1)
        between = (q0, q1) if ends is None else ends
        return all(
            self.valid_between(q0 + (k / n) * (q1 - q0), between, clearance_m)
            for k in range(1, n + 1)
        )

    # --- planning -------------------------------------------------------------------
    def plan(self, q0: Array, q1: Array) -> list[Array]:
        """A clear joint-space path from ``q0`` to ``q1`` (each (14,), the other arm's
        joints those of ``q0``): its waypoints after ``q0`` (each (14,)), the last exactly
        ``q1``'s planned joints, every line between them clear (:meth:`line_clear`).

        Raises
        ------
        ReachLimitError
            ``q0`` or ``q1`` touches an obstacle, or no path found within
            :attr:`max_checks` validity checks (or the :attr:`time_s` backstop).
        """
        t0 = time.perf_counter()
        self._queries += 1
        self._checks = 0
        try:
            path = self._plan(np.asarray(q0, dtype=float), np.asarray(q1, dtype=float))
        except ReachLimitError:
            self.stats.append(PlanStats(False, time.perf_counter() - t0, 0, self._checks))
            raise
        self.stats.append(PlanStats(True, time.perf_counter() - t0, len(path), self._checks))
        return path

    def _plan(self, q0: Array, q1: Array) -> list[Array]:
        dofs = self.dofs
        n = len(range(*dofs.indices(q0.shape[0])))
        goal_q = q0.copy()
        goal_q[dofs] = q1[dofs]
        for what, q in (("start", q0), ("goal", goal_q)):
            if not self.valid(q, 0.0):
                raise ReachLimitError(
                    f"joint planner: the {what} {np.round(q[dofs], 3).tolist()} (rad) "
                    f"touches ({', '.join(self.collisions(q, 0.0))})"
                )
        space = ob.RealVectorStateSpace(n)
        bounds = ob.RealVectorBounds(n)
        bounds.setLow(-self.joint_limit_rad)
        bounds.setHigh(self.joint_limit_rad)
        space.setBounds(bounds)
        ss = og.SimpleSetup(space)
        base = q0.copy()
        ends = (q0, goal_q)

        def state_valid(s: ob.State) -> bool:
            self._checks += 1
            q = base.copy()
            q[dofs] = [s[i] for i in range(n)]
            return self.valid_between(q, ends)

        ss.setStateValidityChecker(state_valid)
        si = ss.getSpaceInformation()
        # OMPL checks a line's states this far apart in Euclidean joint distance, which
        # bounds every joint's step
        si.setStateValidityCheckingResolution(self.max_step_rad / space.getMaximumExtent())
        start, goal = space.allocState(), space.allocState()
        for i in range(n):
            start[i] = float(q0[dofs][i])
            goal[i] = float(goal_q[dofs][i])
        ss.setStartAndGoalStates(start, goal)
        ss.setPlanner(og.RRTConnect(si))
        seed = (self.seed * _SEED_STRIDE + self._queries) % _SEED_MODULUS + 1
        ou.RNG.setSeed(seed)  # resets OMPL's seed generator: the same query, the same path
        budget = ob.PlannerTerminationCondition(lambda: self._checks >= self.max_checks)
        status = ss.solve(
            ob.plannerOrTerminationCondition(
                budget, ob.timedPlannerTerminationCondition(self.time_s)
            )
        )
        if not ss.haveExactSolutionPath():
            raise ReachLimitError(
                "joint planner: no clear joint-space path found within "
                f"{self.max_checks} validity checks ({status.asString()})"
            )
        path = ss.getSolutionPath()
        simplifier = og.PathSimplifier(si)
        simplifier.reduceVertices(path)
        simplifier.collapseCloseVertices(path)
        simplifier.reduceVertices(path)
        out = []
        for k in range(1, path.getStateCount()):
            q = base.copy()
            s = path.getState(k)
            q[dofs] = [s[i] for i in range(n)]
            out.append(q)
        out[-1] = goal_q
        if not all(self.line_clear(a, b, ends=ends) for a, b in pairwise([q0, *out])):
            raise ReachLimitError("joint planner: the simplified path is not clear")
        return out
