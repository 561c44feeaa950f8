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

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit._validation import check_positive
from heftkit.errors import ConfigError
from heftkit.estimation import STANDARD_GRAVITY_MPS2, WrenchSamples
from heftkit.estimation._samples import WORLD_GRAVITY_DIRECTION
from heftkit.sim.log_models import (
    KickConfig,
    LogTruth,
    PayloadSwap,
    PayloadTruth,
    PoseSchedule,
    SensorErrors,
    SensorNoise,
    combined_payload,
)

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
