"""Motions of the MuJoCo robot: the scene's set-up (the grip, its seat check and the lift),
the watched joint-space moves and their settling, EE1's moves carrying the object, and the
watches that turn contacts and slip into errors. The placement search is in
:mod:`heftkit.sim.mujoco.placement`, EE2's guarded lines and pushes in
:mod:`heftkit.sim.mujoco.cartesian`, its routes (approach, back-off, retract) in
:mod:`heftkit.sim.mujoco.routes`.
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit.errors import CollisionError, ReachLimitError
from heftkit.sim.mujoco.cartesian import A2_LINKS, Ee2Cartesian, LineTrace, frame
from heftkit.sim.mujoco.config import MujocoConfig
from heftkit.sim.mujoco.engine import ARM_DOF, Engine
from heftkit.sim.mujoco.grip import HandGrasp, hand_grasps
from heftkit.sim.mujoco.ik import ArmIK
from heftkit.sim.mujoco.joint_planner import JointPlanner
from heftkit.sim.mujoco.placement import choose_placement
from heftkit.sim.mujoco.roadmap import Roadmap
from heftkit.sim.mujoco.routes import ROADMAP_SAME_RAD, ROUTE_CLEARANCE_M, Ee2Routes
from heftkit.sim.mujoco.scene import SceneSpec, build_mjcf
from heftkit.sim.objects import SimObject
from heftkit.spatial import Transform

__all__ = ["Motion"]

Array = NDArray[np.float64]

#: EE2's home: tool centre in the world (m) and its approach axis.
_HOME_TOOL_M = (0.35, 0.55, 0.55)
_HOME_AXIS = (1.0, 0.0, 0.0)
#: Grip ramp and hold times at the start, s.
_GRIP_RAMP_S = 0.3
_REST_S = 0.3
#: Clearance the carried object must keep from the torso and the arms' links along an EE1
#: motion of the behaviour (checked before it starts, at these shares of the way), m.
_CARRY_CLEARANCE_M = 0.005
_CARRY_CHECK_SHARES = (0.25, 0.5, 0.75, 1.0)
#: Adaptive settling after a joint-space move: chunk (s), EE1 turn per chunk below which
#: it is still (rad), and the longest extra settling (s).
_SETTLE_CHUNK_S = 0.1
_SETTLE_TURN_RAD = 2e-4
#: ... and, while a push is held, EE2's force changing by less than this per chunk, N.
_SETTLE_FORCE_N = 0.5
_SETTLE_MAX_S = 3.0
#: Shortest joint-space move, s.
_MIN_MOVE_S = 0.5


class _BadSeat(Exception):
    """The closed jaws failed the seat check (the hand re-seats on the next grip)."""


def _min_jerk_path(q0: Array, q1: Array, n: int = 50) -> Array:
    tau = np.linspace(0.0, 1.0, n)
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    path: Array = q0 + np.outer(s, q1 - q0)
    return path


def _link_geoms(prefix: str) -> list[str]:
    """Collision geoms of an arm's links and F/T sensor (not its hand)."""
    return [f"{prefix}link{k}_g" for k in (2, 4, 6, 7)] + [f"{prefix}ft_g"]


