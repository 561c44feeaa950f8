"""The robot interface: everything the dual-arm behaviour needs from a robot, and nothing more.

A driver for a real robot, the statics simulator (:mod:`heftkit.sim.statics`) and the MuJoCo
robot all implement :class:`Robot`; the behaviour (:mod:`heftkit.behaviour.machine`) talks to
a robot through it alone. ``docs/robot-interface.md`` is the full contract for driver
writers; this module is its code form.

Frames and units
----------------
* **world**: z up, gravity ``RobotLimits.gravity_world_mps2`` (typically (0, 0, −9.81)).
* **EE1**: the holding hand's F/T *sensor* frame (origin at the sensor's measurement point).
  The object is held rigidly in it (until it slips), so every geometric argument of the
  interface — guarded-move starts and directions, push points, reach queries — is in EE1,
  in metres; the driver maps it to its own base frame with its current wrist pose.
* **EE2**: the second hand's F/T sensor frame; only its readings are in it.
* Wrench readings are ``(f, τ)`` in the sensor's own frame, about the sensor origin, in N and
  N·m, with the sign of the load **on the sensor**: an object of mass m held at COM c reads
  ``f = m g_s``, ``τ = c × m g_s`` (plus bias and noise), ``g_s`` gravity in the sensor frame.
  A push of EE2 on the object reads, at EE2, the reaction of the object on EE2.
* Quaternions are (w, x, y, z), scalar first, and give the sensor's orientation in the world
  (``R_world_sensor``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit._validation import as_array, as_unit_vectors, check_positive
from heftkit.errors import ConfigError, ShapeError
from heftkit.spatial import Transform

__all__ = [
    "MOVE_OUTCOMES",
    "GuardedMove",
    "MoveOutcome",
    "PushResult",
    "Robot",
    "RobotClock",
    "RobotLimits",
    "SensorStream",
    "WrenchStream",
    "concat_streams",
]

Array = NDArray[np.float64]

MoveOutcome = Literal["contact", "free"]
#: Outcomes of a guarded move.
MOVE_OUTCOMES: tuple[str, ...] = ("contact", "free")


@dataclass(frozen=True)
class RobotLimits:
    """What a robot can do: queried by the behaviour, never assumed."""

    gravity_world_mps2: Array
    """Gravity vector in the world frame (3,), m/s²."""
    ee1_max_force_n: float
    """Largest force magnitude the holding hand may carry, N."""
    ee1_max_torque_nm: float
    """Largest torque magnitude the holding hand may carry, N·m."""
    ee2_max_force_n: float
    """Largest push force of the second hand, N (a push above it raises ForceLimitError)."""
    ee2_max_torque_nm: float
    """Largest torque magnitude the second hand may carry, N·m."""
    max_wrist_turn_rad: float
    """Largest single relative wrist turn :meth:`Robot.turn_wrist` accepts, rad."""
    max_guarded_distance_m: float
    """Longest guarded move :meth:`Robot.guarded_move` accepts, m."""
    min_contact_force_n: float
    """Smallest contact-force threshold a guarded move can detect, N."""
    sample_rate_hz: float
    """Rate of the wrench streams, Hz."""
    ee2_friction_coeff: float
    """Coulomb friction coefficient μ (unitless) between the second hand's fingertip and the
    object: a push holds without sliding while the angle between it and the inward surface
    normal stays below ``atan(μ)``. Report a value the contact surely reaches (a lower
    bound; 0 for a frictionless contact); the behaviour keeps its pushes inside a share of
    that cone."""

    def __post_init__(self) -> None:
        object.__setattr__(
            self,
            "gravity_world_mps2",
            as_array(self.gravity_world_mps2, (3,), "RobotLimits.gravity_world_mps2"),
        )
        for name in (
            "ee1_max_force_n",
            "ee1_max_torque_nm",
            "ee2_max_force_n",
            "ee2_max_torque_nm",
            "max_wrist_turn_rad",
            "max_guarded_distance_m",
            "min_contact_force_n",
            "sample_rate_hz",
        ):
            check_positive(float(getattr(self, name)), f"RobotLimits.{name}")
        check_positive(
            float(self.ee2_friction_coeff), "RobotLimits.ee2_friction_coeff", allow_zero=True
        )
        if not np.linalg.norm(self.gravity_world_mps2) > 0:
            raise ConfigError("RobotLimits.gravity_world_mps2 must be non-zero")


@dataclass(frozen=True)
class SensorStream:
    """n samples of one wrist F/T sensor (its own frame, about its origin)."""

    force_n: Array
    """Force on the sensor (n, 3), N."""
    torque_nm: Array
    """Torque on the sensor (n, 3), N·m."""
    quat_world_sensor_wxyz: Array
    """Sensor orientation in the world (n, 4), quaternion (w, x, y, z)."""

    def __post_init__(self) -> None:
        f = as_array(self.force_n, (None, 3), "SensorStream.force_n", finite=False)
        n = len(f)
        object.__setattr__(self, "force_n", f)
        object.__setattr__(
            self,
            "torque_nm",
            as_array(self.torque_nm, (n, 3), "SensorStream.torque_nm", finite=False),
        )
        object.__setattr__(
            self,
            "quat_world_sensor_wxyz",
            as_array(
                self.quat_world_sensor_wxyz,
                (n, 4),
                "SensorStream.quat_world_sensor_wxyz",
                finite=False,
            ),
        )

    def __len__(self) -> int:
        return len(self.force_n)


@dataclass(frozen=True)
class WrenchStream:
    """Timestamped readings of both wrist sensors over one :meth:`Robot.read_wrenches` call.

    Readings may hold NaN rows (a dropped sample) and outliers, as real streams do; the
    behaviour's estimators deal with them.
    """

    t_s: Array
    """Sample times (n,), s, strictly increasing, on the robot's clock."""
    ee1: SensorStream
    """The holding hand's sensor."""
    ee2: SensorStream
    """The second hand's sensor (near zero, bias aside, while it touches nothing)."""

    def __post_init__(self) -> None:
        t = as_array(self.t_s, (None,), "WrenchStream.t_s")
        object.__setattr__(self, "t_s", t)
        if len(self.ee1) != len(t) or len(self.ee2) != len(t):
            raise ShapeError(
                f"WrenchStream: {len(t)} times but {len(self.ee1)} EE1 and "
                f"{len(self.ee2)} EE2 samples"
            )
        if len(t) > 1 and np.any(np.diff(t) <= 0):
            raise ShapeError("WrenchStream.t_s must be strictly increasing")


