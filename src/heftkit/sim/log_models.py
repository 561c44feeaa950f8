"""What a simulated wrist F/T log is made of: the true payload, the pose schedule and the
sensor's error models (white noise, kicks, and the real sensors' errors of issue 11), with the
truth a simulated log carries. :mod:`heftkit.sim.logs` turns them into a log.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from heftkit._validation import as_array, check_positive
from heftkit.errors import ConfigError

__all__ = [
    "KickConfig",
    "LogTruth",
    "PayloadSwap",
    "PayloadTruth",
    "PoseSchedule",
    "SensorErrors",
    "SensorNoise",
    "combined_payload",
]


@dataclass(frozen=True)
class PayloadTruth:
    """The true payload and sensor offsets, sensor frame."""

    mass_kg: float
    """Mass, kg."""
    com_m: NDArray[np.float64]
    """Centre of mass (3,), m."""
    inertia_kg_m2: NDArray[np.float64] = field(default_factory=lambda: np.diag([0.3, 0.3, 0.3]))
    """Inertia about the COM (3, 3), kg·m²."""
    force_bias_n: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    """Force offset (3,), N."""
    torque_bias_nm: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    """Torque offset (3,), N·m."""

    def __post_init__(self) -> None:
        check_positive(self.mass_kg, "mass_kg")
        object.__setattr__(self, "com_m", as_array(self.com_m, (3,), "com_m"))
        object.__setattr__(
            self, "inertia_kg_m2", as_array(self.inertia_kg_m2, (3, 3), "inertia_kg_m2")
        )
        object.__setattr__(self, "force_bias_n", as_array(self.force_bias_n, (3,), "force_bias_n"))
        object.__setattr__(
            self, "torque_bias_nm", as_array(self.torque_bias_nm, (3,), "torque_bias_nm")
        )


@dataclass(frozen=True)
class PoseSchedule:
    """Dwell poses and the wrist motion between them."""

    n_poses: int = 6
    """Number of dwell poses, the untilted start pose included."""
    tilt_deg: float = 35.0
    """Tilt of the other poses from the start pose, deg, about horizontal axes spread evenly
    in azimuth."""
    dwell_s: float = 3.0
    """Time at each pose, s."""
    move_s: float = 2.0
    """Duration of each move between poses (minimum-jerk), s."""
    rate_hz: float = 100.0
    """Sample rate, Hz."""
    start_quat_wxyz: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    """Orientation of the sensor in the world at the start pose, (w, x, y, z)."""

    def __post_init__(self) -> None:
        if self.n_poses < 1:
            raise ConfigError(f"PoseSchedule.n_poses must be >= 1, got {self.n_poses}")
        for name in ("dwell_s", "move_s", "rate_hz"):
            check_positive(getattr(self, name), f"PoseSchedule.{name}")
        if not 0 <= self.tilt_deg <= 90:
            raise ConfigError(f"PoseSchedule.tilt_deg must be in [0, 90], got {self.tilt_deg}")


@dataclass(frozen=True)
class SensorNoise:
    """Sensor imperfections."""

    force_std_n: float = 0.3
    """White force noise per axis, N."""
    torque_std_nm: float = 0.02
    """White torque noise per axis, N·m."""
    spike_rate: float = 0.0
    """Share of samples with a garbage value on one channel."""
    spike_magnitude_n: float = 200.0
    """Scale of garbage values, N (N·m on torque channels)."""
    nan_rate: float = 0.0
    """Share of rows dropped to NaN."""
    force_axis_scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    """Per-axis multipliers of ``force_std_n`` (x, y, z): strain-gauge sensors often have Fz
    noise several times Fx/Fy (e.g. ``(1, 1, 6)``). Default: the same on every axis."""
    torque_axis_scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    """Per-axis multipliers of ``torque_std_nm`` (x, y, z). Default: the same on every axis."""

    def __post_init__(self) -> None:
        for name in ("force_std_n", "torque_std_nm", "spike_magnitude_n"):
            check_positive(getattr(self, name), f"SensorNoise.{name}", allow_zero=True)
        for name in ("force_axis_scale", "torque_axis_scale"):
            scale = getattr(self, name)
            if len(scale) != 3 or not all(np.isfinite(v) and v > 0 for v in scale):
                raise ConfigError(f"SensorNoise.{name} must be 3 positive numbers, got {scale}")
        for name in ("spike_rate", "nan_rate"):
            if not 0 <= getattr(self, name) < 1:
                raise ConfigError(
                    f"SensorNoise.{name} must be in [0, 1), got {getattr(self, name)}"
                )


@dataclass(frozen=True)
class KickConfig:
    """External disturbances during dwells."""

    n_kicks: int = 0
    """Number of kicks, placed in random dwells."""
    force_range_n: tuple[float, float] = (20.0, 60.0)
    """Peak kick force range, N."""
    duration_s: float = 0.2
    """Duration of the force pulse (sin² profile), s."""
    wobble_s: float = 0.4
    """Decay time of the object's wobble after the kick, s."""
    wobble_hz: float = 4.0
    """Frequency of the wobble, Hz."""
    wobble_share: float = 0.05
    """Wobble amplitude as a share of the kick's peak force and moment."""
    lever_m: float = 0.3
    """Kicks hit within this distance of the COM, m."""

    def __post_init__(self) -> None:
        if self.n_kicks < 0:
            raise ConfigError(f"KickConfig.n_kicks must be >= 0, got {self.n_kicks}")
        lo, hi = self.force_range_n
        if not 0 <= lo <= hi:
            raise ConfigError(
                f"KickConfig.force_range_n must satisfy 0 <= lo <= hi, got {self.force_range_n}"
            )
        for name in ("duration_s", "wobble_s", "wobble_hz", "lever_m"):
            check_positive(getattr(self, name), f"KickConfig.{name}")


