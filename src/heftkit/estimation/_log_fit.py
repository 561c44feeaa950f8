"""The batch pipeline of :class:`~heftkit.estimation.JointPayloadEstimator` on selected samples.

Clipped samples left out, dwells split at steps inside them, a robust start from per-dwell
medians, gross errors rejected within each dwell, the per-dwell summary, a payload change
searched for only when the dwells disagree beyond the noise, and the final dwell-level fit
(with a random effect when the dwells disagree). The estimator's API (fit, streamed fit,
online update, results) lives in :mod:`heftkit.estimation._payload`; this module is the
engine it calls, free of estimator state.
"""

from __future__ import annotations

import itertools
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray
from scipy import special

from heftkit.errors import InsufficientDataError
from heftkit.estimation._change import find_payload_changes
from heftkit.estimation._checks import check_plausible, clipped_mask
from heftkit.estimation._config import PayloadConfig, PlausibilityConfig
from heftkit.estimation._dwell import (
    compact_labels,
    dwell_bounds,
    reject_within_dwell,
    summarise_dwells,
)
from heftkit.estimation._dwell_model import fit_dwell_model, payload_columns
from heftkit.estimation._fit_input import dwell_quaternions, gravity_sensor, subtract_prediction
from heftkit.estimation._linear_model import (
    N_PARAMS,
    com_from_params,
    design_matrices,
    spd_inverse,
)
from heftkit.estimation._result import EstimateEvent, FitDiagnostics
from heftkit.estimation._robust_fit import segment_median_start
from heftkit.estimation._select import StaticSamples
from heftkit.estimation._step import split_dwells_at_steps

__all__ = ["LogFit", "fit_log", "payload_prior", "plausibility_problem"]


