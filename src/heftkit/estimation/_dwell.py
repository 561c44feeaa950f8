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
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from heftkit.estimation._config import RobustConfig
from heftkit.estimation._robust import (
    dilate_in_time,
    lag1_autocorrelation,
    student_t_weights,
    sustained_disturbance_mask,
)

__all__ = ["DwellSummary", "compact_labels", "reject_within_dwell", "summarise_dwells"]

#: Median absolute deviation to standard deviation for Gaussian noise.
MAD_TO_STD = 1.4826
#: Channels of a wrench sample (f, τ).
N_CHANNELS = 6


def compact_labels(labels: NDArray[np.int64]) -> tuple[NDArray[np.int64], int]:
    """Relabel dwells 0..k−1 in order of appearance (labels ≥ 0 only); returns labels, k."""
    uniq, inv = np.unique(labels, return_inverse=True)
    return np.asarray(inv, dtype=np.int64), int(uniq.shape[0])


def _weighted_means(
    r: NDArray[np.float64], labels: NDArray[np.int64], k: int, w: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Per-dwell weighted mean of each column of r (n, c) → (k, c)."""
    den = np.bincount(labels, weights=w, minlength=k)
    out = np.empty((k, r.shape[1]))
    for c in range(r.shape[1]):
        out[:, c] = np.bincount(labels, weights=w * r[:, c], minlength=k)
    return np.asarray(out / np.maximum(den, np.finfo(float).tiny)[:, None])


def _dwell_medians(
    r: NDArray[np.float64], labels: NDArray[np.int64], k: int
) -> NDArray[np.float64]:
    order = np.argsort(labels, kind="stable")
    bounds = np.searchsorted(labels[order], np.arange(k + 1))
    rs = r[order]
    return np.stack([np.median(rs[bounds[d] : bounds[d + 1]], axis=0) for d in range(k)])


def _noise_floor(rob: RobustConfig) -> NDArray[np.float64]:
    return np.array([rob.min_force_noise_n] * 3 + [rob.min_torque_noise_nm] * 3)


def _mad_scale(e: NDArray[np.float64], floor: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.maximum(MAD_TO_STD * np.median(np.abs(e - np.median(e, axis=0)), axis=0), floor)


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
        Dwell of each sample (n,), 0..k−1.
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
    keep = np.ones(r.shape[0], dtype=bool)
    for _round in range(2):
        kl, kk = compact_labels(labels[keep])
        centre = np.zeros((k, N_CHANNELS))
        centre[np.unique(labels[keep])] = _dwell_medians(r[keep], kl, kk)
        e = r - centre[labels]
        sigma = _mad_scale(e[keep], floor)
        z = e / sigma
        bad = np.abs(z).max(axis=1) > rob.reject_sigma
        chi2 = np.where(bad, 0.0, (z * z).sum(axis=1))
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
    A: NDArray[np.float64],
    y: NDArray[np.float64],
    theta: NDArray[np.float64],
    labels: NDArray[np.int64],
    k: int,
    rob: RobustConfig,
) -> DwellSummary:
    """EM for a Student-t likelihood of the within-dwell residuals, then the dwell means.

    Parameters
    ----------
    A, y
        Design matrices (n, 6, p) and wrenches (n, 6) of the kept samples.
    theta
        A start of θ (p,); only the within-dwell variation of ``A θ`` depends on it.
    labels, k
        Dwell of each sample (n,), 0..k−1, and the number of dwells.

    The E-step weights are ``(ν + 6)/(ν + Σ_c e_c²/σ_c²)``; the M-step re-estimates each
    dwell's offset and each channel's σ_c (Lange, Little & Taylor, JASA 1989). The dwell
    mean's variance is the M-estimator sandwich ``s_c Σ_d w_i² / (κ_c Σ_d w_i)²`` with
    ``s_c`` the pooled ``Σ w_i² e_ic² / Σ w_i²`` and κ_c the pooled slope of the estimating
    equation (below), inflated by the lag-1
    autocorrelation ``(1 + ρ)/(1 − ρ)`` when ``rob.correct_autocorrelation``.
    """
    n = y.shape[0]
    floor = _noise_floor(rob)
    r = y - np.einsum("nkp,p->nk", A, theta)
    weights = np.ones(n)
    offsets = _dwell_medians(r, labels, k)
    e = r - offsets[labels]
    sigma = _mad_scale(e, floor)
    dof_scale = n / max(n - k, 1)
    for _it in range(rob.max_iterations):
        weights = student_t_weights(((e / sigma) ** 2).sum(axis=1), rob.student_t_dof, N_CHANNELS)
        offsets = _weighted_means(r, labels, k, weights)
        e = r - offsets[labels]
        new = np.maximum(np.sqrt(dof_scale * (weights[:, None] * e * e).mean(axis=0)), floor)
        change = float(np.max(np.abs(new - sigma) / sigma))
        sigma = new
        if change < rob.tolerance:
            break
    rho = lag1_autocorrelation(e / sigma, labels) if rob.correct_autocorrelation else 0.0
    rho = min(max(rho, 0.0), 0.99)
    inflation = (1.0 + rho) / (1.0 - rho)
    w2 = weights * weights
    pooled = dof_scale * (w2[:, None] * e * e).sum(axis=0) / w2.sum()
    pooled = np.maximum(pooled, floor**2)
    sw = np.bincount(labels, weights=weights, minlength=k)
    sw2 = np.bincount(labels, weights=w2, minlength=k)
    # The weights fall as a residual grows, which flattens the estimating equation
    # Σ w_i e_i = 0: its slope per channel is Σ (w_i − 2 w_i² z_ic² / (ν + 6)) (Huber,
    # *Robust Statistics*, 1981, §6.2), pooled here as a share of Σ w_i.
    z2 = (e / sigma) ** 2
    slope = (weights[:, None] - 2.0 * w2[:, None] * z2 / (rob.student_t_dof + N_CHANNELS)).sum(
        axis=0
    ) / weights.sum()
    slope = np.clip(slope, np.finfo(float).eps, 1.0)
    noise_var = inflation * pooled[None, :] * (sw2 / sw**2)[:, None] / slope[None, :] ** 2
    onehot = np.zeros((k, n))
    onehot[labels, np.arange(n)] = weights
    onehot /= sw[:, None]
    A_d = (onehot @ A.reshape(n, -1)).reshape(k, *A.shape[1:])
    y_d = onehot @ y
    counts = np.bincount(labels, minlength=k).astype(np.int64)
    return DwellSummary(A_d, y_d, noise_var, sigma, weights, rho, counts)
