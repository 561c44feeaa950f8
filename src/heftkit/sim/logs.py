"""Analytic wrist F/T log simulator: dwell poses, wrist motion with inertial effects,
noise, sensor bias, kicks, garbage spikes and dropped rows.

The sensor rotates about its own origin between dwell poses with a minimum-jerk profile.
The payload (mass m, COM c and inertia I_c in the sensor frame) then exerts on the sensor

    f = m (g_s − a_c),              a_c = α × c + ω × (ω × c)
    τ = c × f − (I_c α + ω × I_c ω)

(ω, α: the sensor's angular velocity and acceleration in its own frame), plus the sensor
bias, white noise, and during a kick the external force F at a point p on the object
(f += F, τ += p × F) followed by a short damped wobble of the object in the grasp.

The effects of real robots' sensing (:class:`SensorErrors`, :class:`PayloadSwap`; issue 11)
are optional and off by default: a per-dwell orientation error of the reported quaternion
(kinematic calibration), per-axis noise levels (``SensorNoise.force_axis_scale``), a slow
bias drift, clipping at the sensor's range, a tool (hand) that is always in the
measurement, and a payload swapped for another mid-log.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit._validation import as_array, check_positive
from heftkit.errors import ConfigError
from heftkit.estimation import STANDARD_GRAVITY_MPS2, WrenchSamples
from heftkit.estimation._samples import WORLD_GRAVITY_DIRECTION

__all__ = [
    "KickConfig",
    "LogTruth",
    "PayloadSwap",
    "PayloadTruth",
    "PoseSchedule",
    "SensorErrors",
    "SensorNoise",
    "SimulatedLog",
    "combined_payload",
    "dwell_rotations",
    "random_payload",
    "simulate_log",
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


@dataclass(frozen=True)
class SimulatedLog:
    """A simulated log and its truth."""

    samples: WrenchSamples
    """The log."""
    truth: LogTruth
    """What produced it."""


def dwell_rotations(schedule: PoseSchedule) -> list[Rotation]:
    """Orientations R_world_sensor of the dwell poses."""
    R0 = Rotation.from_quat(np.asarray(schedule.start_quat_wxyz, dtype=float), scalar_first=True)
    out = [R0]
    k = schedule.n_poses - 1
    for i in range(k):
        az = 2 * np.pi * i / k
        axis = np.array([np.cos(az), np.sin(az), 0.0])
        out.append(Rotation.from_rotvec(np.deg2rad(schedule.tilt_deg) * axis) * R0)
    return out


def _min_jerk(tau: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    ds = 30 * tau**2 - 60 * tau**3 + 30 * tau**4
    dds = 60 * tau - 180 * tau**2 + 120 * tau**3
    return s, ds, dds


def random_payload(
    rng: np.random.Generator,
    mass_range_kg: tuple[float, float] = (3.0, 30.0),
    com_max_m: float = 0.5,
    force_bias_max_n: float = 3.0,
    torque_bias_max_nm: float = 0.3,
) -> PayloadTruth:
    """A random payload: uniform mass, COM uniform in a ball of radius ``com_max_m``,
    uniform biases within ± the given bounds, a box-like inertia."""
    mass = rng.uniform(*mass_range_kg)
    d = rng.normal(size=3)
    com = d / np.linalg.norm(d) * com_max_m * rng.uniform() ** (1 / 3)
    dims = rng.uniform(0.2, 1.0, size=3)
    sq = dims**2
    inertia = np.diag(mass / 12 * (sq.sum() - sq))
    return PayloadTruth(
        mass_kg=mass,
        com_m=com,
        inertia_kg_m2=inertia,
        force_bias_n=rng.uniform(-force_bias_max_n, force_bias_max_n, size=3),
        torque_bias_nm=rng.uniform(-torque_bias_max_nm, torque_bias_max_nm, size=3),
    )


def simulate_log(
    payload: PayloadTruth,
    schedule: PoseSchedule | None = None,
    noise: SensorNoise | None = None,
    kicks: KickConfig | None = None,
    *,
    gravity_mps2: float = STANDARD_GRAVITY_MPS2,
    seed: int | np.random.Generator = 0,
    errors: SensorErrors | None = None,
    swap: PayloadSwap | None = None,
) -> SimulatedLog:
    """Simulate a wrist F/T log of a payload probed through a schedule of dwell poses.

    ``errors`` adds systematic sensing errors and ``swap`` a payload change mid-log (both
    off by default; without them the random stream, and so the log, is the same as before
    they existed).
    """
    schedule = schedule or PoseSchedule()
    noise = noise or SensorNoise()
    kicks = kicks or KickConfig()
    errors = errors or SensorErrors()
    check_positive(gravity_mps2, "gravity_mps2")
    if swap is not None and swap.after_dwell >= schedule.n_poses - 1:
        raise ConfigError(
            f"PayloadSwap.after_dwell must be < n_poses - 1 = {schedule.n_poses - 1}, "
            f"got {swap.after_dwell}"
        )
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    dt = 1.0 / schedule.rate_hz
    n_dwell = max(round(schedule.dwell_s * schedule.rate_hz), 1)
    n_move = max(round(schedule.move_s * schedule.rate_hz), 1)
    poses = dwell_rotations(schedule)

    rots: list[Rotation] = []
    omega: list[NDArray[np.float64]] = []
    alpha: list[NDArray[np.float64]] = []
    static: list[NDArray[np.bool_]] = []
    dwell_ranges: list[tuple[int, int]] = []
    blend: list[tuple[int, NDArray[np.float64]]] = []  # (dwell before, share of the next)
    count = 0
    for i, R in enumerate(poses):
        if i > 0:
            phi = (poses[i - 1].inv() * R).as_rotvec()
            tau = (np.arange(n_move) + 1) / n_move
            s, ds, dds = _min_jerk(tau)
            blend.append((i - 1, s))
            rots.append(poses[i - 1] * Rotation.from_rotvec(s[:, None] * phi))
            omega.append(ds[:, None] * phi / schedule.move_s)
            alpha.append(dds[:, None] * phi / schedule.move_s**2)
            static.append(np.zeros(n_move, dtype=bool))
            count += n_move
        rots.append(Rotation.from_rotvec(np.tile(R.as_rotvec(), (n_dwell, 1))))
        omega.append(np.zeros((n_dwell, 3)))
        alpha.append(np.zeros((n_dwell, 3)))
        static.append(np.ones(n_dwell, dtype=bool))
        blend.append((i, np.zeros(n_dwell)))
        dwell_ranges.append((count, count + n_dwell))
        count += n_dwell
    rot = Rotation.concatenate(rots)
    w = np.vstack(omega)
    a = np.vstack(alpha)
    static_mask = np.concatenate(static)
    n = static_mask.shape[0]
    t = np.arange(n) * dt

    measured = combined_payload(payload, errors.tool)
    body = np.zeros(n, dtype=np.int64)  # 0: the first payload, 1: after the swap
    swap_time: float | None = None
    swapped_in: PayloadTruth | None = None
    if swap is not None:
        swapped_in = combined_payload(swap.payload, errors.tool)
        end_dwell = t[dwell_ranges[swap.after_dwell][1] - 1]
        swap_time = float(end_dwell + 0.5 * schedule.move_s)
        body[t >= swap_time] = 1
    g_s = gravity_mps2 * rot.inv().apply(WORLD_GRAVITY_DIRECTION)
    f = np.zeros((n, 3))
    tau_ = np.zeros((n, 3))
    for k, part in enumerate((measured, swapped_in)):
        sel = body == k
        if part is None or not np.any(sel):
            continue
        m, c, I = part.mass_kg, part.com_m, part.inertia_kg_m2
        a_c = np.cross(a[sel], c) + np.cross(w[sel], np.cross(w[sel], c))
        f[sel] = m * (g_s[sel] - a_c)
        tau_[sel] = np.cross(c, f[sel]) - (a[sel] @ I.T + np.cross(w[sel], w[sel] @ I.T))
    c = measured.com_m

    intervals: list[tuple[float, float]] = []
    for _ in range(kicks.n_kicks):
        lo, hi = dwell_ranges[int(rng.integers(len(dwell_ranges)))]
        span = kicks.duration_s + kicks.wobble_s
        t0 = t[lo] + rng.uniform(0.1, max(t[hi - 1] - t[lo] - span - 0.1, 0.1))
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        peak = rng.uniform(*kicks.force_range_n)
        point = c + rng.uniform(-kicks.lever_m, kicks.lever_m, size=3)
        tt = t - t0
        pulse = np.where(
            (tt >= 0) & (tt <= kicks.duration_s), np.sin(np.pi * tt / kicks.duration_s) ** 2, 0.0
        )
        after = tt - kicks.duration_s
        wobble = np.where(
            after > 0,
            kicks.wobble_share
            * np.exp(-after / kicks.wobble_s)
            * np.sin(2 * np.pi * kicks.wobble_hz * after),
            0.0,
        )
        F = peak * np.outer(pulse + wobble, direction)
        f += F
        tau_ += np.cross(point, F)
        end = t0 + kicks.duration_s + 5 * kicks.wobble_s
        intervals.append((float(t0), float(end)))
        static_mask &= ~((t >= t0) & (t <= end))

    f_std = noise.force_std_n * np.asarray(noise.force_axis_scale, dtype=float)
    t_std = noise.torque_std_nm * np.asarray(noise.torque_axis_scale, dtype=float)
    f += payload.force_bias_n + rng.normal(size=(n, 3)) * f_std
    tau_ += payload.torque_bias_nm + rng.normal(size=(n, 3)) * t_std
    ramp = (t / max(float(t[-1]), dt))[:, None]
    if errors.force_bias_drift_n > 0:
        f += ramp * errors.force_bias_drift_n * _random_unit(rng)
    if errors.torque_bias_drift_nm > 0:
        tau_ += ramp * errors.torque_bias_drift_nm * _random_unit(rng)
    y = np.hstack([f, tau_])
    if noise.spike_rate > 0:
        hit = np.asarray(rng.uniform(size=n) < noise.spike_rate, dtype=bool)
        ch = rng.integers(6, size=int(hit.sum()))
        y[np.flatnonzero(hit), ch] += (
            rng.choice([-1.0, 1.0], size=ch.shape)
            * noise.spike_magnitude_n
            * rng.uniform(0.2, 1.0, size=ch.shape)
        )
        static_mask &= ~hit
    if noise.nan_rate > 0:
        drop = np.asarray(rng.uniform(size=n) < noise.nan_rate, dtype=bool)
        y[drop] = np.nan
        static_mask &= ~drop
    saturated: NDArray[np.bool_] | None = None
    for cols, limit in ((slice(0, 3), errors.force_range_n), (slice(3, 6), errors.torque_range_nm)):
        if limit is not None:
            block = y[:, cols]
            hit = np.any(np.abs(block) >= limit, axis=1)
            y[:, cols] = np.clip(block, -limit, limit)
            saturated = hit if saturated is None else saturated | hit
    err_rotvec: NDArray[np.float64] | None = None
    reported = rot
    if errors.orientation_error_std_deg > 0:
        err_rotvec = rng.normal(
            scale=np.deg2rad(errors.orientation_error_std_deg), size=(len(poses), 3)
        )
        per_sample = np.vstack(
            [
                (1.0 - share[:, None]) * err_rotvec[i]
                + share[:, None] * err_rotvec[min(i + 1, len(poses) - 1)]
                for i, share in blend
            ]
        )
        reported = rot * Rotation.from_rotvec(per_sample)
    quat = reported.as_quat(scalar_first=True)
    samples = WrenchSamples(np.asarray(t, dtype=np.float64), y[:, :3], y[:, 3:], quat)
    truth = LogTruth(
        payload,
        gravity_mps2,
        static_mask,
        tuple(intervals),
        noise,
        dwell_intervals_s=tuple((float(t[lo]), float(t[hi - 1])) for lo, hi in dwell_ranges),
        swap_time_s=swap_time,
        payload_after_swap=swapped_in,
        saturated_mask=saturated,
        orientation_errors_rad=err_rotvec,
        measured_payload=measured if errors.tool is not None else None,
    )
    return SimulatedLog(samples, truth)


def _random_unit(rng: np.random.Generator) -> NDArray[np.float64]:
    d = rng.normal(size=3)
    return np.asarray(d / np.linalg.norm(d))