def payload_prior(
    config: PayloadConfig, with_bias: bool, mass_scale_kg: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Prior mean θ0 (p,) and precision Λ0⁻¹ (p, p); the mass×COM prior scales with
    ``mass_scale_kg``."""
    pr = config.prior
    p = N_PARAMS[with_bias]
    mean = np.zeros(p)
    mean[0] = pr.mass_mean_kg
    std = np.empty(p)
    std[0] = pr.mass_std_kg
    std[1:4] = pr.com_std_m * max(mass_scale_kg, 1e-3)
    if with_bias:
        std[4:7] = pr.force_bias_std_n
        std[7:10] = pr.torque_bias_std_nm
    return mean, np.diag(1.0 / std**2)


def fit_log(sel: StaticSamples, config: PayloadConfig, with_bias: bool) -> LogFit:
    """The batch pipeline on the selected samples (consumed), without the plausibility
    check."""
    cfg, rob = config, config.robust
    n_total = sel.n_total
    if sel.n_valid == 0:
        raise InsufficientDataError(f"none of the {n_total} samples is valid (all hold NaN)")
    n_static = int(sel.t_s.shape[0])
    if n_static < 2:
        raise InsufficientDataError(
            f"only {n_static} of {sel.n_valid} valid samples are quasi-static "
            f"(wrist rate < {cfg.quasi_static.max_angular_rate_rad_s} rad/s for "
            f"{cfg.quasi_static.settle_s} s)"
        )
    t, y, quats, rows, labels = sel.t_s, sel.wrench, sel.quat_wxyz, sel.rows, sel.labels
    events: list[EstimateEvent] = []
    clipped, notes = clipped_mask(t, y, cfg)
    n_clipped = int(clipped.sum())
    if n_clipped:
        events.append(
            EstimateEvent(
                "saturation",
                float(t[clipped][0]),
                f"{n_clipped} quasi-static samples clipped at the sensor's range "
                f"({'; '.join(notes)}) left out",
                {"n_samples": n_clipped},
            )
        )
    if n_static - n_clipped < 2:
        raise InsufficientDataError(
            f"only {n_static - n_clipped} of {n_static} quasi-static samples are "
            f"not clipped at the sensor's range ({'; '.join(notes)})"
        )
    if n_clipped:
        ok = ~clipped
        t, rows, labels = t[ok], rows[ok], labels[ok]
        y = np.ascontiguousarray(y.T[:, ok]).T  # channel-major, like the selection's
        quats = np.ascontiguousarray(quats.T[:, ok]).T
    labels, k_all = compact_labels(labels)
    labels, k_all, _ = split_dwells_at_steps(y, labels, k_all, rob, cfg.gravity_mps2)
    bounds = dwell_bounds(labels, k_all)
    g_s = gravity_sensor(quats, cfg.gravity_mps2)
    mass_scale = float(np.median(np.linalg.norm(y[:, :3], axis=1))) / cfg.gravity_mps2
    prior_mean, prior_prec = payload_prior(config, with_bias, mass_scale)
    g_med = np.stack([np.median(g_s[a:b], axis=0) for a, b in itertools.pairwise(bounds)])
    y_med = np.stack([np.median(y[a:b], axis=0) for a, b in itertools.pairwise(bounds)])
    theta0 = segment_median_start(
        design_matrices(g_med, with_bias),
        y_med,
        np.diff(bounds),
        prior_mean,
        prior_prec,
        cfg.force_noise_n,
        cfg.torque_noise_nm,
    )
    r0 = y  # the residuals overwrite the wrenches (the selection is consumed)
    subtract_prediction(r0, g_s, theta0, with_bias)
    keep = reject_within_dwell(r0, labels, k_all, t, rob)
    if int(keep.sum()) < 2:
        raise InsufficientDataError(
            f"only {int(keep.sum())} samples remain after outlier rejection"
        )
    kept = np.flatnonzero(keep)
    kept_labels, k = compact_labels(labels[kept])
    m = int(kept.shape[0])
    for arr in (r0, g_s):  # compacted in place, column by column (kept is increasing)
        for j in range(arr.shape[1]):
            col = arr[:, j]
            col[:m] = col[kept]
    summary = summarise_dwells(g_s[:m], r0[:m], theta0, kept_labels, k, rob, with_bias)
    del r0, g_s
    kept_bounds = dwell_bounds(kept_labels, k)
    t_kept = t[kept]
    t_first = t_kept[kept_bounds[:-1]]
    t_last = t_kept[kept_bounds[1:] - 1]

    # A payload change: only searched when the dwells disagree beyond the noise.
    blocks: NDArray[np.int64] | None = None
    sel_block = 0
    fit0 = fit_dwell_model(
        summary.A, summary.y, summary.noise_var, prior_mean, prior_prec, random_effect=False
    )
    if k >= 2 and _disagree(fit0.chi2_noise, fit0.dof, rob.dwell_disagreement_p):
        changes = find_payload_changes(
            summary.A, summary.y, summary.noise_var, prior_mean, prior_prec, rob
        )
        if changes:
            cuts = [0, *(c.first_dwell for c in changes), k]
            spans = list(itertools.pairwise(cuts))
            sizes = [int(summary.counts[a:b].sum()) for a, b in spans]
            pick = {"first": 0, "last": len(spans) - 1, "longest": int(np.argmax(sizes))}
            sel_block = pick[cfg.segment]
            lo, hi = spans[sel_block]
            blocks = np.searchsorted(cuts[1:-1], np.arange(k), side="right")
            for c in changes:
                t_c = 0.5 * (t_last[c.first_dwell - 1] + t_first[c.first_dwell])
                msg = (
                    f"payload changed at t = {t_c:.2f} s (mass {c.mass_before_kg:.3f} → "
                    f"{c.mass_after_kg:.3f} kg); the estimate is of the {cfg.segment} "
                    f"segment (t = {t_first[lo]:.2f}–{t_last[hi - 1]:.2f} s)"
                )
                events.append(
                    EstimateEvent(
                        "payload_change",
                        t_c,
                        msg,
                        {
                            "mass_before_kg": c.mass_before_kg,
                            "mass_after_kg": c.mass_after_kg,
                            "log_odds": c.log_odds,
                            "segment_start_s": float(t_first[lo]),
                            "segment_end_s": float(t_last[hi - 1]),
                        },
                    )
                )
    # The final fit: every dwell (after a change each payload has its own mass and COM,
    # the sensor's bias is shared), the selected payload reported.
    dwell_args = (summary.A, summary.y, summary.noise_var, prior_mean, prior_prec)
    fit = fit_dwell_model(*dwell_args, random_effect=False, payload_of_dwell=blocks)
    disagree = _disagree(fit.chi2_noise, fit.dof, rob.dwell_disagreement_p)
    if disagree and rob.dwell_random_effect:
        # Only dwells that disagree beyond the noise get a random effect: with agreeing
        # dwells its variance would be fitted to chance and inflate a clean posterior.
        fit = fit_dwell_model(*dwell_args, random_effect=True, payload_of_dwell=blocks)
    p = prior_mean.shape[0]
    cols = np.r_[np.arange(fit.theta.shape[0])[payload_columns(p, sel_block)], 4:p]
    theta, cov = fit.theta[cols], fit.cov[np.ix_(cols, cols)]
    information = spd_inverse(spd_inverse(fit.information)[np.ix_(cols, cols)])
    dwell_sel = np.ones(k, dtype=bool) if blocks is None else blocks == sel_block
    spread = np.sqrt(fit.psi)
    if disagree:
        worst = int(np.argmax(np.abs(fit.residual_z).max(axis=1)))
        t_worst = float(t_first[worst])
        msg = (
            f"dwells disagree beyond the noise (χ² {fit.chi2_noise:.4g} on "
            f"{fit.dof:.3g} dof, most at t = {t_worst:.2f} s): as if each pose's "
            f"orientation were off by {np.degrees(spread[0]):.2g}° and the bias wandered "
            f"{spread[1]:.2g} N / {spread[2]:.2g} N·m between dwells (calibration, "
            "drift); the covariance includes that spread"
            if rob.dwell_random_effect
            else f"dwells disagree beyond the noise (χ² {fit.chi2_noise:.4g} on "
            f"{fit.dof:.3g} dof, most at t = {t_worst:.2f} s); the covariance does not "
            "include it (RobustConfig.dwell_random_effect is off)"
        )
        events.append(
            EstimateEvent(
                "dwell_disagreement",
                t_worst,
                msg,
                {
                    "chi2": fit.chi2_noise,
                    "dof": fit.dof,
                    "orientation_std_rad": float(spread[0]),
                    "force_bias_std_n": float(spread[1]),
                    "torque_bias_std_nm": float(spread[2]),
                },
            )
        )
    in_segment = dwell_sel[kept_labels]
    used = kept[in_segment]
    used_mask = np.zeros(n_total, dtype=bool)
    used_mask[rows[used]] = True
    n_used = int(used.shape[0])
    dwell_quats = dwell_quaternions(quats, used, kept_labels[in_segment])
    sigma = summary.sigma
    diagnostics = FitDiagnostics(
        n_invalid=int(n_total - sel.n_valid),
        n_moving=sel.n_moving,
        n_outliers=int((~keep).sum()),
        force_noise_n=float(np.sqrt(np.mean(sigma[:3] ** 2))),
        torque_noise_nm=float(np.sqrt(np.mean(sigma[3:] ** 2))),
        autocorrelation=summary.autocorrelation,
        dwell_quats_wxyz=dwell_quats,
        samples_per_dwell=float(n_used) / max(len(dwell_quats), 1),
        iterations=None,
        n_saturated=n_clipped,
        n_other_segment=int((~in_segment).sum()),
        noise_std_per_axis=sigma,
        dwell_spread=spread,
    )
    return LogFit(
        theta,
        cov,
        information,
        prior_prec,
        n_total,
        n_used,
        diagnostics,
        used_mask,
        tuple(events),
    )


class LogFit(NamedTuple):
    """What the batch pipeline found, before the plausibility check."""

    theta: NDArray[np.float64]
    cov: NDArray[np.float64]
    information: NDArray[np.float64]
    prior_prec: NDArray[np.float64]
    n_samples: int
    n_used: int
    diagnostics: FitDiagnostics
    used_mask: NDArray[np.bool_]
    events: tuple[EstimateEvent, ...]


def _disagree(chi2: float, dof: float, p_value: float) -> bool:
    """Whether a χ² on ``dof`` degrees of freedom is significant at ``p_value``."""
    return dof >= 1.0 and float(special.chdtrc(dof, chi2)) < p_value


def plausibility_problem(fit: LogFit, limits: PlausibilityConfig) -> str | None:
    theta, cov = fit.theta, fit.cov
    com, _ = com_from_params(theta, cov)
    spread = fit.diagnostics.dwell_spread
    return check_plausible(
        float(theta[0]),
        float(np.sqrt(cov[0, 0])),
        com,
        np.zeros(3) if spread is None else spread,
        limits,
    ).problem
