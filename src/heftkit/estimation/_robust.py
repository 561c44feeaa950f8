"""Sample selection for real logs: quasi-static detection, gross-error rejection, Student-t
weights and the residuals' autocorrelation."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit.estimation._config import QuasiStaticConfig

__all__ = [
    "angular_rate",
    "dilate_in_time",
    "lag1_autocorrelation",
    "quasi_static_mask",
    "segments",
    "student_t_weights",
    "sustained_disturbance_mask",
]


def angular_rate(
    t_s: NDArray[np.float64], quat_wxyz: NDArray[np.float64], window_s: float = 0.0
) -> NDArray[np.float64]:
    """Angular rate (n,) of the sensor, rad/s, from quaternions (w, x, y, z) sorted by time.

    With ``window_s > 0`` the rate at a sample is the rotation angle between the
    orientations ``window_s`` apart around it, over that time: encoder noise then averages
    out instead of dividing by one sample period (at 1 kHz, 10 µrad of jitter alone reads
    as 0.01 rad/s). With ``window_s = 0`` consecutive samples are used.
    """
    n = t_s.shape[0]
    if n < 2:
        return np.zeros(n)
    rot = Rotation.from_quat(quat_wxyz, scalar_first=True)
    half = 0.5 * window_s
    lo = np.searchsorted(t_s, t_s - half, side="left")
    hi = np.searchsorted(t_s, t_s + half, side="right") - 1
    lo = np.minimum(lo, np.arange(n))
    hi = np.maximum(hi, np.arange(n))
    # At least one neighbour on each side where one exists.
    lo = np.where(lo == np.arange(n), np.maximum(lo - 1, 0), lo)
    hi = np.where(hi == np.arange(n), np.minimum(hi + 1, n - 1), hi)
    angle = (rot[lo].inv() * rot[hi]).magnitude()
    dt = t_s[hi] - t_s[lo]
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = np.where(dt > 0, angle / np.where(dt > 0, dt, 1.0), np.where(angle > 0, np.inf, 0.0))
    return np.asarray(rate)


def dilate_in_time(
    mask: NDArray[np.bool_], t_s: NDArray[np.float64], radius_s: float
) -> NDArray[np.bool_]:
    """Grow a boolean mask by ``radius_s`` either side in time (t_s sorted)."""
    if radius_s <= 0 or not np.any(mask):
        return mask.copy()
    idx = np.flatnonzero(mask)
    lo = np.searchsorted(t_s, t_s[idx] - radius_s, side="left")
    hi = np.searchsorted(t_s, t_s[idx] + radius_s, side="right")
    delta = np.zeros(t_s.shape[0] + 1, dtype=np.int64)
    np.add.at(delta, lo, 1)
    np.add.at(delta, hi, -1)
    return np.asarray(np.cumsum(delta[:-1]) > 0)


def quasi_static_mask(
    t_s: NDArray[np.float64], quat_wxyz: NDArray[np.float64], config: QuasiStaticConfig
) -> NDArray[np.bool_]:
    """Samples (n,) at which the wrist has been still for ``settle_s`` before and after.

    While the wrist rotates the payload's inertia adds forces the static model does not
    have; those samples are left out.
    """
    moving = angular_rate(t_s, quat_wxyz, config.rate_window_s) > config.max_angular_rate_rad_s
    if config.settle_s > 0 and t_s.shape[0] > 1:
        moving = dilate_in_time(moving, t_s, config.settle_s)
    return np.asarray(~moving)


def segments(mask: NDArray[np.bool_]) -> NDArray[np.int64]:
    """Label (n,) of the contiguous run of True each sample belongs to; −1 where False."""
    starts = mask & ~np.concatenate([[False], mask[:-1]])
    labels = np.cumsum(starts) - 1
    return np.where(mask, labels, -1).astype(np.int64)


def student_t_weights(
    mahalanobis_sq: NDArray[np.float64], dof: float, dim: int
) -> NDArray[np.float64]:
    """E-step weights ``(ν + d)/(ν + r²)`` of a Student-t likelihood written as a Gaussian
    with Gamma(ν/2, ν/2) per-sample precision (Lange, Little & Taylor, JASA 1989)."""
    return np.asarray((dof + dim) / (dof + mahalanobis_sq))


def lag1_autocorrelation(residuals: NDArray[np.float64], labels: NDArray[np.int64]) -> float:
    """Lag-1 autocorrelation of standardised residuals (n, k), pooled over channels and over
    consecutive pairs within the same segment label."""
    if residuals.shape[0] < 3:
        return 0.0
    same = (labels[1:] == labels[:-1]) & (labels[1:] >= 0)
    if not np.any(same):
        return 0.0
    r = residuals - residuals.mean(axis=0)
    num = float(np.sum(r[1:][same] * r[:-1][same]))
    den = float(np.sum(r * r))
    return num / den if den > 0 else 0.0


def sustained_disturbance_mask(
    chi2: NDArray[np.float64], t_s: NDArray[np.float64], window_s: float, ratio: float, dim: int
) -> NDArray[np.bool_]:
    """Samples (n,) inside a window whose mean squared standardised residual is too large.

    A disturbed object (the wobble after a kick, a slow push) gives residuals that are each
    too small to reject alone but too large together. With ``chi2`` the squared
    standardised residual of each sample (χ² with ``dim`` degrees of freedom when clean), a
    centred window of ``window_s`` whose mean exceeds ``ratio × dim`` marks its samples.
    """
    n = chi2.shape[0]
    if n == 0:
        return np.zeros(0, dtype=bool)
    dt = float(np.median(np.diff(t_s))) if n > 1 else 1.0
    k = min(max(round(window_s / dt) if dt > 0 else 1, 1), n)  # "same" needs k <= n
    kernel = np.ones(k) / k
    mean = np.convolve(np.minimum(chi2, 100.0 * dim), kernel, mode="same")
    hot = mean > ratio * dim
    return dilate_in_time(hot, t_s, 0.5 * window_s)
