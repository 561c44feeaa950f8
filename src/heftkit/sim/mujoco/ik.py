"""Inverse kinematics of the two arms with mink, on a kinematic copy of the scene.

The IK model is the robot with the object as a fixed (mocap) body at its current pose and
no hand joints, so mink's configuration holds the 14 arm joints only and its collision
limit keeps the chosen arm's geoms off the object while it solves. Joint limits are a
:class:`mink.ConfigurationLimit`; a posture task keeps the other joints where they are.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mink
import mujoco
import numpy as np
from numpy.typing import NDArray

from heftkit.errors import ConfigError, ReachLimitError
from heftkit.sim.mujoco.engine import ARM_DOF
from heftkit.spatial import Transform

__all__ = ["ArmIK", "IKResult"]

Array = NDArray[np.float64]

#: IK step (mink's integration time), s, and the iteration cap of one solve.
_IK_DT_S = 0.05
_IK_MAX_ITERS = 80
#: Converged when the target is this close: position m, orientation rad.
IK_POSITION_TOL_M = 2e-3
IK_ORIENTATION_TOL_RAD = 1e-2
#: Weight of the posture task that keeps the null space (and the other arm) still.
_POSTURE_COST = 1e-2
_SOLVER = "daqp"
#: Collision limit: keep this far from the object, m, watching from this distance, m.
_MIN_CLEARANCE_M = 0.01
_DETECT_DISTANCE_M = 0.06
#: IK restarts from perturbed seeds (:meth:`ArmIK.solve_seeded`), and their spread, rad.
_IK_RESTARTS = 6
_IK_SEED_SPREAD_RAD = 0.4


@dataclass(frozen=True)
class IKResult:
    """One IK solve."""

    q: Array
    """Arm joint angles (14,) of both arms (arm 1 then arm 2), rad."""
    position_error_m: float
    """Remaining position error, m."""
    orientation_error_rad: float
    """Remaining orientation error, rad."""

    @property
    def converged(self) -> bool:
        """True when both errors are within tolerance."""
        return (
            self.position_error_m <= IK_POSITION_TOL_M
            and self.orientation_error_rad <= IK_ORIENTATION_TOL_RAD
        )


class _Configuration(mink.Configuration):
    """mink's configuration without its per-iteration limit check: with
    ``safety_break=False`` (how :func:`mink.solve_ik` is called here) that check only logs
    at debug level, and the :class:`mink.ConfigurationLimit` in every solve keeps the
    joints in range; it took 34 µs of each iteration's ~500 µs."""

    def check_limits(self, tol: float = 1e-6, safety_break: bool = True) -> None:
        if safety_break:
            super().check_limits(tol, safety_break)