@dataclass(frozen=True)
class GuardedMove:
    """What a guarded move of the second hand found (EE1 frame, m)."""

    outcome: MoveOutcome
    """``"contact"``: the contact force passed the threshold; ``"free"``: the whole path up
    to the distance limit was free."""
    start_m: Array
    """Where the move started (3,)."""
    end_m: Array
    """Where the hand stopped (3,): the contact point, or the end of the free path."""
    normal: Array | None
    """Outward unit surface normal measured at the contact (3,) (e.g. from the contact force
    direction); None for a free path."""
    wrenches: WrenchStream | None = None
    """Both wrist sensors' readings during the move, from its start to its return, when the
    driver records them (None otherwise): the behaviour watches them for a slip of the
    object in the hand during the motion."""

    def __post_init__(self) -> None:
        if self.outcome not in MOVE_OUTCOMES:
            raise ConfigError(
                f"GuardedMove.outcome must be one of {MOVE_OUTCOMES}, got {self.outcome!r}"
            )
        object.__setattr__(self, "start_m", as_array(self.start_m, (3,), "GuardedMove.start_m"))
        object.__setattr__(self, "end_m", as_array(self.end_m, (3,), "GuardedMove.end_m"))
        if self.outcome == "contact":
            if self.normal is None:
                raise ShapeError("a contact GuardedMove needs a normal")
            object.__setattr__(
                self, "normal", as_unit_vectors(self.normal, (3,), "GuardedMove.normal")
            )
        elif self.normal is not None:
            raise ShapeError("a free GuardedMove has no normal")

    @property
    def contact(self) -> bool:
        """True when the move ended in contact."""
        return self.outcome == "contact"

    @property
    def travelled_m(self) -> float:
        """Distance travelled, m."""
        return float(np.linalg.norm(self.end_m - self.start_m))


@dataclass(frozen=True)
class PushResult:
    """The settled state after a force-controlled push of the second hand."""

    point_m: Array
    """Where EE2 touches the object after settling (3,), EE1 frame, m (it may differ from the
    commanded point when the hand slid along the surface)."""
    force_n: float
    """Magnitude of the push force reached, N (below the command when the hand lost
    contact or slid)."""
    in_contact: bool
    """False when the hand found no surface at the point (it then stopped at the guarded
    distance limit)."""
    slid: bool = False
    """True when the push direction lay outside the support's friction cone and the hand
    slid along the surface (``point_m`` is then where it came to rest)."""
    wrenches: WrenchStream | None = None
    """Both wrist sensors' readings during the push (approach, push, settling), when the
    driver records them (None otherwise): watched for slips during the motion."""


