"""Within-dwell statistics: per-dwell offsets, per-axis noise and gross-error rejection.

A real log's dwells do not agree exactly: the reported orientation of each dwell is off by
its own kinematic-calibration error (0.1–0.3° is usual), and the sensor bias drifts slowly.
Each dwell's samples then sit at their own offset from the static model, an offset that is
the same for every sample of the dwell. Judging samples by their residual from the model
would call whole clean dwells "kicks"; judging them by their residual from their own
dwell's centre does not. So everything here works on *within-dwell* residuals
``e_i = r_i − u_d(i)``, with ``r_i = y_i − A_i θ`` and ``u_d`` the dwell's robust centre;
what the dwells say about θ (and how much they disagree) is the dwell-level model's
business (:mod:`heftkit.estimation._dwell_model`).

Noise is per axis (6 channels): strain-gauge sensors commonly have Fz noise several times
Fx/Fy, and a pooled σ per group would reject the clean Fz samples.

The samples of a dwell are contiguous (labels non-decreasing, as the log's time order gives
them), and everything is computed channel by channel, so the working memory is a few
arrays of one value per sample (a 10⁶-row log fits in well under 300 MB).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from heftkit.estimation._config import RobustConfig
from heftkit.estimation._linear_model import design_matrices
from heftkit.estimation._robust import (
    dilate_in_time,
    student_t_weights,
    sustained_disturbance_mask,
)

__all__ = [
    "DwellSummary",
    "compact_labels",
    "dwell_bounds",
    "reject_within_dwell",
    "summarise_dwells",
    "weighted_dwell_means",
]

#: Median absolute deviation to standard deviation for Gaussian noise.
MAD_TO_STD = 1.4826
#: Channels of a wrench sample (f, τ).
N_CHANNELS = 6


def compact_labels(labels: NDArray[np.int64]) -> tuple[NDArray[np.int64], int]:
    """Relabel dwells 0..k−1 in order of appearance (labels ≥ 0 only); returns labels, k."""
    uniq, inv = np.unique(labels, return_inverse=True)
    return np.asarray(inv, dtype=np.int64), int(uniq.shape[0])


def dwell_bounds(labels: NDArray[np.int64], k: int) -> NDArray[np.int64]:
    """Start of each dwell's samples and the end (k + 1,), labels non-decreasing 0..k−1."""
    return np.asarray(np.searchsorted(labels, np.arange(k + 1)), dtype=np.int64)