class ArmIK:
    """Differential IK of either arm's frames (sites) on the kinematic IK model."""

    def __init__(
        self, model: mujoco.MjModel, object_geoms: list[str], arm_geoms: dict[str, list[str]]
    ) -> None:
        self.model = model
        self.configuration: mink.Configuration = _Configuration(model)
        self._object_ids = [model.geom(g).id for g in object_geoms]
        self._limits: dict[str, list[mink.Limit]] = {}
        base: list[mink.Limit] = [mink.ConfigurationLimit(model)]
        for prefix, geoms in arm_geoms.items():
            pairs: list[tuple[list[str], list[str]]] = [(geoms, object_geoms)]
            self._limits[prefix] = [
                *base,
                mink.CollisionAvoidanceLimit(
                    model,
                    pairs,  # type: ignore[arg-type]
                    minimum_distance_from_collisions=_MIN_CLEARANCE_M,
                    collision_detection_distance=_DETECT_DISTANCE_M,
                ),
            ]
        self._base = base
        self._posture = mink.PostureTask(model, cost=_POSTURE_COST)
        self._reach: dict[str, tuple[Array, float]] = {}

    def reach_bound(self, site: str) -> tuple[Array, float]:
        """The anchor (3,) of the first joint that moves ``site`` (world, m) and an upper
        bound on the distance from it to ``site`` over every joint angle, m.

        The chain's joints are hinges: each turns everything after it about an axis
        through its anchor, so the distance from one joint's anchor to the next (and from
        the last to the site) is the same at every configuration, and their sum bounds
        the reach (the triangle inequality). The first anchor is fixed: the torso is
        welded to the world.
        """
        if site not in self._reach:
            model = self.model
            data = mujoco.MjData(model)
            mujoco.mj_kinematics(model, data)
            sid = model.site(site).id
            joints: list[int] = []
            body = int(model.site_bodyid[sid])
            while body > 0:
                adr, num = int(model.body_jntadr[body]), int(model.body_jntnum[body])
                joints = list(range(adr, adr + num)) + joints
                body = int(model.body_parentid[body])
            if not joints or any(model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE for j in joints):
                kinds = [int(model.jnt_type[j]) for j in joints]
                raise ConfigError(
                    f"site {site!r} must be moved by hinge joints alone, got joint types {kinds}"
                )
            pts = np.array([*(data.xanchor[j] for j in joints), data.site_xpos[sid]])
            reach = float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
            self._reach[site] = (pts[0].copy(), reach)
        return self._reach[site]

    def out_of_reach(self, site: str, target: Transform) -> bool:
        """Whether no joint angles can bring ``site`` within :data:`IK_POSITION_TOL_M` of
        ``target``'s position (:meth:`reach_bound`): then no solve can converge, as the
        position error of the frame task (a body twist) is never below the distance."""
        anchor, reach = self.reach_bound(site)
        distance = float(np.linalg.norm(np.asarray(target.translation_m) - anchor))
        return distance > reach + IK_POSITION_TOL_M

    def set_object_pose(self, T_world_object: Transform) -> None:
        """Move the object (mocap) to its current pose."""
        data = self.configuration.data
        data.mocap_pos[0] = T_world_object.translation_m
        data.mocap_quat[0] = T_world_object.quat_wxyz()

    def collisions(self, q: Array, geoms: list[str], clearance_m: float = 0.0) -> list[str]:
        """Names of the ``geoms`` closer than ``clearance_m`` to the object at joint angles
        ``q`` (14,).

        Pairwise geom distances (``mj_geomDistance``), not the contact pass: MuJoCo never
        collides two static bodies, and here both the torso (welded to the world) and the
        mocap object are static, so the contact pass would miss the torso altogether.
        """
        self.configuration.update(q)
        data = self.configuration.data
        mujoco.mj_fwdPosition(self.model, data)
        hits = []
        for name in geoms:
            g = self.model.geom(name).id
            for og in self._object_ids:
                if mujoco.mj_geomDistance(self.model, data, g, og, clearance_m, None) < clearance_m:
                    hits.append(name)
                    break
        return hits

    def body_position(self, q: Array, body: str) -> Array:
        """World position (3,) of ``body``'s frame at joint angles ``q`` (14,), m."""
        self.configuration.update(q)
        out: Array = np.array(self.configuration.data.xpos[self.model.body(body).id])
        return out

    def frame_pose(self, q: Array, site: str) -> Transform:
        """Pose of ``site`` in the world at joint angles ``q`` (14,)."""
        self.configuration.update(q)
        data = self.configuration.data
        sid = self.model.site(site).id
        return Transform.from_matrix(_pose_matrix(data.site_xpos[sid], data.site_xmat[sid]))

    def solve(
        self,
        q_start: Array,
        site: str,
        target: Transform,
        *,
        avoid: str | None = None,
        orientation: bool = True,
        max_iters: int = _IK_MAX_ITERS,
    ) -> IKResult:
        """Joint angles that put ``site`` at ``target`` (world), from ``q_start`` (14,).

        ``avoid`` names the arm prefix whose geoms must keep clear of the object.
        """
        cfg = self.configuration
        cfg.update(q_start)
        task = mink.FrameTask(
            site,
            "site",
            position_cost=1.0,
            orientation_cost=1.0 if orientation else 0.0,
            lm_damping=1e-3,
        )
        task.set_target(
            mink.SE3.from_rotation_and_translation(
                mink.SO3(np.asarray(target.quat_wxyz())), np.asarray(target.translation_m)
            )
        )
        self._posture.set_target(np.asarray(q_start, dtype=float))
        limits = self._limits[avoid] if avoid else self._base
        pos_err = rot_err = float("inf")
        for _ in range(max_iters):
            err = task.compute_error(cfg)
            pos_err = float(np.linalg.norm(err[:3]))
            rot_err = float(np.linalg.norm(err[3:])) if orientation else 0.0
            if pos_err <= IK_POSITION_TOL_M and rot_err <= IK_ORIENTATION_TOL_RAD:
                break
            try:
                vel = mink.solve_ik(
                    cfg, [task, self._posture], _IK_DT_S, _SOLVER, damping=1e-3, limits=limits
                )
            except mink.NoSolutionFound as exc:
                raise ReachLimitError(f"IK for {site}: no solution ({exc})") from exc
            cfg.integrate_inplace(vel, _IK_DT_S)
        return IKResult(np.array(cfg.q, dtype=float), pos_err, rot_err)

    def solve_seeded(
        self,
        q: Array,
        site: str,
        target: Transform,
        joint_limit_rad: float,
        *,
        avoid: str | None = None,
        orientation: bool = True,
        iters: int | None = None,
        accept: Callable[[Array], bool] | None = None,
    ) -> Array | None:
        """Converged joint angles (14,) putting ``site`` at ``target`` (world), or None.

        Solves from ``q`` (14,), then from :data:`_IK_RESTARTS` seeds perturbed by up to
        :data:`_IK_SEED_SPREAD_RAD` (a fixed RNG: the same call gives the same answer),
        each clipped to ±``joint_limit_rad``; the other arm's joints stay those of ``q``.
        With ``iters`` only the first seed is tried, for that many iterations. With
        ``accept``, a converged solution it rejects is passed over for the next seed
        (the collision limit keeps the arm off the object while it moves, but a solution
        may still end with a link a few millimetres off it). A target beyond the arm's
        reach (:meth:`out_of_reach`) gives None at once, as every seed would.
        """
        if self.out_of_reach(site, target):
            return None
        rng = np.random.default_rng(0)
        seeds = [q] + [
            q + rng.uniform(-_IK_SEED_SPREAD_RAD, _IK_SEED_SPREAD_RAD, q.shape)
            for _ in range(_IK_RESTARTS)
        ]
        prefix = site[:3]
        other = slice(ARM_DOF, 2 * ARM_DOF) if prefix == "a1_" else slice(0, ARM_DOF)
        for s in seeds:
            s = s.copy()
            s[other] = q[other]
            s = np.clip(s, -joint_limit_rad, joint_limit_rad)
            kw = {"max_iters": iters} if iters else {}
            try:
                res = self.solve(s, site, target, avoid=avoid, orientation=orientation, **kw)
            except ReachLimitError:  # the QP had no solution from this seed
                if iters:
                    return None
                continue
            if res.converged:
                out = res.q
                out[other] = q[other]
                if accept is None or accept(out):
                    return out
            if iters:
                return None
        return None


def _pose_matrix(pos: Array, xmat: Array) -> Array:
    out = np.eye(4)
    out[:3, :3] = np.asarray(xmat).reshape(3, 3)
    out[:3, 3] = pos
    return out
