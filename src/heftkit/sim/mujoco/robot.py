"""``MujocoRobot``: a RoboSimian-like dual-arm robot on MuJoCo behind the Robot protocol.

At construction the object stands on its support with the EE1 hand open around the
operator grasp; the hand squeezes, lifts the object and the support goes away. From then on
the object is held by friction at the pads only. Motions: free moves are IK goals (mink,
joint limits, EE2 kept clear of the object) reached along min-jerk joint paths; guarded
moves and pushes are straight Cartesian lines tracked by differential IK; the push is an
admittance loop on the EE2 wrist force. Every motion watches for robot–object contact
other than the one sought (:class:`~heftkit.errors.CollisionError`) and for the object
moving in the hand (:class:`GraspSlipError`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from heftkit._validation import as_array, as_unit_vectors, check_positive
from heftkit.behaviour.robot import (
    GuardedMove,
    PushResult,
    RobotLimits,
    SensorStream,
    WrenchStream,
    check_duration,
)
from heftkit.errors import (
    CollisionError,
    ConfigError,
    ForceLimitError,
    InvalidValueError,
    RobotError,
)
from heftkit.sim.mujoco.config import MujocoConfig
from heftkit.sim.mujoco.motion import Motion
from heftkit.sim.objects import SimObject, get_object
from heftkit.sim.statics.config import WristSensorConfig
from heftkit.sim.statics.sensor import SensorState
from heftkit.spatial import Transform

__all__ = ["GraspSlipError", "MujocoRobot"]

Array = NDArray[np.float64]

#: Distance the EE2 approach starts short of a push point, m.
_PUSH_STANDOFF_M = 0.06
#: Extra travel allowed past the push point while looking for the surface, m.
_PUSH_OVERTRAVEL_M = 0.08
#: How far EE2 backs off along the last approach when retracting, m.
_RETRACT_BACKOFF_M = 0.12
#: Reach model of ``reachable``: shell of tool-centre distances from the EE2 shoulder, m.
_REACH_MIN_M = 0.25
_REACH_MAX_M = 1.05
#: Clearance EE2 keeps from the EE1 sensor, m.
_HAND_CLEARANCE_M = 0.18


class GraspSlipError(RobotError):
    """The object moved in the holding hand (slip or in-hand rotation) beyond the tolerance."""


class MujocoRobot:
    """A simulated dual-arm robot holding ``obj`` at operator grasp ``grasp`` in EE1.

    Parameters
    ----------
    obj
        The object or its catalogue name.
    grasp
        Index of the operator grasp location.
    config
        Physics, hand and motion settings.
    ee1_sensor, ee2_sensor
        Imperfections added on top of MuJoCo's readings (bias, drift, noise, spikes,
        dropped rows): the statics simulator's sensor model, drawn from ``seed``.
    seed
        Seed of the sensor imperfections.
    raise_on_slip
        Raise :class:`GraspSlipError` when the object moves in the hand; otherwise the
        slip only shows in :meth:`slip_m` and in the wrenches.
    """

    def __init__(
        self,
        obj: SimObject | str,
        grasp: int = 0,
        config: MujocoConfig | None = None,
        *,
        ee1_sensor: WristSensorConfig | None = None,
        ee2_sensor: WristSensorConfig | None = None,
        seed: int = 0,
        raise_on_slip: bool = True,
    ) -> None:
        self.obj = get_object(obj) if isinstance(obj, str) else obj
        self.cfg = config or MujocoConfig()
        streams = np.random.default_rng(seed).spawn(2)
        self.sensors = {
            "a1_": SensorState(ee1_sensor or WristSensorConfig(), streams[0]),
            "a2_": SensorState(ee2_sensor or WristSensorConfig(), streams[1]),
        }
        self.raise_on_slip = raise_on_slip
        self.motion = Motion(self.obj, grasp, self.cfg)
        self._sample_every = max(round(1.0 / (self.cfg.sample_rate_hz * self.cfg.timestep_s)), 1)
        self._last_direction_world: Array | None = None
        self._limits = RobotLimits(
            gravity_world_mps2=self.motion.engine.gravity,
            ee1_max_force_n=self.cfg.ee1_max_force_n,
            ee1_max_torque_nm=self.cfg.ee1_max_torque_nm,
            ee2_max_force_n=self.cfg.max_push_force_n,
            ee2_max_torque_nm=self.cfg.ee1_max_torque_nm,
            max_wrist_turn_rad=self.cfg.max_wrist_turn_rad,
            max_guarded_distance_m=self.cfg.max_guarded_distance_m,
            min_contact_force_n=self.cfg.min_contact_force_n,
            sample_rate_hz=self.cfg.sample_rate_hz,
            ee2_friction_coeff=self.cfg.object_friction,
        )
        self.motion.watch_slip = self._check_slip

    # --- the protocol -----------------------------------------------------------------
    @property
    def limits(self) -> RobotLimits:
        """The robot's force, motion and sensing limits and the world's gravity."""
        return self._limits

    def read_wrenches(self, duration_s: float) -> WrenchStream:
        """Both wrist sensors over the next ``duration_s`` s (the robot holds still)."""
        duration = check_duration(duration_s)
        eng = self.motion.engine
        n = max(round(duration * self.cfg.sample_rate_hz), 1)
        t = np.empty(n)
        out = {p: (np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 4))) for p in ("a1_", "a2_")}
        for i in range(n):
            eng.step(self._sample_every)
            t[i] = eng.data.time
            for p, (f, tau, q) in out.items():
                f[i], tau[i], q[i] = eng.wrench(p)
            self._check_slip()  # every sample: a forced slip is reported within 10 ms
        streams = []
        for p, (f, tau, q) in out.items():
            y = self.sensors[p].measure(t, np.hstack([f, tau]))
            streams.append(SensorStream(y[:, :3], y[:, 3:], q))
        return WrenchStream(t, streams[0], streams[1])

    def T_world_ee1(self) -> Transform:
        """The EE1 sensor pose in the world, now."""
        return self.motion.engine.site_pose("a1_")

    def turn_wrist(self, rotvec_ee1_rad: ArrayLike) -> None:
        """Turn EE1 by the rotation vector (3,) (EE1 frame, rad) about its origin."""
        rv = as_array(rotvec_ee1_rad, (3,), "rotvec_ee1_rad")
        angle = float(np.linalg.norm(rv))
        if angle > self._limits.max_wrist_turn_rad:
            raise InvalidValueError(
                f"wrist turn of {angle:.3f} rad exceeds max_wrist_turn_rad "
                f"{self._limits.max_wrist_turn_rad}"
            )
        T = self.T_world_ee1()
        target = Transform(T.rotation * Rotation.from_rotvec(rv), T.translation_m)
        self.motion.move_ee1(target)

    def reachable(self, points_ee1_m: ArrayLike) -> NDArray[np.bool_]:
        """Mask (k,) of the points (k, 3) (EE1 frame) within EE2's reach shell and clear of
        the holding hand (a workspace model; the motion itself checks IK)."""
        pts = as_array(points_ee1_m, (None, 3), "points_ee1_m")
        world = self.T_world_ee1().apply(pts)
        shoulder = self.motion.shoulder_world("a2_")
        r = np.linalg.norm(world - shoulder, axis=1)
        clear = np.linalg.norm(pts, axis=1) >= _HAND_CLEARANCE_M
        mask: NDArray[np.bool_] = (r >= _REACH_MIN_M) & (r <= _REACH_MAX_M) & clear
        return mask

    def guarded_move(
        self,
        start_ee1_m: ArrayLike,
        direction_ee1: ArrayLike,
        max_distance_m: float,
        contact_force_n: float,
    ) -> GuardedMove:
        """Move EE2 to the start, then along the direction until contact or the distance."""
        start = as_array(start_ee1_m, (3,), "start_ee1_m")
        d = as_unit_vectors(direction_ee1, (3,), "direction_ee1")
        check_positive(max_distance_m, "max_distance_m")
        check_positive(contact_force_n, "contact_force_n")
        if max_distance_m > self._limits.max_guarded_distance_m:
            raise InvalidValueError(
                f"max_distance_m {max_distance_m} exceeds max_guarded_distance_m "
                f"{self._limits.max_guarded_distance_m}"
            )
        if contact_force_n < self._limits.min_contact_force_n:
            raise InvalidValueError(
                f"contact_force_n {contact_force_n} is below min_contact_force_n "
                f"{self._limits.min_contact_force_n}"
            )
        T = self.T_world_ee1()
        start_w, d_w = T.apply(start[None])[0], T.rotation.apply(d)
        self._last_direction_world = d_w
        if self.motion.inside_object(start_w):
            raise CollisionError(
                f"guarded move start {start.tolist()} (EE1) lies inside the object"
            )
        self.motion.approach(start_w, d_w)
        hit = self.motion.line(start_w, d_w, max_distance_m, contact_force_n)
        T = self.T_world_ee1()
        inv = T.inverse()
        if hit is None:
            end_w = start_w + max_distance_m * d_w
            return GuardedMove("free", start, inv.apply(end_w[None])[0], None)
        point_w, normal_w = hit
        return GuardedMove(
            "contact", start, inv.apply(point_w[None])[0], inv.rotation.apply(normal_w)
        )

    def push(self, point_ee1_m: ArrayLike, direction_ee1: ArrayLike, force_n: float) -> PushResult:
        """Push EE2 at the point along the direction with ``force_n`` N (force control)."""
        point = as_array(point_ee1_m, (3,), "point_ee1_m")
        d = as_unit_vectors(direction_ee1, (3,), "direction_ee1")
        check_positive(force_n, "force_n")
        if force_n > self._limits.ee2_max_force_n:
            raise ForceLimitError(
                f"push force {force_n} N exceeds ee2_max_force_n {self._limits.ee2_max_force_n}"
            )
        T = self.T_world_ee1()
        point_w, d_w = T.apply(point[None])[0], T.rotation.apply(d)
        self._last_direction_world = d_w
        start_w = point_w - _PUSH_STANDOFF_M * d_w
        if self.motion.inside_object(start_w):
            raise CollisionError(
                f"push approach start (EE1 {point.tolist()}) lies inside the object"
            )
        self.motion.approach(start_w, d_w)
        hit = self.motion.line(
            start_w, d_w, _PUSH_STANDOFF_M + _PUSH_OVERTRAVEL_M, self._limits.min_contact_force_n
        )
        if hit is None:
            end = (
                self.T_world_ee1()
                .inverse()
                .apply((start_w + (_PUSH_STANDOFF_M + _PUSH_OVERTRAVEL_M) * d_w)[None])[0]
            )
            return PushResult(end, 0.0, False)
        contact_w, reached = self.motion.press(d_w, force_n)
        inv = self.T_world_ee1().inverse()
        return PushResult(inv.apply(contact_w[None])[0], reached, reached > 0.0)

    def retract(self) -> None:
        """Back EE2 off the object along the last approach, then to its home pose."""
        self.motion.retract(self._last_direction_world, _RETRACT_BACKOFF_M)

    # --- simulator extras -------------------------------------------------------------
    def weaken_grip(self, share: float) -> None:
        """Scale the grip force and the pads' friction by ``share`` in (0, 1] (to force a
        slip: the object then really slides or turns in the hand)."""
        if not 0 < share <= 1:
            raise ConfigError(f"grip share must be in (0, 1], got {share}")
        eng = self.motion.engine
        pads = sorted(eng.pad_geoms)
        eng.model.geom_friction[pads, 0] = share * self.cfg.pad_friction
        self.motion.grip_n = share * self.cfg.grip_force_n
        eng.set_grip(self.motion.grip_n)

    def slip_m(self) -> float:
        """How far the object's COM has moved in the hand since the lift, m."""
        return self.motion.slip_m()

    def truth_com_ee1_m(self) -> Array:
        """The object's true COM (3,) in the EE1 frame now, m."""
        T = self.T_world_ee1().inverse() @ self.motion.engine.object_pose()
        out: Array = T.apply(self.obj.com_m[None])[0]
        return out

    @property
    def time_s(self) -> float:
        """Simulated time, s."""
        return float(self.motion.engine.data.time)

    def _check_slip(self) -> None:
        s = self.motion.slip_m()
        if self.raise_on_slip and s > self.cfg.slip_tolerance_m:
            raise GraspSlipError(
                f"slip: the object moved {1000 * s:.1f} mm in the holding hand at "
                f"t = {self.time_s:.2f} s (grip {self.motion.grip_n:.0f} N per jaw, "
                f"EE1 load {np.linalg.norm(self.motion.engine.wrench('a1_')[1]):.1f} N·m)"
            )
