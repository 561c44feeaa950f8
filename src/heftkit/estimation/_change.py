"""Detection of a payload change mid-log (the object put down and another picked up).

The sensor, and so its bias, stays; the mass and COM change between two dwells. For each
boundary between consecutive dwells the dwell-level model with a second payload from that
boundary on (:func:`~heftkit.estimation._dwell_model.with_payload_blocks`) is compared with
the one-payload model by their evidence (θ integrated over its prior, so the extra four
parameters pay their Occam factor; the per-dwell random effect is re-estimated in both, so
calibration errors do not count as a change). The best boundary is accepted when its log
evidence exceeds the one-payload model's by ``RobustConfig.payload_change_log_odds`` and
the mass changed by at least ``min_payload_change_kg`` (or the COM by ``min_com_change_m``);
each side is then searched again
(binary segmentation), so several changes are found.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from heftkit.estimation._config import RobustConfig
from heftkit.estimation._dwell_model import fit_dwell_model, payload_columns

__all__ = ["PayloadChange", "find_payload_changes"]


class PayloadChange(NamedTuple):
    """A detected change: the new payload is held from dwell ``first_dwell`` on."""

    first_dwell: int
    """Index of the first dwell with the new payload."""
    mass_before_kg: float
    """Mass before the change, kg."""
    mass_after_kg: float
    """Mass after the change, kg."""
    log_odds: float
    """Log evidence of the change over no change."""


def find_payload_changes(
    A: NDArray[np.float64],
    y: NDArray[np.float64],
    noise_var: NDArray[np.float64],
    prior_mean: NDArray[np.float64],
    prior_prec: NDArray[np.float64],
    rob: RobustConfig,
) -> list[PayloadChange]:
    """Payload changes between dwells, in time order.

    Parameters
    ----------
    A, y, noise_var
        Dwell means: design (k, 6, p), wrench (k, 6), noise variance (k, 6).
    prior_mean, prior_prec
        Gaussian prior of θ (p,), (p, p).
    rob
        Thresholds (``payload_change_log_odds``, ``min_payload_change_kg``,
        ``min_com_change_m``) and whether
        the random effect is modelled.
    """
    p = A.shape[2]
    found: list[PayloadChange] = []

    def search(lo: int, hi: int) -> None:
        if hi - lo < 2:
            return
        sl = slice(lo, hi)
        args = (A[sl], y[sl], noise_var[sl], prior_mean, prior_prec)
        base = fit_dwell_model(*args, random_effect=rob.dwell_random_effect)
        best: PayloadChange | None = None
        for j in range(1, hi - lo):
            blocks = (np.arange(hi - lo) >= j).astype(np.int64)
            fit = fit_dwell_model(
                *args, random_effect=rob.dwell_random_effect, payload_of_dwell=blocks
            )
            gain = fit.log_evidence - base.log_evidence
            th0, th1 = fit.theta[payload_columns(p, 0)], fit.theta[payload_columns(p, 1)]
            m0, m1 = float(th0[0]), float(th1[0])
            com_shift = float(np.linalg.norm(th1[1:4] / m1 - th0[1:4] / m0))
            if abs(m1 - m0) < rob.min_payload_change_kg and com_shift < rob.min_com_change_m:
                continue
            if best is None or gain > best.log_odds:
                best = PayloadChange(lo + j, m0, m1, gain)
        if best is None or best.log_odds < rob.payload_change_log_odds:
            return
        found.append(best)
        search(lo, best.first_dwell)
        search(best.first_dwell, hi)

    search(0, A.shape[0])
    return sorted(found, key=lambda c: c.first_dwell)
