"""Checks of a log and of an estimate: clipped samples, and physical plausibility.

* Saturation: a channel at the sensor's range reads a flat value. With the range given
  (``PayloadConfig.force_range_n`` / ``torque_range_nm``) every sample at or beyond it is
  clipped; without it, a channel whose extreme value repeats exactly in at least
  ``RobustConfig.clip_min_repeats`` consecutive pairs of samples while the other channels
  change between them is inferred to clip there. Only those samples are left out.
* Plausibility: mass well above zero and below a limit, COM within reach, dwells that can be
  one rigid body. An estimate outside the limits is refused with one line naming the likely
  cause, found by refitting the log as it would be with that cause undone.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from heftkit.estimation._config import PayloadConfig, PlausibilityConfig

__all__ = ["Plausibility", "check_plausible", "clipped_mask", "log_variants"]

#: Unit factor between N and mN, and between N·m and N·mm.
MILLI = 1000.0
#: Two samples further apart than this many median sample periods are not neighbours.
GAP_FACTOR = 1.5
#: Channel names in (f, τ) order.
CHANNELS = ("fx", "fy", "fz", "tx", "ty", "tz")


def clipped_mask(
    t_s: NDArray[np.float64], y: NDArray[np.float64], config: PayloadConfig
) -> tuple[NDArray[np.bool_], list[str]]:
    """Samples (n,) with a clipped channel, and a description per clipping channel.

    Parameters
    ----------
    t_s
        Sample times (n,), sorted, s.
    y
        Wrenches (n, 6) in time order, (f, τ) order, N and N·m.
    config
        The sensor ranges (given) and ``robust.clip_min_repeats`` (inferred).
    """
    n = y.shape[0]
    out = np.zeros(n, dtype=bool)
    notes: list[str] = []
    ranges = [config.force_range_n] * 3 + [config.torque_range_nm] * 3
    dt = np.diff(t_s)
    # Neighbours in time (not the two ends of a gap where the wrist moved).
    adjacent = dt <= GAP_FACTOR * float(np.median(dt)) if n > 1 else np.zeros(0, dtype=bool)
    changed: NDArray[np.bool_] | None = None  # (n − 1, 6): channel c changed between samples
    for c in range(6):
        col = y[:, c]
        limit = ranges[c]
        if limit is not None:
            hit = np.abs(col) >= limit
            if np.any(hit):
                out |= hit
                notes.append(f"{CHANNELS[c]} at ±{limit:g}")
            continue
        if n < config.robust.clip_min_repeats:
            continue
        for extreme in (float(col.max()), float(col.min())):
            hit = col == extreme
            if int(hit.sum()) < config.robust.clip_min_repeats:
                continue
            # Flat while the other channels move from one sample to the next: a noiseless
            # log repeats whole wrenches instead, and equal tilts repeat a value across dwells.
            if changed is None:
                changed = np.stack([y[1:, j] != y[:-1, j] for j in range(6)], axis=1)
            moving = np.any(np.delete(changed, c, axis=1), axis=1)
            flat = hit[1:] & hit[:-1] & moving & adjacent
            if int(flat.sum()) < config.robust.clip_min_repeats:
                continue
            out |= hit
            notes.append(f"{CHANNELS[c]} at {extreme:g} (inferred)")
    return out, notes


class Plausibility(NamedTuple):
    """The outcome of :func:`check_plausible`: None when plausible, else why not."""

    problem: str | None
    """What is impossible about the estimate, or None."""


def check_plausible(
    mass_kg: float,
    mass_std_kg: float,
    com_m: NDArray[np.float64],
    dwell_spread: NDArray[np.float64],
    limits: PlausibilityConfig,
) -> Plausibility:
    """Whether an estimate is physically possible under ``limits`` (see the class).

    ``dwell_spread`` (3,) is the per-dwell random effect: orientation error std (rad),
    force- and torque-bias wander std (N, N·m).
    """
    orientation_std_rad, wander_f, wander_t = (float(v) for v in dwell_spread)
    com_dist = float(np.linalg.norm(com_m))
    if mass_kg <= 0:
        return Plausibility(f"mass {mass_kg:.4g} kg is not positive")
    if mass_kg < limits.min_mass_kg or mass_kg < limits.min_mass_sigma * mass_std_kg:
        return Plausibility(
            f"mass {mass_kg:.4g} ± {mass_std_kg:.2g} kg is not told from zero "
            f"(limits: ≥ {limits.min_mass_kg:g} kg and ≥ {limits.min_mass_sigma:g}σ)"
        )
    if mass_kg > limits.max_mass_kg:
        return Plausibility(f"mass {mass_kg:.5g} kg exceeds {limits.max_mass_kg:g} kg")
    if com_dist > limits.max_com_m:
        return Plausibility(
            f"COM {com_dist:.4g} m from the sensor is beyond the {limits.max_com_m:g} m reach"
        )
    off_deg = float(np.degrees(orientation_std_rad))
    if off_deg > limits.max_dwell_orientation_error_deg:
        return Plausibility(
            f"the dwells disagree as if each pose were off by {off_deg:.3g}° "
            f"(limit {limits.max_dwell_orientation_error_deg:g}°)"
        )
    for wander, limit, unit, what in (
        (wander_f, limits.max_force_bias_wander_n, "N", "force"),
        (wander_t, limits.max_torque_bias_wander_nm, "N·m", "torque"),
    ):
        if wander > limit:
            return Plausibility(
                f"the dwells disagree as if the {what} offset wandered by {wander:.3g} {unit} "
                f"between dwells (limit {limit:g} {unit})"
            )
    return Plausibility(None)


#: Alternative readings of a log: (what would be wrong, how to undo it on f (n,3), τ (n,3),
#: q (n,4) (w, x, y, z)).
Variant = tuple[
    str,
    Callable[
        [NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
        tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
    ],
]


def _conj(q: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.asarray(q * np.array([1.0, -1.0, -1.0, -1.0]))


def log_variants() -> list[Variant]:
    """The usual ways a log is wrong, each with the change that undoes it."""
    return [
        (
            "the forces and torques have the reaction sign (the wrench on the payload, not "
            "by it): negate the six wrench columns",
            lambda f, t, q: (-f, -t, q),
        ),
        (
            "the forces look like millinewtons: divide fx, fy, fz (and torques, if also "
            "milli-units) by 1000",
            lambda f, t, q: (f / MILLI, t / MILLI, q),
        ),
        (
            "the torques look like N·mm: divide tx, ty, tz by 1000",
            lambda f, t, q: (f, t / MILLI, q),
        ),
        (
            "the quaternions look like world-in-sensor: give the sensor's orientation in the "
            "world (conjugate qx, qy, qz)",
            lambda f, t, q: (f, t, _conj(q)),
        ),
        (
            "the quaternion columns look like (x, y, z, w) order: heftkit reads (w, x, y, z)",
            lambda f, t, q: (f, t, np.roll(q, 1, axis=1)),
        ),
        (
            "the quaternions look like (x, y, z, w) order and world-in-sensor",
            lambda f, t, q: (f, t, _conj(np.roll(q, 1, axis=1))),
        ),
    ]
