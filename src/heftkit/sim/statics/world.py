"""The statics world under a :class:`~heftkit.sim.statics.robot.StaticsRobot`: the held
object's slips (injected ones as the clock passes them, grip slips when a load passes the
grip limit, the drop), the loads it and the second hand's push put on both wrist sensors,
and the sensors' samples of them on the robot's clock.

The object hangs rigidly from EE1 (until the grip gives); the load on EE1 is the gravity
wrench plus what EE2 pushes, about EE1's origin, plus the disturbances; EE2 reads the
push's reaction. :class:`_StaticsWorld` holds the methods; the robot sets up the state
they read (declared here) and moves its hands.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit.behaviour.robot import SensorStream, WrenchStream
from heftkit.sim.objects import SimObject
from heftkit.sim.statics.config import SlipInjection, StaticsConfig
from heftkit.sim.statics.disturbance import Disturbances
from heftkit.sim.statics.grip import LoadFn, settle_rotation
from heftkit.sim.statics.sensor import SensorState
from heftkit.sim.statics.slip import SlipEvent, injected_slip
from heftkit.spatial import Transform

__all__: list[str] = []

Array = NDArray[np.float64]

#: Rounding allowance when counting the samples that fall in a motion (in samples).
_CLOCK_EPS = 1e-9


@dataclass
class _Push:
    point_object_m: Array
    """Contact point (3,) in the object frame (it moves with the object), m."""
    force_world_n: Array
    """Force (3,) of the hand on the object in the world (held by force control), N."""


class _StaticsWorld:
    """The held object's statics over time (module docstring), a base of
    :class:`~heftkit.sim.statics.robot.StaticsRobot`, which sets up the state below."""

    config: StaticsConfig
    object: SimObject
    dropped: bool
    _t: float
    _slips: list[SlipEvent]
    _pending: list[SlipInjection]
    _mass_kg: float
    _g_world: Array
    _T_ee1_object_lift: Transform
    _R_world_ee1: Rotation
    _R_world_ee2: Rotation
    _push: _Push | None
    _ee1: SensorState
    _ee2: SensorState
    _disturbances: Disturbances

    if TYPE_CHECKING:

        def T_ee1_object(self, t_s: float | None = None) -> Transform:
            """The object's true pose in EE1 at ``t_s`` (the robot's)."""
            ...

    def _slip_rotation(self, t: Array) -> Rotation:
        R = Rotation.from_rotvec(np.zeros((len(t), 3)))
        for slip in self._slips:
            R = slip.rotations(t) * R
        return R

    def _T_now(self) -> Transform:
        return self.T_ee1_object()

    def _sample(self, n: int, path: Rotation | None = None) -> WrenchStream:
        """Both sensors' next ``n`` samples on the stream's clock (the state as it is now;
        ``path``: EE1's orientation (n) at each sample, while the wrist turns)."""
        rate = self.config.sample_rate_hz
        t: Array = self._t + (np.arange(n, dtype=float) + 1.0) / rate
        self._advance(float(t[-1]))
        w1, w2 = self._loads(t, path)
        y1 = self._ee1.measure(t, w1)
        y2 = self._ee2.measure(t, w2)
        q1 = (
            np.tile(self._R_world_ee1.as_quat(scalar_first=True), (n, 1))
            if path is None
            else path.as_quat(scalar_first=True)
        )
        q2 = np.tile(self._R_world_ee2.as_quat(scalar_first=True), (n, 1))
        return WrenchStream(
            t, SensorStream(y1[:, :3], y1[:, 3:], q1), SensorStream(y2[:, :3], y2[:, 3:], q2)
        )

    def _record(self, t_end_s: float) -> WrenchStream | None:
        """The samples a motion that lasts until ``t_end_s`` produces while the state stays
        as it is now (None when none falls in it); the clock ends at ``t_end_s``."""
        n = int(np.floor((t_end_s - self._t) * self.config.sample_rate_hz + _CLOCK_EPS))
        stream = self._sample(n) if n > 0 else None
        self._advance(max(t_end_s, self._t))
        return stream

    def _load_fn(self) -> LoadFn:
        """The EE1 load now as a function of a further turn of the object in the hand."""
        T = self._T_now()
        com = T.apply(self.object.com_m)
        g = self._R_world_ee1.inv().apply(self._g_world)
        f_g = self._mass_kg * g
        push = self._push
        if push is None:
            p2, f2 = np.zeros(3), np.zeros(3)
        else:
            p2 = T.apply(push.point_object_m)
            f2 = self._R_world_ee1.inv().apply(push.force_world_n)

        def load(R: Rotation) -> tuple[Array, Array]:
            f = f_g + f2
            tau = np.cross(R.apply(com), f_g) + np.cross(R.apply(p2), f2)
            return f, tau

        return load

    def _check_grip(self) -> None:
        """Start a grip slip now when the load passed the grip limit (or drop the object)."""
        if self.dropped:
            return
        R = settle_rotation(self._load_fn(), self.config.grip)
        if R is None:
            self._drop()
            return
        angle = float(R.magnitude())
        if angle > 0:
            axis = R.as_rotvec() / angle
            rate = self.config.grip.slip_rate_rad_s
            self._slips.append(SlipEvent(self._t, angle, axis, rate, "grip"))

    def _drop(self) -> None:
        self.dropped = True
        self._mass_kg = 0.0
        self._push = None

    def _advance(self, t_new: float) -> None:
        """Move the clock to ``t_new``, starting the injected slips it passes."""
        while self._pending and self._pending[0].t_s <= t_new:
            inj = self._pending.pop(0)
            t0 = max(inj.t_s, self._t)
            if self.dropped:
                continue
            com = self.T_ee1_object(t0).apply(self.object.com_m)
            g = self._R_world_ee1.inv().apply(self._g_world)
            self._slips.append(injected_slip(inj, t0, com, g))
        self._t = t_new

    def _loads(self, t: Array, path: Rotation | None = None) -> tuple[Array, Array]:
        """True loads (n, 6) on the EE1 and EE2 sensors at the times (n,), own frames
        (``path``: EE1's orientation (n) at each sample; else the present one)."""
        n = len(t)
        S = self._slip_rotation(t)
        T0 = self._T_ee1_object_lift
        com = S.apply(T0.apply(self.object.com_m))
        R1 = self._R_world_ee1.inv() if path is None else path.inv()
        g = R1.apply(self._g_world)
        f1 = np.broadcast_to(self._mass_kg * g, (n, 3)).copy()
        tau1 = np.cross(com, f1)
        w2 = np.zeros((n, 6))
        if self._push is not None:
            push = self._push
            p2 = S.apply(T0.apply(push.point_object_m))
            f2 = self._R_world_ee1.inv().apply(push.force_world_n)
            f1 = f1 + f2
            tau1 = tau1 + np.cross(p2, f2)
            # EE2 feels the reaction of the object at its fingertip, about its own sensor
            # origin ``ee2_tool_length_m`` behind the tip along its z (it follows the contact).
            R2 = self._R_world_ee2.inv()
            lever = np.array([0.0, 0.0, self.config.ee2_tool_length_m])
            w2[:, :3] = R2.apply(-push.force_world_n)
            w2[:, 3:] = np.cross(lever, R2.apply(-push.force_world_n))
        if not self.dropped:
            weight = self._mass_kg * float(np.linalg.norm(self._g_world))
            f_extra, tau_extra = self._disturbances.loads(t, com, R1, S, T0, weight)
            f1 = f1 + f_extra
            tau1 = tau1 + tau_extra
        return np.hstack([f1, tau1]), w2