class Motion(Ee2Cartesian, Ee2Routes):
    """The scene for one object and grasp, and the robot's motion primitives."""

    def __init__(self, obj: SimObject, grasp: int, cfg: MujocoConfig, *, seed: int = 0) -> None:
        self.obj = obj
        self.cfg = cfg
        self.seed = seed
        """Seed of EE2's joint planner (the trial's: its routes are reproducible)."""
        self.grips = hand_grasps(obj, grasp, grooves=cfg.grooved_pads, count=1 + cfg.reseat_grips)
        self.grasp: HandGrasp = self.grips[0]
        self.seat_rank = 0
        """Rank of the grip the hand holds in ``grips`` (0: the best; more: re-seated)."""
        self.seat_contacts: dict[str, int] = {}
        """Seated pad contacts per jaw (finger body) when the jaws closed."""
        self.grip_n = cfg.grip_force_n
        self.watch_slip: Callable[[], None] = lambda: None
        self._last_line_w: Array | None = None
        self.moving = False
        """True while a joint-space move runs (the grip yields elastically then)."""
        self._push_hold: tuple[Array, float, Array] | None = None
        self._way_back: list[Array] = []
        self._line_start_q: Array | None = None
        self._lines: list[LineTrace] = []
        """Where EE2's guarded lines went since EE1 last moved (``Ee2Routes``)."""
        self._roadmap = Roadmap(ROADMAP_SAME_RAD)
        """EE2's travelled joint paths since EE1 last moved (``Ee2Routes``)."""
        self._seat(grasp)

    def _seat(self, grasp: int) -> None:
        """Grip and lift with the first of ``grips`` whose closed jaws pass the seat check
        (:meth:`seated`), placing the object anew for each; a grip that cannot be placed or
        gripped without touching the robot is passed over too. When none passes, the best
        grip (rank 0) is built again and kept, as without the check."""
        if len(self.grips) > 1:
            for rank, grip in enumerate(self.grips):
                self.grasp, self.seat_rank = grip, rank
                try:
                    self._build(grasp, check_seat=True)
                except (_BadSeat, ReachLimitError, CollisionError):
                    continue
                return
        self.grasp, self.seat_rank = self.grips[0], 0
        self._build(grasp, check_seat=False)

    def seated(self) -> bool:
        """Whether every jaw has ``MujocoConfig.seat_min_contacts`` seated contacts now
        (normal within ``seat_max_angle_rad`` of the jaw axis, EE1 x); also records them
        in ``seat_contacts``."""
        eng = self.engine
        jaw_w = eng.site_pose("a1_").rotation.apply([1.0, 0.0, 0.0])
        self.seat_contacts = eng.pad_seat(jaw_w, self.cfg.seat_max_angle_rad)
        return min(self.seat_contacts.values(), default=0) >= self.cfg.seat_min_contacts

    # --- set-up ---------------------------------------------------------------------
    def _build(self, grasp: int, *, check_seat: bool) -> None:
        """Place the object for ``self.grasp``, close the jaws on it and lift it; with
        ``check_seat``, raise :class:`_BadSeat` before the lift when the jaws fail
        :meth:`seated`."""
        cfg = self.cfg
        obj_geoms = [f"obj_{i}" for i in range(len(self.obj.parts))]
        a2_geoms = [*_link_geoms("a2_"), "a2_rod", "a2_tool"]
        self._a2_geoms = a2_geoms
        self._a1_links = _link_geoms("a1_")
        far = Transform(Rotation.identity(), np.array([5.0, 0.0, 0.0]))
        ik_model = mujoco.MjModel.from_xml_string(
            build_mjcf(SceneSpec(self.obj, far, 0.0, True), cfg)
        )
        self.ik = ArmIK(
            ik_model,
            obj_geoms,
            {"a2_": a2_geoms, "a1_": self._a1_links, A2_LINKS: _link_geoms("a2_")},
        )
        q = np.zeros(2 * ARM_DOF) + 0.1
        home = self._solve(
            q,
            "a2_tool_center",
            Transform(frame(np.array(_HOME_AXIS), np.array([0, 0, 1.0])), np.array(_HOME_TOOL_M)),
            orientation=True,
        )
        if home is None:
            raise ReachLimitError("EE2 home pose out of reach")
        self._clear_geoms = ["torso_g0", "torso_g1", *self._a1_links, *a2_geoms]
        robot_geoms = [
            name
            for g in range(ik_model.ngeom)
            if (name := ik_model.geom(g).name).startswith(("torso", "a1_"))
        ]
        self.planner = JointPlanner(
            ik_model,
            dofs=slice(ARM_DOF, 2 * ARM_DOF),
            moving_geoms=a2_geoms,
            object_geoms=obj_geoms,
            robot_geoms=robot_geoms,
            q_rest=home,
            clearance_m=ROUTE_CLEARANCE_M,
            max_step_rad=cfg.route_max_step_rad,
            joint_limit_rad=cfg.joint_limit_rad,
            max_checks=cfg.route_plan_checks,
            time_s=cfg.route_plan_time_s,
            seed=self.seed,
        )
        chosen = choose_placement(self.obj, self.grasp, self.ik, home, self._clear_geoms, cfg)
        if chosen is None:
            raise ReachLimitError(
                f"{self.obj.name} grasp {grasp} ({self.grasp.label}): no placement lets EE1 "
                "grip, lift and turn the object within reach, joint limits and clear of the "
                "robot"
            )
        T_world_object, q_start = chosen
        verts = T_world_object.apply(self.obj.mesh.vertices)
        support_z = float(verts[:, 2].min())
        model = mujoco.MjModel.from_xml_string(
            build_mjcf(
                SceneSpec(
                    self.obj,
                    T_world_object,
                    support_z,
                    groove=self.grasp.groove,
                    fine_pads=self.grasp.line_grip,
                ),
                cfg,
            )
        )
        self.engine = Engine(model, cfg)
        self.q_home = home
        eng = self.engine
        eng.data.qpos[eng.slide_qadr] = self.grasp.preshape_m
        eng.set_q(q_start)
        eng.step(eng.steps_for(_REST_S))
        self._check_collisions(allow_ee1_hand=True, allow_ee2=False, what="the grasp")
        n = eng.steps_for(_GRIP_RAMP_S)
        for i in range(n):
            eng.set_grip(self.grip_n * (i + 1) / n)
            eng.step()
        eng.step(eng.steps_for(_REST_S))
        if not self.seated() and check_seat:
            raise _BadSeat(f"seat contacts {self.seat_contacts}")
        lift = eng.site_pose("a1_")
        lifted = Transform(
            lift.rotation, lift.translation_m + np.array([0.0, 0.0, cfg.lift_height_m])
        )
        eng.smooth_paths = False  # the lift the grip ratings were measured on (rating.py)
        self.move_ee1(lifted, check_slip=False)
        eng.smooth_paths = True
        eng.support_enabled(False)
        eng.step(eng.steps_for(cfg.settle_s))
        self._T_sensor_object_ref = eng.site_pose("a1_").inverse() @ eng.object_pose()
        self._com_ref: tuple[Transform, Array] | None = None
        """The reference pose of :meth:`com_moved_m` and its COM (3,) in the sensor frame."""

    # --- IK helpers -----------------------------------------------------------------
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
        return self.ik.solve_seeded(
            q,
            site,
            target,
            self.cfg.joint_limit_rad,
            avoid=avoid,
            orientation=orientation,
            iters=iters,
            accept=accept,
        )

    def shoulder_world(self, prefix: str) -> Array:
        """World position of the arm's second joint (its shoulder), m."""
        d = self.engine.data
        return np.array(d.xpos[self.engine.model.body(f"{prefix}link2").id])

    def inside_object(self, p_world: Array) -> bool:
        """Whether the world point lies inside the object now."""
        p = self.engine.object_pose().inverse().apply(p_world[None])
        return bool(self.obj.contains(p)[0])

    def T_sensor_object(self) -> Transform:
        """The object frame in the EE1 sensor frame now (truth)."""
        eng = self.engine
        return eng.site_pose("a1_").inverse() @ eng.object_pose()

    def in_hand_change(self, T_ref: Transform) -> tuple[float, Array]:
        """How far the object's COM has moved in the EE1 frame since the object sat at
        ``T_ref`` (object in sensor), m, and the rotation vector (3,) of that motion
        (EE1 frame, rad)."""
        now = self.T_sensor_object()
        c = self.obj.com_m[None]
        moved = float(np.linalg.norm(now.apply(c) - T_ref.apply(c)))
        rotvec = (now.rotation * T_ref.rotation.inv()).as_rotvec()
        return moved, np.asarray(rotvec, dtype=float)

    def com_moved_m(self, T_ref: Transform) -> float:
        """The COM displacement of :meth:`in_hand_change` alone, m, on the engine's arrays
        (no rotation objects: the slip truth asks it at every control tick, where
        building the two poses as transforms took 29 % of a trial's time)."""
        eng = self.engine
        if self._com_ref is None or self._com_ref[0] is not T_ref:
            self._com_ref = (T_ref, T_ref.apply(self.obj.com_m[None])[0])
        a = eng.object_qadr
        R_world_object = np.empty(9)
        mujoco.mju_quat2Mat(R_world_object, eng.data.qpos[a + 3 : a + 7])
        com_world = R_world_object.reshape(3, 3) @ self.obj.com_m + eng.data.qpos[a : a + 3]
        sid = eng.sites["a1_"]
        R_world_sensor = eng.data.site_xmat[sid].reshape(3, 3)
        com_sensor = R_world_sensor.T @ (com_world - eng.data.site_xpos[sid])
        return float(np.linalg.norm(com_sensor - self._com_ref[1]))

    def slip_moved_m(self) -> float:
        """:meth:`com_moved_m` since the reference of :meth:`slip_change`, m."""
        return self.com_moved_m(self._T_sensor_object_ref)

    def rebase_slip(self) -> None:
        """Take the object's pose in the hand now as the reference of :meth:`slip_m`."""
        self._T_sensor_object_ref = self.T_sensor_object()

    def slip_change(self) -> tuple[float, Array]:
        """:meth:`in_hand_change` since the reference (the lift, or the end of an injected
        slip): COM displacement m, rotation vector (3,) rad (EE1 frame)."""
        return self.in_hand_change(self._T_sensor_object_ref)

    def slip_m(self) -> float:
        """Displacement of the object's COM in the EE1 frame since the reference (the
        lift, or the end of an injected slip), m."""
        return self.slip_change()[0]

    # --- watches --------------------------------------------------------------------
    def _check_collisions(self, *, allow_ee1_hand: bool, allow_ee2: bool, what: str) -> None:
        eng = self.engine
        for g, og in eng.object_contacts():
            name = eng.geom_name(g)
            if name == "support":
                continue
            # The holding hand (pads, fingers, palm) touches what it holds: after a slip the
            # object may rest on the palm, which no EE2 motion caused.
            ee1_hand = g in eng.pad_geoms or name.startswith(("a1_finger", "a1_palm"))
            if ee1_hand and allow_ee1_hand:
                continue
            if allow_ee2 and name in ("a2_tool",):
                continue
            raise CollisionError(
                f"robot-object collision during {what}: {name} touches {eng.geom_name(og)} "
                f"at t = {eng.data.time:.2f} s"
            )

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
        """A joint-space move to ``q_goal`` (14,) on a min-jerk path, watched for
        collisions (and slip, with ``check_slip``); a collision sends the arm back to
        where it started, settled, and raises. Then :meth:`_settle`, unless ``settle``
        is False (a via point of an EE2 route: the path ends at rest and the next one
        starts from there; settling there cost 0.6-1 s per via point, with the held
        object untouched)."""
        eng = self.engine
        q0 = eng.q_ref.copy()
        dq = float(np.max(np.abs(q_goal - q0)))
        duration = max(dq / (speed_rad_s or self.cfg.joint_speed_rad_s), _MIN_MOVE_S)

        def watch() -> None:
            self._check_collisions(allow_ee1_hand=True, allow_ee2=allow_ee2, what=what)
            if check_slip:
                self.watch_slip()

        self.moving = True
        try:
            eng.follow(_min_jerk_path(q0, q_goal), duration, watch)
        except CollisionError:
            back = eng.q.copy()
            eng.follow(
                _min_jerk_path(back, q0),
                max(float(np.max(np.abs(back - q0))) / self.cfg.joint_speed_rad_s, _MIN_MOVE_S),
            )
            eng.step(eng.steps_for(self.cfg.settle_s))
            raise
        finally:
            self.moving = False
        if settle:
            self._settle()
        if check_slip:
            self.watch_slip()

    def _settle(self) -> None:
        """Step ``settle_s``, then on in :data:`_SETTLE_CHUNK_S` chunks while EE1's sensor
        still turns by more than :data:`_SETTLE_TURN_RAD` in one, or a held push's force still
        changes by :data:`_SETTLE_FORCE_N` (the servo's integral
        lifting a heavy payload back; a chair's wrist turned 0.3° over the 2 s after a
        turn, 0.8 N·m at the wrist, which the behaviour's slip watch read as a slip), at
        most :data:`_SETTLE_MAX_S`."""
        eng = self.engine
        self.hold(eng.steps_for(self.cfg.settle_s))
        chunk = eng.steps_for(_SETTLE_CHUNK_S)
        for _ in range(int(_SETTLE_MAX_S / _SETTLE_CHUNK_S)):
            before = eng.site_pose("a1_").rotation
            f_before = self._ee2_force_world()
            self.hold(chunk)
            turned = (eng.site_pose("a1_").rotation * before.inv()).magnitude()
            pushed = float(np.linalg.norm(self._ee2_force_world() - f_before))
            if turned < _SETTLE_TURN_RAD and (self._push_hold is None or pushed < _SETTLE_FORCE_N):
                break

    def move_ee1(self, target: Transform, *, check_slip: bool = True) -> None:
        """Move the EE1 sensor to ``target`` (world) and settle (EE2's guarded lines so
        far no longer lie where the object is)."""
        self._lines.clear()
        self._roadmap.clear()
        self.ik.set_object_pose(self.engine.object_pose())
        q = self._solve(self.engine.q_ref.copy(), "a1_sensor", target)
        if q is None:
            raise ReachLimitError(
                f"EE1 pose at {np.round(target.translation_m, 3).tolist()} (world) is out of "
                "reach or joint limits; nothing moved"
            )
        if check_slip:
            touching = self._carry_collisions(self.engine.q_ref.copy(), q)
            if touching:
                raise ReachLimitError(
                    f"EE1 pose at {np.round(target.translation_m, 3).tolist()} (world): the "
                    f"carried object would come within {_CARRY_CLEARANCE_M} m of "
                    f"{touching[0]} on the way; nothing moved"
                )
        self._move_q(
            q, "the EE1 motion", check_slip=check_slip, speed_rad_s=self.cfg.carry_speed_rad_s
        )

    def _carry_collisions(self, q0: Array, q1: Array) -> list[str]:
        """Robot geoms (torso, both arms' links) the object, riding in the hand where it is
        now, comes closer to than :data:`_CARRY_CLEARANCE_M` along the joint-space line
        from ``q0`` (14,) to ``q1`` (14,) (the joint path a move follows); [] if none."""
        T_sensor_object = self.T_sensor_object()
        geoms = ["torso_g0", "torso_g1", *self._a1_links, *_link_geoms("a2_")]
        try:
            for share in _CARRY_CHECK_SHARES:
                q = q0 + share * (q1 - q0)
                self.ik.set_object_pose(self.ik.frame_pose(q, "a1_sensor") @ T_sensor_object)
                hit = self.ik.collisions(q, geoms, _CARRY_CLEARANCE_M)
                if hit:
                    return hit
            return []
        finally:
            self.ik.set_object_pose(self.engine.object_pose())