def weighted_dwell_means(
    x: NDArray[np.float64], labels: NDArray[np.int64], k: int, w: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Per-dwell weighted mean of each column of x (n, c) → (k, c); labels non-decreasing,
    every dwell 0..k−1 non-empty (sums over contiguous slices)."""
    starts = dwell_bounds(labels, k)[:-1]
    den = np.maximum(np.add.reduceat(w, starts), np.finfo(float).tiny)
    out = np.empty((k, x.shape[1]))
    for c in range(x.shape[1]):
        out[:, c] = np.add.reduceat(w * x[:, c], starts) / den
    return out


def _noise_floor(rob: RobustConfig) -> NDArray[np.float64]:
    return np.array([rob.min_force_noise_n] * 3 + [rob.min_torque_noise_nm] * 3)


def _mad(x: NDArray[np.float64]) -> float:
    return MAD_TO_STD * float(np.median(np.abs(x - np.median(x))))


def _dwell_medians(
    r: NDArray[np.float64], bounds: NDArray[np.int64], keep: NDArray[np.bool_] | None = None
) -> NDArray[np.float64]:
    """Per-dwell median of each column of r (n, c) over the kept samples → (k, c); 0 for a
    dwell with none kept."""
    k = bounds.shape[0] - 1
    out = np.zeros((k, r.shape[1]))
    for d in range(k):
        block = r[bounds[d] : bounds[d + 1]]
        if keep is not None:
            block = block[keep[bounds[d] : bounds[d + 1]]]
        if block.shape[0]:
            out[d] = np.median(block, axis=0)
    return out


def reject_within_dwell(
    r: NDArray[np.float64],
    labels: NDArray[np.int64],
    k: int,
    t_s: NDArray[np.float64],
    rob: RobustConfig,
) -> NDArray[np.bool_]:
    """Samples (n,) to keep: gross errors and sustained disturbances removed.

    Parameters
    ----------
    r
        Residuals from the static model (n, 6), (f, τ) order, N and N·m.
    labels
        Dwell of each sample (n,), 0..k−1, non-decreasing (each dwell's samples contiguous).
    k
        Number of dwells.
    t_s
        Sample times (n,), sorted, s.

    Two rounds: per-dwell medians and per-axis MAD scales of the kept samples, then a
    sample is rejected when one channel's within-dwell residual exceeds
    ``rob.reject_sigma`` σ of that channel, or it lies in a window of too-large mean squared
    residual (the wobble after a kick); rejections are widened by ``rob.reject_dilate_s``.
    """
    floor = _noise_floor(rob)
    n = r.shape[0]
    bounds = dwell_bounds(labels, k)
    counts = np.diff(bounds)
    keep = np.ones(n, dtype=bool)
    for _round in range(2):
        centre = _dwell_medians(r, bounds, keep)
        bad = np.zeros(n, dtype=bool)
        chi2 = np.zeros(n)
        for c in range(N_CHANNELS):
            e = r[:, c] - np.repeat(centre[:, c], counts)
            z = e / max(_mad(e[keep]), floor[c])
            bad |= np.abs(z) > rob.reject_sigma
            chi2 += z * z
        chi2[bad] = 0.0
        bad |= sustained_disturbance_mask(
            chi2, t_s, rob.disturbance_window_s, rob.disturbance_ratio, N_CHANNELS
        )
        keep = ~dilate_in_time(bad, t_s, rob.reject_dilate_s)
        if not np.any(keep):
            break
    return keep


class DwellSummary(NamedTuple):
    """What the kept samples of each dwell say, for the dwell-level model."""

    A: NDArray[np.float64]
    """Weighted mean design matrix of each dwell (k, 6, p)."""
    y: NDArray[np.float64]
    """Weighted mean wrench of each dwell (k, 6), N and N·m."""
    noise_var: NDArray[np.float64]
    """Variance of each dwell mean from the within-dwell noise (k, 6), autocorrelation
    included, N² and (N·m)²."""
    sigma: NDArray[np.float64]
    """Per-axis noise std of one sample (6,), N and N·m."""
    weights: NDArray[np.float64]
    """Student-t weight of each sample (n,)."""
    autocorrelation: float
    """Lag-1 autocorrelation of the within-dwell residuals, clipped to [0, 0.99]."""
    counts: NDArray[np.int64]
    """Samples per dwell (k,)."""


def summarise_dwells(
    g_sensor: NDArray[np.float64],
    r: NDArray[np.float64],
    theta: NDArray[np.float64],
    labels: NDArray[np.int64],
    k: int,
    rob: RobustConfig,
    with_bias: bool,
) -> DwellSummary:
    """EM for a Student-t likelihood of the within-dwell residuals, then the dwell means.

    Parameters
    ----------
    g_sensor
        Gravity in the sensor frame of each kept sample (n, 3), m/s².
    r
        Residuals ``y − A θ`` of the kept samples (n, 6), N and N·m.
    theta
        The θ (p,) the residuals are from; only the within-dwell variation of ``A θ``
        depends on it.
    labels, k
        Dwell of each sample (n,), 0..k−1, non-decreasing, and the number of dwells.
    with_bias
        Whether θ holds the bias (p = 10) or not (p = 4).

    The E-step weights are ``(ν + 6)/(ν + Σ_c e_c²/σ_c²)``; the M-step re-estimates each
    dwell's offset and each channel's σ_c (Lange, Little & Taylor, JASA 1989). The dwell
    mean's variance is the M-estimator sandwich ``s_c Σ_d w_i² / (κ_c Σ_d w_i)²`` with
    ``s_c`` the pooled ``Σ w_i² e_ic² / Σ w_i²`` and κ_c the pooled slope of the estimating
    equation (below), inflated by the lag-1
    autocorrelation ``(1 + ρ)/(1 − ρ)`` when ``rob.correct_autocorrelation``. The dwell's
    mean design matrix is ``A(ḡ_d)`` with ḡ_d the weighted mean gravity (A is affine in g)
    and its mean wrench ``r̄_d + A(ḡ_d) θ``.
    """
    n = r.shape[0]
    floor = _noise_floor(rob)
    bounds = dwell_bounds(labels, k)
    counts = np.diff(bounds)

    def within(c: int, offsets: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(r[:, c] - np.repeat(offsets[:, c], counts))

    weights = np.ones(n)
    offsets = _dwell_medians(r, bounds)
    sigma = np.array([max(_mad(within(c, offsets)), floor[c]) for c in range(N_CHANNELS)])
    dof_scale = n / max(n - k, 1)
    for _it in range(rob.max_iterations):
        d2 = np.zeros(n)
        for c in range(N_CHANNELS):
            d2 += (within(c, offsets) / sigma[c]) ** 2
        weights = student_t_weights(d2, rob.student_t_dof, N_CHANNELS)
        offsets = weighted_dwell_means(r, labels, k, weights)
        new = np.empty(N_CHANNELS)
        for c in range(N_CHANNELS):
            e = within(c, offsets)
            new[c] = max(float(np.sqrt(dof_scale * np.mean(weights * e * e))), floor[c])
        change = float(np.max(np.abs(new - sigma) / sigma))
        sigma = new
        if change < rob.tolerance:
            break
    w2 = weights * weights
    sum_w, sum_w2 = float(weights.sum()), float(w2.sum())
    same = labels[1:] == labels[:-1]
    num = den = 0.0
    pooled = np.empty(N_CHANNELS)
    slope = np.empty(N_CHANNELS)
    for c in range(N_CHANNELS):
        e = within(c, offsets)
        z = e / sigma[c]
        zc = z - z.mean()
        num += float(np.sum((zc[1:] * zc[:-1])[same]))
        den += float(np.sum(zc * zc))
        pooled[c] = max(dof_scale * float(np.sum(w2 * e * e)) / sum_w2, floor[c] ** 2)
        # The weights fall as a residual grows, which flattens the estimating equation
        # Σ w_i e_i = 0: its slope per channel is Σ (w_i − 2 w_i² z_ic² / (ν + 6)) (Huber,
        # *Robust Statistics*, 1981, §6.2), pooled here as a share of Σ w_i.
        slope[c] = (
            float(np.sum(weights - 2.0 * w2 * z * z / (rob.student_t_dof + N_CHANNELS))) / sum_w
        )
    rho = 0.0
    if rob.correct_autocorrelation and n >= 3 and np.any(same) and den > 0:
        rho = num / den
    rho = min(max(rho, 0.0), 0.99)
    inflation = (1.0 + rho) / (1.0 - rho)
    slope = np.clip(slope, np.finfo(float).eps, 1.0)
    sw = np.add.reduceat(weights, bounds[:-1])
    sw2 = np.add.reduceat(w2, bounds[:-1])
    noise_var = inflation * pooled[None, :] * (sw2 / sw**2)[:, None] / slope[None, :] ** 2
    A_d = design_matrices(weighted_dwell_means(g_sensor, labels, k, weights), with_bias)
    y_d = offsets + np.einsum("kcp,p->kc", A_d, theta)
    return DwellSummary(A_d, y_d, noise_var, sigma, weights, rho, counts.astype(np.int64))
