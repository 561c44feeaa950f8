"""The steps of the robust batch fit of the linear payload model (used by
:class:`~heftkit.estimation.JointPayloadEstimator`): a start immune to gross errors, a robust
noise scale, EM for a Student-t likelihood, and the sandwich covariance of the result."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from heftkit.estimation._config import RobustConfig
from heftkit.estimation._linear_model import channel_precision, information, spd_inverse, spd_solve
from heftkit.estimation._robust import student_t_weights

__all__ = ["em_student_t", "robust_scale", "sandwich_fit", "segment_median_start"]

#: Median absolute deviation to standard deviation for Gaussian noise.
MAD_TO_STD = 1.4826


def segment_median_start(
    A_med: NDArray[np.float64],
    y_med: NDArray[np.float64],
    counts: NDArray[np.int64],
    prior_mean: NDArray[np.float64],
    prior_prec: NDArray[np.float64],
    force_noise_n: float,
    torque_noise_nm: float,
) -> NDArray[np.float64]:
    """A start immune to spikes and kicks: the posterior mean from the per-dwell medians.

    Parameters
    ----------
    A_med, y_med
        Per-dwell (element-wise) median design matrix (k, 6, p) and wrench (k, 6) of the
        quasi-static samples (A is affine in gravity, so ``A_med = A(median g)``).
    counts
        Samples per dwell (k,).
    prior_mean, prior_prec
        Gaussian prior of θ (p,), (p, p).
    force_noise_n, torque_noise_nm
        Nominal per-sample noise; the median of n samples has variance (π/2) σ²/n.
    """
    W = channel_precision(force_noise_n, torque_noise_nm)
    info, vec = information(A_med, y_med, W, counts.astype(float) * 2.0 / np.pi)
    assert vec is not None
    return np.asarray(spd_solve(prior_prec + info, prior_prec @ prior_mean + vec))


def robust_scale(
    A: NDArray[np.float64], y: NDArray[np.float64], theta: NDArray[np.float64], rob: RobustConfig
) -> tuple[float, float]:
    """Noise σ_f, σ_τ (N, N·m) from the median absolute deviation of the residuals, floored."""
    r = y - np.einsum("nkp,p->nk", A, theta)
    rf, rt = r[:, :3], r[:, 3:]
    sf = MAD_TO_STD * float(np.median(np.abs(rf - np.median(rf, axis=0))))
    st = MAD_TO_STD * float(np.median(np.abs(rt - np.median(rt, axis=0))))
    return max(sf, rob.min_force_noise_n), max(st, rob.min_torque_noise_nm)


def em_student_t(
    A: NDArray[np.float64],
    y: NDArray[np.float64],
    theta: NDArray[np.float64],
    sigma_f: float,
    sigma_t: float,
    prior_mean: NDArray[np.float64],
    prior_prec: NDArray[np.float64],
    rob: RobustConfig,
) -> tuple[NDArray[np.float64], float, float, NDArray[np.float64], int]:
    """EM for the Student-t likelihood (Lange, Little & Taylor, JASA 1989).

    E-step: per-sample weights ``(ν + 6)/(ν + r_iᵀ W r_i)``; M-step: the noise levels and the
    posterior mean of θ. Returns θ, σ_f, σ_τ, the weights (n,) and the iterations run.
    """
    weights = np.ones(y.shape[0])
    it = 0
    for it in range(1, rob.max_iterations + 1):  # noqa: B007 (it is reported)
        r = y - np.einsum("nkp,p->nk", A, theta)
        rf2 = (r[:, :3] ** 2).sum(axis=1)
        rt2 = (r[:, 3:] ** 2).sum(axis=1)
        weights = student_t_weights(rf2 / sigma_f**2 + rt2 / sigma_t**2, rob.student_t_dof, 6)
        sigma_f = max(
            float(np.sqrt((weights * rf2).sum() / (3 * y.shape[0]))), rob.min_force_noise_n
        )
        sigma_t = max(
            float(np.sqrt((weights * rt2).sum() / (3 * y.shape[0]))), rob.min_torque_noise_nm
        )
        info, vec = information(A, y, channel_precision(sigma_f, sigma_t), weights)
        assert vec is not None
        new = np.asarray(spd_solve(prior_prec + info, prior_prec @ prior_mean + vec))
        change = float(np.max(np.abs(new - theta)) / (np.max(np.abs(new)) + 1e-12))
        theta = new
        if change < rob.tolerance:
            break
    return theta, sigma_f, sigma_t, weights, it


def sandwich_fit(
    A: NDArray[np.float64],
    y: NDArray[np.float64],
    weights: NDArray[np.float64],
    sigma_f: float,
    sigma_t: float,
    inflation: float,
    prior_mean: NDArray[np.float64],
    prior_prec: NDArray[np.float64],
    student_t_dof: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Final mean, an honest covariance, and the weighted posterior information of the fit.

    The Student-t weights make the fit an M-estimator, whose covariance is the sandwich
    ``H⁻¹ M H⁻¹`` with ``M = Λ0⁻¹ + κ Σ g_i g_iᵀ``, ``g_i = w_i A_iᵀ W r_i`` (Huber,
    *Robust Statistics*, 1981, §6.2), κ the autocorrelation inflation, and H the observed
    information: the weights fall as the residual grows, which flattens the estimating
    equation by ``2/(ν + 6) Σ g_i g_iᵀ``. The weighted information alone is overconfident on
    Gaussian noise.
    """
    W = channel_precision(sigma_f, sigma_t)
    info, vec = information(A, y, W, weights)
    assert vec is not None
    H = prior_prec + info
    theta = spd_solve(H, prior_prec @ prior_mean + vec)
    r = y - np.einsum("nkp,p->nk", A, theta)
    g = np.einsum("nkp,nk->np", A, r * W[None, :] * weights[:, None])
    gg = g.T @ g
    M = prior_prec + inflation * gg
    H_obs = H - 2.0 / (student_t_dof + 6.0) * gg
    try:
        H_inv = spd_inverse(H_obs)
    except np.linalg.LinAlgError:
        H_inv = spd_inverse(H)
    return theta, H_inv @ M @ H_inv, H
