"""The statics robot: a :class:`heftkit.behaviour.robot.Robot` by rigid-body statics.

The object hangs rigidly from EE1 at an operator grasp (until the grip gives); its loads on
the two wrist sensors follow from statics — the load on EE1 is the gravity wrench plus what
EE2 pushes, ``w_g + w_2`` about EE1's origin (the paper's remainder ``w_r¹ = −w_g − w_2`` is
the hand's wrench on the object, the reading its reaction). The second hand moves by ray
casting from where it really is; pushes meet Coulomb friction at the support. Readings carry
per-axis noise, bias, drift, kicks and the wobble after a wrist turn. Everything random comes
from one seed.

Frames: world (x forward, y left, z up, :mod:`heftkit.sim.statics.reach`), EE1 (the holding
hand's sensor frame: origin at the grasp point, z along the grasp's approach), the object
frame (the mesh's), EE2 (the second hand's sensor, z along its last motion).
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
    WrenchStream,
    check_duration,
    concat_streams,
)
from heftkit.errors import (
    CollisionError,
    ForceLimitError,
    InvalidValueError,
    ReachLimitError,
)
from heftkit.sim.objects import Grasp, SimObject
from heftkit.sim.statics.config import StaticsConfig
from heftkit.sim.statics.contact import SupportGeometry
from heftkit.sim.statics.disturbance import Disturbances
from heftkit.sim.statics.grip import settle_rotation
from heftkit.sim.statics.hand import PATH_CHECK_STEP_M as PATH_CHECK_STEP_M
from heftkit.sim.statics.hand import _SecondHand
from heftkit.sim.statics.placement import forward_yaw, resolve_grasp
from heftkit.sim.statics.sensor import SensorState
from heftkit.sim.statics.slip import SlipEvent
from heftkit.sim.statics.world import _CLOCK_EPS, _Push
from heftkit.spatial import Transform

__all__ = ["StaticsRobot"]

Array = NDArray[np.float64]

#: Directions given to the robot must be unit vectors within this.
DIRECTION_TOLERANCE = 1e-6


class StaticsRobot(_SecondHand):
    """A dual-arm robot holding ``obj`` at ``grasp`` in EE1, by statics.

    Parameters
    ----------
    obj
        The object (mesh, mass, COM in its own frame).
    grasp
        An operator grasp (point on the surface and approach, object frame) or the index of
        one of ``obj.grasps``.
    config
        Limits, sensors, grip, slips, kicks (:class:`StaticsConfig`).
    seed
        Seed of every random draw (biases, drifts, noise, kicks, contact noise).

    Raises
    ------
    ReachLimitError
        If the grasp puts the holding hand out of its own arm's reach.
    """

    def __init__(
        self,
        obj: SimObject,
        grasp: Grasp | int = 0,
        config: StaticsConfig | None = None,
        *,
        seed: int = 0,
    ) -> None:
        self.config = cfg = config or StaticsConfig()
        self.object = obj
        self.grasp = resolve_grasp(obj, grasp)
        streams = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(4)]
        self._ee1 = SensorState(cfg.ee1_sensor, streams[0])
        self._ee2 = SensorState(cfg.ee2_sensor, streams[1])
        self._contact_rng = streams[2]
        self._g_world = np.asarray(cfg.gravity_world_mps2, dtype=float)
        self._limits = RobotLimits(
            gravity_world_mps2=self._g_world,
            ee1_max_force_n=cfg.ee1_max_force_n,
            ee1_max_torque_nm=cfg.ee1_max_torque_nm,
            ee2_max_force_n=cfg.ee2_max_force_n,
            ee2_max_torque_nm=cfg.ee2_max_torque_nm,
            max_wrist_turn_rad=cfg.max_wrist_turn_rad,
            max_guarded_distance_m=cfg.max_guarded_distance_m,
            min_contact_force_n=cfg.min_contact_force_n,
            sample_rate_hz=cfg.sample_rate_hz,
            ee2_friction_coeff=cfg.support_friction,
        )
        # The object upright in the world, turned about the vertical to extend forward.
        T_object_ee1 = self.grasp.T_object_ee1()
        R_world_object = forward_yaw(obj, self.grasp)
        self._T_ee1_object_lift = T_object_ee1.inverse()
        self._R_world_ee1 = R_world_object * T_object_ee1.rotation
        self._R_lift = self._R_world_ee1
        self._p_world_ee1 = np.asarray(cfg.ee1_lift_world_m, dtype=float)
        if not cfg.reach.holding_reaches(self._p_world_ee1[None])[0]:
            raise ReachLimitError(
                f"grasp {self.grasp.label!r} of {obj.name!r} puts the holding hand at "
                f"{np.round(self._p_world_ee1, 3).tolist()} m (world), out of its reach"
            )
        self._geometry = SupportGeometry(obj)
        self._t = 0.0
        self._slips: list[SlipEvent] = []
        self._pending = list(cfg.slips)
        self._mass_kg = obj.mass_kg
        self.dropped = False
        """True once the grip let go of the object entirely."""
        self._p_world_ee2 = np.asarray(cfg.ee2_home_world_m, dtype=float)
        self._R_world_ee2 = Rotation.identity()
        self._push: _Push | None = None
        self._disturbances = Disturbances(cfg, obj.com_m, streams[3])
        # The lift itself: a grasp that cannot hold the object upright lets it settle first.
        lift = settle_rotation(self._load_fn(), cfg.grip)
        self.lift_slip_rad = 0.0
        """How far the object turned in the hand at lift, before t = 0 (rad)."""
        if lift is None:
            self._drop()
        else:
            self.lift_slip_rad = float(lift.magnitude())
            self._T_ee1_object_lift = Transform(lift) @ self._T_ee1_object_lift

    # ---- truth, for tests and the sweep -------------------------------------------------
    @property
    def time_s(self) -> float:
        """The robot clock, s."""
        return self._t

    @property
    def slip_events(self) -> tuple[SlipEvent, ...]:
        """Every slip so far (injected and grip), in time order (lift settling excluded)."""
        return tuple(self._slips)

    @property
    def slip_events_t_s(self) -> Array:
        """Start times (k,) of :attr:`slip_events`, s."""
        return np.array([s.t_s for s in self._slips], dtype=float)

    def T_ee1_object(self, t_s: float | None = None) -> Transform:
        """The object's true pose in EE1 at ``t_s`` (now by default)."""
        t = self._t if t_s is None else float(t_s)
        return Transform(self._slip_rotation(np.array([t]))[0]) @ self._T_ee1_object_lift

    def com_ee1_m(self) -> Array:
        """The object's true COM (3,) in EE1 now, m."""
        return self.T_ee1_object().apply(self.object.com_m)

    @property
    def kick_times_s(self) -> Array:
        """Start times (k,) of the injected kicks on the robot's clock, s, in order."""
        return self._disturbances.kick_times_s

    def sensor_bias(self) -> tuple[Array, Array]:
        """The EE1 and EE2 sensors' offsets (6,) each, (f, τ), now (bias plus drift)."""
        t = np.array([self._t])
        return self._ee1.offset(t)[0], self._ee2.offset(t)[0]

    # ---- the Robot protocol -------------------------------------------------------------
    @property
    def limits(self) -> RobotLimits:
        """The robot's force, motion and sensing limits and the world's gravity."""
        return self._limits

    def T_world_ee1(self) -> Transform:
        """The holding hand's sensor pose in the world, now."""
        return Transform(self._R_world_ee1, self._p_world_ee1.copy())

    def read_wrenches(self, duration_s: float) -> WrenchStream:
        """Both sensors over the next ``duration_s`` s (n = round(duration · rate) ≥ 1)."""
        duration = check_duration(duration_s)
        n = max(round(duration * self.config.sample_rate_hz), 1)
        return self._sample(n)

    def turn_wrist(self, rotvec_ee1_rad: ArrayLike) -> WrenchStream | None:
        """Turn the holding wrist by a rotation vector (3,) in EE1, rad; block until settled.
        Returns both sensors' readings during the turn and its settling (the orientation at
        each sample).

        Raises
        ------
        InvalidValueError
            Beyond ``limits.max_wrist_turn_rad``.
        ReachLimitError
            Past the wrist's joint limit (``config.max_wrist_tilt_rad`` from the lift pose).
        CollisionError
            While the second hand touches the object (retract first), or when the turn
            would sweep the object into the second hand.
        """
        rv = as_array(rotvec_ee1_rad, (3,), "rotvec_ee1_rad")
        angle = float(np.linalg.norm(rv))
        if angle > self._limits.max_wrist_turn_rad:
            raise InvalidValueError(
                f"wrist turn of {angle:.4g} rad exceeds max_wrist_turn_rad "
                f"{self._limits.max_wrist_turn_rad:.4g}"
            )
        if self._push is not None:
            raise CollisionError("turn_wrist while the second hand touches the object: retract")
        R_new = self._R_world_ee1 * Rotation.from_rotvec(rv)
        tilt = float((self._R_lift.inv() * R_new).magnitude())
        if tilt > self.config.max_wrist_tilt_rad:
            raise ReachLimitError(
                f"wrist turn to {np.rad2deg(tilt):.1f} deg from the lift pose passes the joint "
                f"limit {np.rad2deg(self.config.max_wrist_tilt_rad):.1f} deg; nothing moved"
            )
        ee2_obj = self._to_object(self._world_to_ee1(self._p_world_ee2, R_new))
        if not self.dropped and self.object.contains(ee2_obj[None])[0]:
            raise CollisionError("the wrist turn would sweep the object into the second hand")
        t_start, duration = self._t, angle / self.config.wrist_speed_rad_s
        n = int(np.floor(duration * self.config.sample_rate_hz + _CLOCK_EPS))
        segments: list[WrenchStream | None] = []
        if n > 0:  # the wrist on its way: the orientation at each sample
            t = t_start + (np.arange(n, dtype=float) + 1.0) / self.config.sample_rate_hz
            share = np.clip((t - t_start) / duration, 0.0, 1.0)
            path = self._R_world_ee1 * Rotation.from_rotvec(share[:, None] * rv[None, :])
            segments.append(self._sample(n, path))
        self._advance(t_start + duration)
        self._R_world_ee1 = R_new
        d = self._contact_rng.normal(size=3)
        self._disturbances.start_wobble(self._t, d / np.linalg.norm(d))
        segments.append(self._record(self._t + self.config.settle_s))
        self._check_grip()
        return concat_streams(segments)

    def reachable(self, points_ee1_m: ArrayLike) -> NDArray[np.bool_]:
        """Mask (k,) of the points (k, 3) (EE1, m) the second hand reaches now, outside the
        holding hand's clearance ball."""
        p = as_array(points_ee1_m, (None, 3), "points_ee1_m")
        world = self.T_world_ee1().apply(p).reshape(-1, 3)
        return self.config.reach.support_reaches(world, self._p_world_ee1)

    def guarded_move(
        self,
        start_ee1_m: ArrayLike,
        direction_ee1: ArrayLike,
        max_distance_m: float,
        contact_force_n: float,
    ) -> GuardedMove:
        """Move EE2 to the start, then along the direction until contact or the distance.

        Raises
        ------
        CollisionError
            The start lies inside the object or the holding hand's clearance ball, or the
            path runs through that ball.
        ReachLimitError
            The start or the path is out of the second arm's reach.
        InvalidValueError
            A non-unit direction, a distance beyond ``limits.max_guarded_distance_m`` or a
            threshold below ``limits.min_contact_force_n``.
        """
        start = as_array(start_ee1_m, (3,), "start_ee1_m")
        u = as_unit_vectors(direction_ee1, (3,), "direction_ee1", DIRECTION_TOLERANCE)
        check_positive(max_distance_m, "max_distance_m")
        if max_distance_m > self._limits.max_guarded_distance_m:
            raise InvalidValueError(
                f"max_distance_m {max_distance_m} exceeds max_guarded_distance_m "
                f"{self._limits.max_guarded_distance_m}"
            )
        if not contact_force_n >= self._limits.min_contact_force_n:
            raise InvalidValueError(
                f"contact_force_n {contact_force_n} is below min_contact_force_n "
                f"{self._limits.min_contact_force_n}"
            )
        hit = self._cast(start, u, max_distance_m)
        travel = max_distance_m if hit is None else hit.distance_m
        self._check_path(start, u, travel)
        segments = [self._transit_to(start)]
        self._orient_ee2(u)
        segments.append(self._record(self._t + travel / self.config.guarded_speed_m_s))
        if hit is None:
            end = start + travel * u
            self._p_world_ee2 = self.T_world_ee1().apply(end)
            self._push = None
            return GuardedMove("free", start, end, None, concat_streams(segments))
        point, normal = self._measured(hit)
        self._p_world_ee2 = self.T_world_ee1().apply(hit.point_ee1_m)
        self._press(hit.point_ee1_m, contact_force_n * u)
        return GuardedMove("contact", start, point, normal, concat_streams(segments))

    def push(self, point_ee1_m: ArrayLike, direction_ee1: ArrayLike, force_n: float) -> PushResult:
        """Push EE2 at the point along the direction with ``force_n`` N (force control).

        The hand approaches from ``config.push_approach_m`` outside the point and searches
        twice that far; a direction outside the support's friction cone slides the hand
        ``config.slide_m`` along the surface, where it pushes with what the cone allows
        (``PushResult.slid``). When the load passes the grip limit the object starts to turn
        in the holding hand as the push returns (a ``"grip"`` slip event).

        Raises
        ------
        ForceLimitError
            ``force_n`` above ``limits.ee2_max_force_n`` (nothing moved).
        ReachLimitError
            The point or the approach is out of reach.
        CollisionError
            The approach starts inside the object or runs through the holding hand's
            clearance ball.
        """
        p = as_array(point_ee1_m, (3,), "point_ee1_m")
        d = as_unit_vectors(direction_ee1, (3,), "direction_ee1", DIRECTION_TOLERANCE)
        check_positive(force_n, "force_n")
        if force_n > self._limits.ee2_max_force_n:
            raise ForceLimitError(
                f"push of {force_n:.4g} N exceeds ee2_max_force_n {self._limits.ee2_max_force_n}"
            )
        if not self.reachable(p[None])[0]:
            raise ReachLimitError(f"push point {np.round(p, 3).tolist()} (EE1) is out of reach")
        approach = self.config.push_approach_m
        start = p - approach * d
        hit = self._cast(start, d, 2.0 * approach)
        travel = 2.0 * approach if hit is None else hit.distance_m
        self._check_path(start, d, travel)
        segments = [self._transit_to(start)]
        self._orient_ee2(d)
        segments.append(self._record(self._t + travel / self.config.guarded_speed_m_s))
        settle = self.config.settle_s
        if hit is None:
            self._p_world_ee2 = self.T_world_ee1().apply(start + travel * d)
            self._push = None
            segments.append(self._record(self._t + settle))
            return PushResult(start + travel * d, 0.0, False, wrenches=concat_streams(segments))
        support = self._geometry.push_force(hit, d, force_n, self._T_now(), self.config)
        self._p_world_ee2 = self.T_world_ee1().apply(support.point_ee1_m)
        if support.force_ee1_n is None:
            self._push = None
            segments.append(self._record(self._t + settle))
            return PushResult(
                support.point_ee1_m,
                0.0,
                False,
                slid=support.slid,
                wrenches=concat_streams(segments),
            )
        self._press(support.point_ee1_m, support.force_ee1_n)
        segments.append(self._record(self._t + settle))
        self._check_grip()
        size = float(np.linalg.norm(support.force_ee1_n))
        return PushResult(
            support.point_ee1_m, size, True, slid=support.slid, wrenches=concat_streams(segments)
        )

    def retract(self) -> WrenchStream | None:
        """Take the second hand off the object back to its home pose (blocking); both
        sensors' readings during the motion."""
        segments: list[WrenchStream | None] = []
        if self._push is not None:
            back = self._p_world_ee2 - self.config.push_approach_m * self._R_world_ee2.apply(
                [0.0, 0.0, 1.0]
            )
            self._push = None
            t_back = self.config.push_approach_m / self.config.guarded_speed_m_s
            segments.append(self._record(self._t + t_back))
            self._p_world_ee2 = back
        home = np.asarray(self.config.ee2_home_world_m, dtype=float)
        segments.append(
            self._record(
                self._t
                + float(np.linalg.norm(home - self._p_world_ee2)) / self.config.hand_speed_m_s
            )
        )
        self._p_world_ee2 = home
        self._R_world_ee2 = Rotation.identity()
        return concat_streams(segments)
