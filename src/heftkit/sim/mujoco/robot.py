"""``MujocoRobot``: a RoboSimian-like dual-arm robot on MuJoCo behind the Robot protocol.

At construction the object stands on its support with the EE1 hand open around the
operator grasp; the hand squeezes, lifts the object and the support goes away. From then on
the object is held by friction at the pads only. Motions: free moves are IK goals (mink,
joint limits, EE2 kept clear of the object) reached along min-jerk joint paths; guarded
moves and pushes are straight Cartesian lines tracked by differential IK; the push is an
admittance loop on the EE2 wrist force. Every motion watches for robot–object contact
other than the one sought (:class:`~heftkit.errors.CollisionError`) and for the object
moving in the hand (:class:`GraspSlipError`).

While EE1 is meant to be still — a guarded move, a push or a retract of EE2 — the robot
records both wrists at ``sample_rate_hz`` (:class:`~heftkit.sim.mujoco.engine.Recorder`,
the sensor model on top) and returns the readings with the motion
(``GuardedMove.wrenches``, ``PushResult.wrenches``, ``retract()``), as the statics robot
does, so the behaviour's slip watch runs during them; the samples while EE2 still leaves
an earlier contact are left out (the watch takes EE2's push about the motion's own contact
point only), and a guarded move's and a push's end where the contact begins.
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
    concat_streams,
)
from heftkit.errors import (
    CollisionError,
    ForceLimitError,
    InvalidValueError,
)
from heftkit.sim.mujoco.config import MujocoConfig
from heftkit.sim.mujoco.engine import Recorder
from heftkit.sim.mujoco.motion import Motion
from heftkit.sim.mujoco.placement import EE2_REACH_M
from heftkit.sim.mujoco.rating import grip_rating_nm
from heftkit.sim.mujoco.slip_truth import (
    INJECTED_SLIP_ANGLE_RAD,
    INJECTED_SLIP_DISPLACEMENT_M,
    INJECTED_SLIP_GRIP_SHARE,
    INJECTED_SLIP_MAX_S,
    GraspSlipError,
    SlipTruth,
)
from heftkit.sim.objects import SimObject, get_object
from heftkit.sim.statics.config import WristSensorConfig
from heftkit.sim.statics.sensor import SensorState
from heftkit.sim.statics.slip import SlipEvent
from heftkit.spatial import Transform

__all__ = ["GraspSlipError", "MujocoRobot"]


Array = NDArray[np.float64]

#: Distance the EE2 approach starts short of a push point, m.
_PUSH_STANDOFF_M = 0.06
#: Extra travel allowed past the push point while looking for the surface, m.
_PUSH_OVERTRAVEL_M = 0.08
#: How far EE2 backs off along the last approach when retracting, m.
_RETRACT_BACKOFF_M = 0.12
#: Clearance EE2 keeps from the EE1 sensor, m.
_HAND_CLEARANCE_M = 0.18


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
        self.motion = Motion(self.obj, grasp, self.cfg, seed=seed)
        self._sample_every = max(round(1.0 / (self.cfg.sample_rate_hz * self.cfg.timestep_s)), 1)
        self._last_direction_world: Array | None = None
        self._limits = RobotLimits(
            gravity_world_mps2=self.motion.engine.gravity,
            ee1_max_force_n=self.cfg.ee1_max_force_n,
            # the grip's measured rating at this grasp and seat (sim.mujoco.rating), not a
            # nominal one its friction cannot hold
            ee1_max_torque_nm=grip_rating_nm(self.obj.name, grasp, self.cfg, self.motion.seat_rank),
            ee2_max_force_n=self.cfg.max_push_force_n,
            ee2_max_torque_nm=self.cfg.ee1_max_torque_nm,
            max_wrist_turn_rad=self.cfg.max_wrist_turn_rad,
            max_guarded_distance_m=self.cfg.max_guarded_distance_m,
            min_contact_force_n=self.cfg.min_contact_force_n,
            sample_rate_hz=self.cfg.sample_rate_hz,
            ee2_friction_coeff=self.cfg.object_friction,
        )
        self.truth = SlipTruth(self.obj, self.motion, self.cfg, raise_on_slip=raise_on_slip)
        """The ground truth of slips in the hand (injected and grip slips)."""
        self.motion.watch_slip = self.truth.check

    # --- the protocol -----------------------------------------------------------------
    @property
    def limits(self) -> RobotLimits:
        """The robot's force, motion and sensing limits and the world's gravity."""
        return self._limits

    def read_wrenches(self, duration_s: float) -> WrenchStream:
        """Both wrist sensors over the next ``duration_s`` s (the robot holds still)."""
        duration = check_duration(duration_s)
        return self._sample(max(round(duration * self.cfg.sample_rate_hz), 1))

    def _start_stream(self) -> None:
        """Record both wrists from now on, while EE1 is meant to be still (EE2 moves)."""
        if self.cfg.stream_motions:
            self.motion.engine.start_recording(1.0 / self.cfg.sample_rate_hz)

    def _end_stream(self, *, free_only: bool = False) -> WrenchStream | None:
        """What the recording since :meth:`_start_stream` holds, the sensor model on top,
        from the first sample with EE2 off the object on (the samples before it, EE2
        leaving an earlier contact, carry a push about another point than the motion's);
        with ``free_only`` up to the first sample after that with EE2 on the object again
        (a guarded move's or a push's stream ends where its contact begins, as the statics
        robot's guarded move does: the tool's impact swings the object in the soft grip,
        2-7 N·m at EE1 that the static push compensation does not hold, which read as
        slips in 5 of 10 clean seed-0 trials; a push's admittance ramp read 1.8 N·m,
        stanchion g0 seed 0). None when nothing was recorded."""
        rec = self.motion.engine.stop_recording()
        if rec is None:
            return None
        touching = np.asarray(rec.touching["a2_"] + [False], dtype=bool)
        first = int(np.argmin(touching))
        last = len(rec.t_s)
        if free_only:
            again = np.flatnonzero(touching[first:last])
            last = first + int(again[0]) if len(again) else last
        return self._measured(rec, first, last)

    def _measured(self, rec: Recorder, first: int, last: int) -> WrenchStream | None:
        """Samples ``first:last`` of ``rec`` with the sensors' imperfections (None if
        none)."""
        t = np.asarray(rec.t_s[first:last], dtype=float)
        if len(t) == 0:
            return None
        streams = []
        for p in ("a1_", "a2_"):
            f, tau, q = (x[first:last] for x in rec.arrays(p))
            y = self.sensors[p].measure(t, np.hstack([f, tau]))
            streams.append(SensorStream(y[:, :3], y[:, 3:], q))
        return WrenchStream(t, streams[0], streams[1])

    def _sample(self, n: int) -> WrenchStream:
        """``n`` samples of both wrist sensors at ``sample_rate_hz`` while holding still,
        the object watched at each (imperfections of the sensor model on top)."""
        eng = self.motion.engine
        t = np.empty(n)
        out = {p: (np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 4))) for p in ("a1_", "a2_")}
        for i in range(n):
            self.motion.hold(self._sample_every)
            t[i] = eng.data.time
            for p, (f, tau, q) in out.items():
                f[i], tau[i], q[i] = eng.wrench(p)
            self.truth.check()  # every sample: a forced slip is reported within 10 ms
        streams = []
        for p, (f, tau, q) in out.items():
            y = self.sensors[p].measure(t, np.hstack([f, tau]))
            streams.append(SensorStream(y[:, :3], y[:, 3:], q))
        return WrenchStream(t, streams[0], streams[1])

    def T_world_ee1(self) -> Transform:
        """The EE1 sensor pose in the world, now."""
        return self.motion.engine.site_pose("a1_")

    def turn_wrist(self, rotvec_ee1_rad: ArrayLike) -> WrenchStream | None:
        """Turn EE1 by the rotation vector (3,) (EE1 frame, rad) about its origin and
        settle. Returns both wrists' readings during the turn and its settling, each with
        EE1's orientation at that sample (``MujocoConfig.stream_turns``; the arm follows
        a smooth joint path, so the readings are the rigid load plus the object's inertia,
        which the behaviour's turn watch fits), then ``MujocoConfig.turn_stream_s`` of
        still reading; None when neither is on."""
        rv = as_array(rotvec_ee1_rad, (3,), "rotvec_ee1_rad")
        angle = float(np.linalg.norm(rv))
        if angle > self._limits.max_wrist_turn_rad:
            raise InvalidValueError(
                f"wrist turn of {angle:.3f} rad exceeds max_wrist_turn_rad "
                f"{self._limits.max_wrist_turn_rad}"
            )
        T = self.T_world_ee1()
        target = Transform(T.rotation * Rotation.from_rotvec(rv), T.translation_m)
        eng = self.motion.engine
        if self.cfg.stream_turns:
            eng.start_recording(1.0 / self.cfg.sample_rate_hz)
        try:
            self.motion.move_ee1(target)
        finally:
            rec = eng.stop_recording()
        parts = [] if rec is None else [self._measured(rec, 0, len(rec.t_s))]
        n = round(self.cfg.turn_stream_s * self.cfg.sample_rate_hz)
        if n > 0:
            parts.append(self._sample(n))
        return concat_streams(parts)

    def reachable(self, points_ee1_m: ArrayLike) -> NDArray[np.bool_]:
        """Mask (k,) of the points (k, 3) (EE1 frame) within EE2's reach shell and clear of
        the holding hand (a workspace model; the motion itself checks IK)."""
        pts = as_array(points_ee1_m, (None, 3), "points_ee1_m")
        world = self.T_world_ee1().apply(pts)
        shoulder = self.motion.shoulder_world("a2_")
        r = np.linalg.norm(world - shoulder, axis=1)
        clear = np.linalg.norm(pts, axis=1) >= _HAND_CLEARANCE_M
        r_min, r_max = EE2_REACH_M
        mask: NDArray[np.bool_] = (r >= r_min) & (r <= r_max) & clear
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
        if self.motion.inside_object(start_w):
            raise CollisionError(
                f"guarded move start {start.tolist()} (EE1) lies inside the object"
            )
        self._start_stream()
        try:
            # the approach may start farther back on the line (a start EE2 reaches)
            from_w = self.motion.approach(start_w, d_w)
            # only now: a refused approach moved nothing, and the retract must not back off
            # along a line EE2 never took (three chair retracts ran EE2 into the chair so)
            self._last_direction_world = d_w
            back_m = float((start_w - from_w) @ d_w)
            hit = self.motion.line(from_w, d_w, max_distance_m + back_m, contact_force_n)
        finally:
            stream = self._end_stream(free_only=True)
        T = self.T_world_ee1()
        inv = T.inverse()
        if hit is None:
            end_w = start_w + max_distance_m * d_w
            return GuardedMove("free", start, inv.apply(end_w[None])[0], None, stream)
        point_w, normal_w = hit
        return GuardedMove(
            "contact", start, inv.apply(point_w[None])[0], inv.rotation.apply(normal_w), stream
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
        start_w = point_w - _PUSH_STANDOFF_M * d_w
        if self.motion.inside_object(start_w):
            raise CollisionError(
                f"push approach start (EE1 {point.tolist()}) lies inside the object"
            )
        self._start_stream()
        try:
            # maybe farther back on the line; the rod kept clear on the line to the point
            from_w = self.motion.approach(start_w, d_w, push_to_w=point_w)
            self._last_direction_world = d_w  # after the approach: see guarded_move
            back_m = float((start_w - from_w) @ d_w)
            hit = self.motion.line(
                from_w,
                d_w,
                _PUSH_STANDOFF_M + _PUSH_OVERTRAVEL_M + back_m,
                self._limits.min_contact_force_n,
            )
            pressed = None if hit is None else self.motion.press(d_w, force_n)
        finally:
            stream = self._end_stream(free_only=True)
        if pressed is None:
            end = (
                self.T_world_ee1()
                .inverse()
                .apply((start_w + (_PUSH_STANDOFF_M + _PUSH_OVERTRAVEL_M) * d_w)[None])[0]
            )
            return PushResult(end, 0.0, False, wrenches=stream)
        contact_w, reached = pressed
        inv = self.T_world_ee1().inverse()
        return PushResult(
            inv.apply(contact_w[None])[0],
            reached,
            reached > 0.0,
            slid=self.motion.push_slid,
            wrenches=stream,
        )

    def retract(self) -> WrenchStream | None:
        """Back EE2 off the object along the last approach, then to its home pose; both
        wrists' readings from when EE2 has left the object (``MujocoConfig.stream_motions``;
        None without)."""
        self._start_stream()
        try:
            self.motion.retract(self._last_direction_world, _RETRACT_BACKOFF_M)
        finally:
            stream = self._end_stream()
        self._last_direction_world = None  # at home: a second retract backs off nothing
        return stream

    # --- simulator extras -------------------------------------------------------------
    def inject_slip(
        self,
        t_s: float,
        *,
        grip_share: float = INJECTED_SLIP_GRIP_SHARE,
        angle_rad: float = INJECTED_SLIP_ANGLE_RAD,
        displacement_m: float = INJECTED_SLIP_DISPLACEMENT_M,
        max_duration_s: float = INJECTED_SLIP_MAX_S,
    ) -> None:
        """Make the object really slip in the hand once the clock passes ``t_s`` (s)
        (:meth:`SlipTruth.inject`: the grip weakened to ``grip_share`` until the object
        turned ``angle_rad``, moved ``displacement_m`` or ``max_duration_s`` passed)."""
        self.truth.inject(
            t_s,
            grip_share=grip_share,
            angle_rad=angle_rad,
            displacement_m=displacement_m,
            max_duration_s=max_duration_s,
        )

    @property
    def slip_events(self) -> tuple[SlipEvent, ...]:
        """Every ground-truth slip so far, in time order (:meth:`SlipTruth.events`)."""
        return self.truth.events

    def weaken_grip(self, share: float) -> None:
        """Scale the grip force and the pads' friction by ``share`` in (0, 1] (to force a
        slip; 1 restores the grip: :meth:`SlipTruth.weaken_grip`)."""
        self.truth.weaken_grip(share)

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