@dataclass(frozen=True)
class SensorErrors:
    """Systematic errors of a real robot's sensing, all off by default."""

    orientation_error_std_deg: float = 0.0
    """Std of each axis of a random rotation error of the reported orientation, one per
    dwell (kinematic calibration), deg; interpolated across the moves. Default 0."""
    force_bias_drift_n: float = 0.0
    """The force bias drifts linearly over the log by a vector of this length in a random
    direction, N. Default 0."""
    torque_bias_drift_nm: float = 0.0
    """The same for the torque bias, N·m. Default 0."""
    force_range_n: float | None = None
    """Force channels clip at ± this, N (saturation); None: no clipping."""
    torque_range_nm: float | None = None
    """Torque channels clip at ± this, N·m; None: no clipping."""
    tool: PayloadTruth | None = None
    """A tool (hand) between the sensor and the payload, always in the measurement (its
    bias fields are ignored); None: no tool."""

    def __post_init__(self) -> None:
        for name in ("orientation_error_std_deg", "force_bias_drift_n", "torque_bias_drift_nm"):
            check_positive(getattr(self, name), f"SensorErrors.{name}", allow_zero=True)
        for name in ("force_range_n", "torque_range_nm"):
            if getattr(self, name) is not None:
                check_positive(getattr(self, name), f"SensorErrors.{name}")


@dataclass(frozen=True)
class PayloadSwap:
    """The payload is put down and another picked up during the move after a dwell."""

    payload: PayloadTruth
    """The new payload (its bias fields are ignored: the sensor keeps its own)."""
    after_dwell: int
    """Index of the last dwell (0-based) with the first payload; the swap happens halfway
    through the move that follows it."""

    def __post_init__(self) -> None:
        if self.after_dwell < 0:
            raise ConfigError(f"PayloadSwap.after_dwell must be >= 0, got {self.after_dwell}")


def combined_payload(payload: PayloadTruth, tool: PayloadTruth | None) -> PayloadTruth:
    """The payload and a tool as one rigid body (what the sensor measures): total mass, the
    mass-weighted COM, the payload's biases; the inertia about the combined COM."""
    if tool is None:
        return payload
    m = payload.mass_kg + tool.mass_kg
    com = (payload.mass_kg * payload.com_m + tool.mass_kg * tool.com_m) / m
    inertia = np.zeros((3, 3))
    for part in (payload, tool):
        d = part.com_m - com
        inertia += part.inertia_kg_m2 + part.mass_kg * (float(d @ d) * np.eye(3) - np.outer(d, d))
    return PayloadTruth(
        mass_kg=m,
        com_m=com,
        inertia_kg_m2=inertia,
        force_bias_n=payload.force_bias_n,
        torque_bias_nm=payload.torque_bias_nm,
    )


@dataclass(frozen=True)
class LogTruth:
    """Ground truth of a simulated log."""

    payload: PayloadTruth
    """The true payload."""
    gravity_mps2: float
    """Gravity magnitude, m/s²."""
    static_mask: NDArray[np.bool_]
    """Samples (n,) where the wrist is still and no kick acts."""
    kick_intervals_s: tuple[tuple[float, float], ...]
    """Start and end of each kick's disturbance (pulse and wobble), s."""
    noise: SensorNoise
    """The noise used."""
    dwell_intervals_s: tuple[tuple[float, float], ...] = ()
    """First and last sample time of each dwell, s."""
    swap_time_s: float | None = None
    """When the payload was swapped (:class:`PayloadSwap`), s; None without a swap."""
    payload_after_swap: PayloadTruth | None = None
    """What the sensor measures after the swap (with the tool); None without a swap."""
    saturated_mask: NDArray[np.bool_] | None = None
    """Samples (n,) with at least one clipped channel; None when nothing clips."""
    orientation_errors_rad: NDArray[np.float64] | None = None
    """Rotation vector of each dwell's orientation error (k, 3), rad; None without."""
    measured_payload: PayloadTruth | None = None
    """What the sensor measures before any swap: the payload with the tool
    (:func:`combined_payload`); None means ``payload``."""

    @property
    def estimand(self) -> PayloadTruth:
        """The body a payload estimator should recover before any swap (payload + tool)."""
        return self.measured_payload if self.measured_payload is not None else self.payload

    def to_json_dict(self) -> dict[str, object]:
        """JSON form of the truth (the ``simulate-log --truth`` file)."""
        p = self.payload
        return {
            "mass_kg": p.mass_kg,
            "com_m": p.com_m.tolist(),
            "inertia_kg_m2": p.inertia_kg_m2.tolist(),
            "force_bias_n": p.force_bias_n.tolist(),
            "torque_bias_nm": p.torque_bias_nm.tolist(),
            "gravity_mps2": self.gravity_mps2,
            "n_static": int(self.static_mask.sum()),
            "kick_intervals_s": [list(k) for k in self.kick_intervals_s],
            "force_noise_std_n": self.noise.force_std_n,
            "torque_noise_std_nm": self.noise.torque_std_nm,
        }
