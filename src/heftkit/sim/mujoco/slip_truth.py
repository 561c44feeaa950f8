"""The MuJoCo robot's ground truth of slips in the holding hand: injected slips (the grip
weakened for a while, then back) and grip slips (the object moved in the hand with the
full grip), recorded as :class:`~heftkit.sim.statics.slip.SlipEvent` s and, past the
tolerance, raised as :class:`GraspSlipError`.

:class:`SlipTruth` is checked by :class:`~heftkit.sim.mujoco.robot.MujocoRobot` at every
sample it reads and by its motions at every tick (``Motion.watch_slip``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from heftkit._validation import check_positive
from heftkit.errors import ConfigError, RobotError
from heftkit.sim.mujoco.config import MujocoConfig
from heftkit.sim.mujoco.motion import Motion
from heftkit.sim.objects import SimObject
from heftkit.sim.statics.slip import SlipEvent
from heftkit.spatial import Transform

__all__ = [
    "INJECTED_SLIP_ANGLE_RAD",
    "INJECTED_SLIP_DISPLACEMENT_M",
    "INJECTED_SLIP_GRIP_SHARE",
    "INJECTED_SLIP_LEVER_M",
    "INJECTED_SLIP_MAX_S",
    "GraspSlipError",
    "SlipTruth",
]

Array = NDArray[np.float64]

#: Defaults of an injected slip (:meth:`SlipTruth.inject`): share of the grip force
#: and pad friction left while it lasts; it ends when the object has turned this far in the
#: hand (rad, the statics simulator's default injected slip), its COM has moved this far (m)
#: or this long has passed (s), and the full grip comes back.
INJECTED_SLIP_GRIP_SHARE = 0.1
#: While an injected slip lasts, a torque about the jaw axis of the object's weight times
#: this lever (m) turns it in the weakened grip (a weight near the grasp alone would not),
#: in the sense that swings its COM down.
INJECTED_SLIP_LEVER_M = 0.3
INJECTED_SLIP_ANGLE_RAD = 0.2
INJECTED_SLIP_DISPLACEMENT_M = 0.03
INJECTED_SLIP_MAX_S = 1.0
#: After an injected slip the full grip catches the object; the slip watch measures from
#: where it is this long after the grip came back, s.
_INJECTED_SLIP_CATCH_S = 0.3
#: Smallest rotation rate recorded for a slip event, rad/s (a pure slide has none).
_MIN_SLIP_RATE_RAD_S = 1e-6


@dataclass
class _Injection:
    """A pending or running injected slip."""

    t_s: float
    grip_share: float
    angle_rad: float
    displacement_m: float
    max_s: float
    start_s: float | None = None
    T_ref: Transform | None = None
    caught_s: float | None = None


class GraspSlipError(RobotError):
    """The object moved in the holding hand (slip or in-hand rotation) beyond the tolerance."""


class SlipTruth:
    """Injected slips and grip slips of the object held by ``motion``'s EE1 hand.

    Parameters
    ----------
    obj
        The held object (its mass and COM, for the injected slip's torque).
    motion
        The robot's motion layer (its engine, the object's place in the hand).
    config
        The robot's settings (grip force, pad friction, slip tolerances).
    raise_on_slip
        Raise :class:`GraspSlipError` when the object moves in the hand beyond the
        tolerance; otherwise the slip only shows in the events and the wrenches.
    """

    def __init__(
        self, obj: SimObject, motion: Motion, config: MujocoConfig, *, raise_on_slip: bool
    ) -> None:
        self.obj = obj
        self.motion = motion
        self.cfg = config
        self.raise_on_slip = raise_on_slip
        self._slips: list[SlipEvent] = []
        self._injection: _Injection | None = None
        self._grip_slip_open = False

    @property
    def time_s(self) -> float:
        """Simulated time, s."""
        return float(self.motion.engine.data.time)

    def T_world_ee1(self) -> Transform:
        """The EE1 sensor pose in the world, now."""
        return self.motion.engine.site_pose("a1_")

    def inject(
        self,
        t_s: float,
        *,
        grip_share: float = INJECTED_SLIP_GRIP_SHARE,
        angle_rad: float = INJECTED_SLIP_ANGLE_RAD,
        displacement_m: float = INJECTED_SLIP_DISPLACEMENT_M,
        max_duration_s: float = INJECTED_SLIP_MAX_S,
    ) -> None:
        """Make the object really slip in the hand once the clock passes ``t_s`` (s): the
        grip force and pad friction drop to ``grip_share`` until the object has turned
        ``angle_rad`` (rad) in the hand, or its COM has moved ``displacement_m`` (m), or
        ``max_duration_s`` (s) has passed; then the full grip comes back and the object
        is held where it went. The slip is a ground-truth event (:attr:`slip_events`,
        cause ``"injected"``), not a :class:`GraspSlipError`; the slip watch measures
        from where the object came to rest."""
        check_positive(t_s, "t_s", allow_zero=True)
        for name, v in (
            ("angle_rad", angle_rad),
            ("displacement_m", displacement_m),
            ("max_duration_s", max_duration_s),
        ):
            check_positive(v, name)
        if not 0 < grip_share <= 1:
            raise ConfigError(f"grip_share must be in (0, 1], got {grip_share}")
        self._injection = _Injection(t_s, grip_share, angle_rad, displacement_m, max_duration_s)

    @property
    def events(self) -> tuple[SlipEvent, ...]:
        """Every ground-truth slip so far, in time order: injected ones, and grip slips
        (the object's COM more than ``MujocoConfig.slip_truth_m`` from its place in the
        hand with the full grip, seen outside a joint-space move: the grip yields and
        springs back during one; each counted once until an injected slip resets the
        reference)."""
        return tuple(self._slips)

    def weaken_grip(self, share: float) -> None:
        """Scale the grip force and the pads' friction by ``share`` in (0, 1] (to force a
        slip: the object then really slides or turns in the hand; 1 restores the grip)."""
        if not 0 < share <= 1:
            raise ConfigError(f"grip share must be in (0, 1], got {share}")
        eng = self.motion.engine
        pads = sorted(eng.pad_geoms)
        c = self.cfg  # sliding, torsional and rolling friction alike
        base = (c.pad_friction, c.pad_torsional_friction_m, c.pad_rolling_friction_m)
        eng.model.geom_friction[pads] = share * np.array(base)
        self.motion.grip_n = share * self.cfg.grip_force_n
        eng.set_grip(self.motion.grip_n)

    def _event(self, start_s: float, rotvec: Array, cause: str) -> SlipEvent:
        angle = float(np.linalg.norm(rotvec))
        axis = rotvec / angle if angle > 0 else np.array([1.0, 0.0, 0.0])
        rate = max(angle / max(self.time_s - start_s, self.cfg.timestep_s), _MIN_SLIP_RATE_RAD_S)
        return SlipEvent(start_s, angle, axis, rate, cause)  # type: ignore[arg-type]

    def _slip_torque_world(self) -> Array:
        """The injected slip's torque (3,) (world, N·m): about the jaw axis (EE1 x), the
        weight times :data:`INJECTED_SLIP_LEVER_M`, swinging the COM down."""
        eng = self.motion.engine
        T = self.T_world_ee1()
        jaw = T.rotation.apply([1.0, 0.0, 0.0])
        com = eng.object_pose().apply(self.obj.com_m[None])[0] - T.translation_m
        sense = float(np.cross(com, eng.gravity) @ jaw)
        weight = self.obj.mass_kg * float(np.linalg.norm(eng.gravity))
        out: Array = (1.0 if sense >= 0 else -1.0) * weight * INJECTED_SLIP_LEVER_M * jaw
        return out

    def _run_injection(self, inj: _Injection) -> None:
        motion = self.motion
        if inj.start_s is None:
            if self.time_s >= inj.t_s:
                inj.start_s, inj.T_ref = self.time_s, motion.T_sensor_object()
                self.weaken_grip(inj.grip_share)
                motion.engine.set_object_torque(self._slip_torque_world())
            return
        assert inj.T_ref is not None
        moved, rotvec = motion.in_hand_change(inj.T_ref)
        if inj.caught_s is None:
            if (
                float(np.linalg.norm(rotvec)) >= inj.angle_rad
                or moved >= inj.displacement_m
                or self.time_s - inj.start_s >= inj.max_s
            ):
                self.weaken_grip(1.0)
                motion.engine.set_object_torque(np.zeros(3))
                inj.caught_s = self.time_s
                self._slips.append(self._event(inj.start_s, rotvec, "injected"))
        elif self.time_s - inj.caught_s >= _INJECTED_SLIP_CATCH_S:
            self._injection = None
            self._grip_slip_open = False
            motion.rebase_slip()

    def check(self) -> None:
        inj = self._injection
        if inj is not None:
            self._run_injection(inj)
            if inj.start_s is not None:
                return  # the injected slip is running: not a grip failure
        # the displacement alone at every tick; the rotation only for an event
        s = self.motion.slip_moved_m()
        if s > self.cfg.slip_truth_m and not self._grip_slip_open and not self.motion.moving:
            self._grip_slip_open = True
            self._slips.append(self._event(self.time_s, self.motion.slip_change()[1], "grip"))
        moving = self.motion.moving
        tolerance = self.cfg.moving_slip_tolerance_m if moving else self.cfg.slip_tolerance_m
        if self.raise_on_slip and s > tolerance:
            if not self._grip_slip_open:  # past the tolerance it is a slip, moving or not
                self._grip_slip_open = True
                self._slips.append(self._event(self.time_s, self.motion.slip_change()[1], "grip"))
            raise GraspSlipError(
                f"slip: the object moved {1000 * s:.1f} mm in the holding hand at "
                f"t = {self.time_s:.2f} s (grip {self.motion.grip_n:.0f} N per jaw, "
                f"EE1 load {np.linalg.norm(self.motion.engine.wrench('a1_')[1]):.1f} N·m)"
            )