@runtime_checkable
class RobotClock(Protocol):
    """A driver that also tells its own clock (optional beside :class:`Robot`).

    With it the behaviour's clock (event times, the trial's time cap) follows the robot's
    through motions that return no readings (a driver that records none during its motions);
    without it the clock advances with the readings' sample times only.
    """

    @property
    def time_s(self) -> float:
        """The robot's clock now, s (the readings' time base)."""
        ...


@runtime_checkable
class Robot(Protocol):
    """A dual-arm robot holding an object in EE1 (see the module doc for frames and signs).

    All motions block until the robot has settled (wrenches quasi-static); reading
    wrenches takes the time asked for. A motion that cannot be done raises a
    :class:`heftkit.errors.RobotError` child and leaves the robot settled where it was:
    :class:`~heftkit.errors.ReachLimitError` (reach or joint limits),
    :class:`~heftkit.errors.CollisionError` (a motion starting in or running into the
    object or the other arm, other than the guarded contact sought),
    :class:`~heftkit.errors.ForceLimitError` (a commanded force above the hand's limit).
    """

    @property
    def limits(self) -> RobotLimits:
        """The robot's force, motion and sensing limits and the world's gravity."""
        ...

    def read_wrenches(self, duration_s: float) -> WrenchStream:
        """Both wrist sensors' readings over the next ``duration_s`` s (blocking)."""
        ...

    def T_world_ee1(self) -> Transform:
        """The holding hand's sensor pose in the world, now."""
        ...

    def turn_wrist(self, rotvec_ee1_rad: ArrayLike) -> WrenchStream | None:
        """Turn the holding wrist by a relative rotation (rotation vector (3,) in EE1, rad,
        about EE1's origin) and block until settled. Raises ReachLimitError at a joint or
        reach limit, InvalidValueError beyond ``limits.max_wrist_turn_rad``. May return
        both wrist sensors' readings during the turn, each with the sensor's orientation
        at that sample (None when the driver records none)."""
        ...

    def reachable(self, points_ee1_m: ArrayLike) -> NDArray[np.bool_]:
        """Mask (k,) of the points (k, 3) (EE1 frame, m) the second hand can reach now,
        with its clearance from the holding hand."""
        ...

    def guarded_move(
        self,
        start_ee1_m: ArrayLike,
        direction_ee1: ArrayLike,
        max_distance_m: float,
        contact_force_n: float,
    ) -> GuardedMove:
        """Move the second hand to ``start_ee1_m`` (3,), then straight along the unit
        ``direction_ee1`` (3,) until the contact force exceeds ``contact_force_n`` or
        ``max_distance_m`` has been travelled; the hand stays there. Raises CollisionError
        when the start lies inside the object (never a free path), ReachLimitError when
        the start or path is out of reach."""
        ...

    def push(self, point_ee1_m: ArrayLike, direction_ee1: ArrayLike, force_n: float) -> PushResult:
        """Push the second hand at ``point_ee1_m`` (3,) along the unit ``direction_ee1`` (3,)
        (into the object) with a force of ``force_n`` N under force control, and block
        until settled. The hand approaches from outside along ``direction_ee1``. Raises
        ForceLimitError above ``limits.ee2_max_force_n``, ReachLimitError out of reach."""
        ...

    def retract(self) -> WrenchStream | None:
        """Take the second hand off the object to a clear pose (blocking). May return both
        wrist sensors' readings during the motion (None when the driver records none)."""
        ...


def check_duration(duration_s: float) -> float:
    """``duration_s`` as a float, finite and > 0 (for drivers' ``read_wrenches``)."""
    check_positive(duration_s, "duration_s")
    return float(duration_s)


def concat_streams(streams: list[WrenchStream | None]) -> WrenchStream | None:
    """The streams of one motion's segments as one, in order (for drivers that record a
    motion in parts); None and empty segments are skipped, None when none holds a sample."""
    parts = [s for s in streams if s is not None and len(s.t_s)]
    if not parts:
        return None
    if len(parts) == 1:
        return parts[0]

    def side(name: str) -> SensorStream:
        sensors = [getattr(p, name) for p in parts]
        return SensorStream(
            np.vstack([x.force_n for x in sensors]),
            np.vstack([x.torque_nm for x in sensors]),
            np.vstack([x.quat_world_sensor_wxyz for x in sensors]),
        )

    return WrenchStream(np.concatenate([p.t_s for p in parts]), side("ee1"), side("ee2"))
