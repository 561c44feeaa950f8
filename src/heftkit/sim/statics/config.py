"""Configuration of the statics robot: grip, sensors, slip injection, motion and limits.

Every field has a unit and a default; instances validate at construction and raise
:class:`heftkit.errors.ConfigError` naming the field and value.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from heftkit._validation import check_positive_fields
from heftkit.errors import ConfigError
from heftkit.sim.logs import KickConfig, SensorNoise
from heftkit.sim.statics.reach import ReachModel

__all__ = ["GripConfig", "SlipInjection", "StaticsConfig", "WristSensorConfig"]


@dataclass(frozen=True)
class GripConfig:
    """The holding hand's friction-limited grasp.

    The grasp holds a load wrench (f, τ) on the sensor while
    ``(‖f‖ / max_force_n)² + (‖τ‖ / max_torque_nm)² ≤ 1`` (an elliptic limit surface). Past
    it the object rotates in the hand about the grasp point, in the sense of the load torque,
    until the load is back on the limit (a new equilibrium); when no rotation brings it back
    (the force alone is too large) the object drops.
    """

    max_force_n: float = 500.0
    """Largest force the grasp holds with no torque, N (default 500)."""
    max_torque_nm: float = 60.0
    """Largest torque the grasp holds with no force, N·m (default 60)."""
    slip_rate_rad_s: float = 0.6
    """Angular speed of the object creeping in the hand once the grip gives, rad/s
    (default 0.6)."""
    step_rad: float = np.deg2rad(0.5)
    """Rotation step of the search for the new equilibrium, rad (default 0.5°)."""
    max_slip_rad: float = np.pi / 2
    """Largest rotation searched before the object is called dropped, rad (default π/2)."""

    def __post_init__(self) -> None:
        check_positive_fields(self, "max_force_n", "max_torque_nm", "slip_rate_rad_s", "step_rad")
        check_positive_fields(self, "max_slip_rad")


@dataclass(frozen=True)
class SlipInjection:
    """An in-hand slip injected at a given time (to score the behaviour's slip detection)."""

    t_s: float
    """Robot-clock time the slip starts, s (it starts when the clock passes it)."""
    angle_rad: float = 0.2
    """Total rotation of the object in the hand, rad (default 0.2)."""
    rate_rad_s: float = 0.6
    """Angular speed of the slip, rad/s (default 0.6)."""
    axis_ee1: tuple[float, float, float] | None = None
    """Rotation axis in EE1 (unit, normalised here); None: the axis that swings the COM
    toward gravity (the way a real grasp gives)."""

    def __post_init__(self) -> None:
        check_positive_fields(self, "t_s", allow_zero=True)
        check_positive_fields(self, "angle_rad", "rate_rad_s")
        if self.axis_ee1 is not None:
            a = np.asarray(self.axis_ee1, dtype=float)
            if a.shape != (3,) or not np.isfinite(a).all() or np.linalg.norm(a) == 0:
                raise ConfigError(
                    f"SlipInjection.axis_ee1 must be a non-zero 3-vector, got {self.axis_ee1!r}"
                )


@dataclass(frozen=True)
class WristSensorConfig:
    """One wrist F/T sensor: white noise per axis, bias, slow drift, spikes, dropped rows.

    The white noise, spikes and dropped rows are :class:`heftkit.sim.logs.SensorNoise`
    (the same model as the wrist-log simulator); per-axis scales on top of it make Fz
    noisier than Fx/Fy, as on real strain-gauge sensors.
    """

    noise: SensorNoise = field(
        default_factory=lambda: SensorNoise(force_std_n=0.15, torque_std_nm=0.01)
    )
    """White noise std (x/y force and torque axes), spike and NaN-row rates."""
    axis_scale: tuple[float, float, float, float, float, float] = (1.0, 1.0, 2.5, 1.0, 1.0, 1.5)
    """Noise std multipliers for (fx, fy, fz, τx, τy, τz) (default Fz 2.5x, τz 1.5x)."""
    force_bias_max_n: float = 2.0
    """Each force bias component is drawn uniformly in ± this, N (default 2)."""
    torque_bias_max_nm: float = 0.2
    """Each torque bias component is drawn uniformly in ± this, N·m (default 0.2)."""
    force_drift_max_n_s: float = 0.005
    """Each force component drifts linearly at a rate drawn uniformly in ± this, N/s
    (default 0.005: 0.3 N a minute, thermal drift)."""
    torque_drift_max_nm_s: float = 0.0005
    """Each torque component's drift rate bound, N·m/s (default 0.0005)."""

    def __post_init__(self) -> None:
        if len(self.axis_scale) != 6 or not all(np.isfinite(s) and s > 0 for s in self.axis_scale):
            raise ConfigError(
                f"WristSensorConfig.axis_scale must be 6 positive numbers, got {self.axis_scale!r}"
            )
        check_positive_fields(
            self,
            "force_bias_max_n",
            "torque_bias_max_nm",
            "force_drift_max_n_s",
            "torque_drift_max_nm_s",
            allow_zero=True,
        )

    @property
    def std(self) -> NDArray[np.float64]:
        """Per-axis white-noise std (6,) for (f, τ), N and N·m."""
        base = np.array([self.noise.force_std_n] * 3 + [self.noise.torque_std_nm] * 3)
        out: NDArray[np.float64] = base * np.asarray(self.axis_scale, dtype=float)
        return out


@dataclass(frozen=True)
class StaticsConfig:
    """The statics robot: limits, motion speeds, sensors, grip, slips and kicks."""

    reach: ReachModel = field(default_factory=ReachModel.robosimian)
    """Reach model of both arms (world frame)."""
    ee1_lift_world_m: tuple[float, float, float] = (0.55, -0.1, 0.0)
    """Where the holding hand (EE1's origin) holds the object at lift, world frame, m. The
    object is upright, turned about the vertical so that it extends forward from the hand."""
    ee2_home_world_m: tuple[float, float, float] = (0.2, 0.65, 0.0)
    """The second hand's clear (retracted) position, world frame, m."""
    gravity_world_mps2: tuple[float, float, float] = (0.0, 0.0, -9.81)
    """Gravity in the world, m/s²."""
    sample_rate_hz: float = 100.0
    """Wrench stream rate, Hz (default 100)."""
    ee1_max_force_n: float = 400.0
    """Holding hand's force limit reported in RobotLimits, N (default 400)."""
    ee1_max_torque_nm: float = 80.0
    """Holding hand's torque limit reported in RobotLimits, N·m (default 80)."""
    ee2_max_force_n: float = 150.0
    """Largest push force of the second hand, N (default 150)."""
    ee2_max_torque_nm: float = 40.0
    """Second hand's torque limit, N·m (default 40)."""
    max_wrist_turn_rad: float = 0.7
    """Largest single relative wrist turn, rad (default 0.7)."""
    max_wrist_tilt_rad: float = np.deg2rad(75.0)
    """Joint limit: largest total rotation of the wrist from its pose at lift, rad
    (default 75°); a turn past it raises ReachLimitError."""
    max_guarded_distance_m: float = 0.6
    """Longest guarded move, m (default 0.6)."""
    min_contact_force_n: float = 2.0
    """Smallest detectable contact-force threshold, N (default 2)."""
    wrist_speed_rad_s: float = 0.5
    """Wrist turning speed, rad/s (default 0.5)."""
    settle_s: float = 0.3
    """Time a motion waits after it stops before returning, s (default 0.3)."""
    settle_tau_s: float = 0.15
    """Decay time of the wobble after a wrist turn, s (default 0.15)."""
    settle_share: float = 0.03
    """Wobble amplitude after a wrist turn as a share of the object's weight (default 0.03)."""
    settle_hz: float = 3.0
    """Wobble frequency after a wrist turn, Hz (default 3)."""
    hand_speed_m_s: float = 0.25
    """Second hand's transit speed, m/s (default 0.25)."""
    guarded_speed_m_s: float = 0.05
    """Second hand's speed during a guarded move, m/s (default 0.05)."""
    push_approach_m: float = 0.05
    """A push approaches from this far outside the point along its direction, m."""
    support_friction: float = 0.5
    """Coulomb friction coefficient between the second hand and the object (default 0.5)."""
    slide_m: float = 0.03
    """How far the hand slides along the surface when a push leaves the friction cone, m."""
    ee2_tool_length_m: float = 0.1
    """Distance from the second hand's sensor origin to its fingertip along its z, m."""
    contact_point_noise_m: float = 0.001
    """Std of the measured contact point per axis, m (default 1 mm)."""
    contact_normal_noise_rad: float = 0.03
    """Std of the measured contact normal's direction, rad (default 0.03)."""
    grip: GripConfig = field(default_factory=GripConfig)
    """The holding hand's grip limit."""
    ee1_sensor: WristSensorConfig = field(default_factory=WristSensorConfig)
    """The holding hand's F/T sensor."""
    ee2_sensor: WristSensorConfig = field(default_factory=WristSensorConfig)
    """The second hand's F/T sensor."""
    slips: tuple[SlipInjection, ...] = ()
    """Injected slips (in time order)."""
    kicks: KickConfig = field(default_factory=KickConfig)
    """External kicks on the object (``n_kicks`` of them, at times drawn uniformly in
    ``(1 s, kick_window_s)``; shape of each from the wrist-log simulator's model)."""
    kick_window_s: float = 30.0
    """Kicks fall in the first this-many seconds of robot time, s."""

    def __post_init__(self) -> None:
        check_positive_fields(
            self,
            "sample_rate_hz",
            "ee1_max_force_n",
            "ee1_max_torque_nm",
            "ee2_max_force_n",
            "ee2_max_torque_nm",
            "max_wrist_turn_rad",
            "max_wrist_tilt_rad",
            "max_guarded_distance_m",
            "min_contact_force_n",
            "wrist_speed_rad_s",
            "settle_tau_s",
            "settle_hz",
            "hand_speed_m_s",
            "guarded_speed_m_s",
            "push_approach_m",
            "ee2_tool_length_m",
            "kick_window_s",
        )
        check_positive_fields(
            self,
            "settle_s",
            "settle_share",
            "support_friction",
            "slide_m",
            "contact_point_noise_m",
            "contact_normal_noise_rad",
            allow_zero=True,
        )
        for name in ("ee1_lift_world_m", "ee2_home_world_m", "gravity_world_mps2"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (3,) or not np.isfinite(v).all():
                raise ConfigError(f"StaticsConfig.{name} must be 3 finite numbers, got {v!r}")
        if not np.linalg.norm(self.gravity_world_mps2) > 0:
            raise ConfigError("StaticsConfig.gravity_world_mps2 must be non-zero")
        times = [s.t_s for s in self.slips]
        if times != sorted(times):
            raise ConfigError(f"StaticsConfig.slips must be in time order, got times {times}")
