"""A payload change in the middle of a dwell: a step in the wrench while the wrist is still.

Between dwells a change of payload is found by the dwell-level model
(:mod:`heftkit.estimation._change`), which compares dwell means. When the object is swapped
while the wrist holds still, the swap falls inside one dwell and its two halves would be
averaged into one mean (and the half that disagrees with the median rejected as "kicks").
So each dwell is first tested for a step: the two-segment likelihood ratio (CUSUM) of a
mean shift at the best split, on the samples standardised by a noise level from the first
differences (which a step does not inflate) and winsorised at ``RobustConfig.reject_sigma``
(a spike cannot make a step); its maximum must pass the threshold below. The split is
confirmed on medians: the per-channel median
shift must be significant (χ² with 6 dof, Bonferroni over the split points, at
``RobustConfig.dwell_disagreement_p``) and the force must change by at least
``min_payload_change_kg`` × g or the torque by |f| × ``min_com_change_m``, with
``step_min_samples`` on each side, and persist (each side's two halves differ by less than
half the step, in noise units). A confirmed step
splits the dwell in two; whether the payload changed there is then decided by the
dwell-level evidence like any change between dwells, and ``--segment`` splits there.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import special

from heftkit.estimation._config import RobustConfig
from heftkit.estimation._dwell import dwell_bounds

__all__ = ["split_dwells_at_steps"]

#: Median absolute deviation to standard deviation for Gaussian noise.
MAD_TO_STD = 1.4826
#: Variance of a sample median over that of the mean, Gaussian noise (π/2).
MEDIAN_VARIANCE_FACTOR = np.pi / 2.0
#: Channels of a wrench sample (f, τ).
N_CHANNELS = 6
#: The two halves of each side of a step may differ by at most this share of the step (in
#: noise units; else the "step" is a transient).
PERSISTENCE_SHARE = 0.5


def _halves(y: NDArray[np.float64]) -> NDArray[np.float64]:
    """Median of the second half of y (n, 6) minus that of the first (6,)."""
    h = y.shape[0] // 2
    return np.asarray(np.median(y[h:], axis=0) - np.median(y[:h], axis=0))


def _step_at(
    y: NDArray[np.float64], floor: NDArray[np.float64], rob: RobustConfig, gravity_mps2: float
) -> int | None:
    """Index of a confirmed step in one dwell's wrenches (n, 6), or None."""
    n = y.shape[0]
    m0 = rob.step_min_samples
    if n < 2 * m0:
        return None
    d = np.diff(y, axis=0)
    sigma = MAD_TO_STD * np.median(np.abs(d - np.median(d, axis=0)), axis=0) / np.sqrt(2.0)
    sigma = np.maximum(sigma, floor)
    z = np.clip((y - np.median(y, axis=0)) / sigma, -rob.reject_sigma, rob.reject_sigma)
    cs = np.cumsum(z, axis=0)
    tau = np.arange(m0, n - m0 + 1)
    left = cs[tau - 1] / tau[:, None]
    right = (cs[-1] - cs[tau - 1]) / (n - tau)[:, None]
    stat = (tau * (n - tau) / n)[:, None] * (left - right) ** 2
    total = stat.sum(axis=1)
    i_best = int(np.argmax(total))
    threshold = float(special.chdtri(N_CHANNELS, rob.dwell_disagreement_p / tau.shape[0]))
    if total[i_best] <= threshold:  # no candidate: the medians below are not needed
        return None
    best = int(tau[i_best])
    shift = np.median(y[best:], axis=0) - np.median(y[:best], axis=0)
    var = MEDIAN_VARIANCE_FACTOR * sigma**2 * (1.0 / best + 1.0 / (n - best))
    chi2 = float(np.sum(shift**2 / var))
    min_force_n = rob.min_payload_change_kg * gravity_mps2
    # The COM moving by Δc changes the torque by up to |f| Δc.
    min_torque_nm = float(np.linalg.norm(np.median(y[:, :3], axis=0))) * rob.min_com_change_m
    big = (
        float(np.linalg.norm(shift[:3])) >= min_force_n
        or float(np.linalg.norm(shift[3:])) >= min_torque_nm
    )
    # A step persists: each side's two halves agree (a kick or its wobble at one end of the
    # dwell is a transient, not a new payload).
    steady = all(
        float(np.linalg.norm(_halves(part) / sigma))
        < PERSISTENCE_SHARE * float(np.linalg.norm(shift / sigma))
        for part in (y[:best], y[best:])
    )
    return best if (chi2 > threshold and big and steady) else None


def split_dwells_at_steps(
    y: NDArray[np.float64],
    labels: NDArray[np.int64],
    k: int,
    rob: RobustConfig,
    gravity_mps2: float,
) -> tuple[NDArray[np.int64], int, list[int]]:
    """Split every dwell that holds a step in its wrench (see the module docstring).

    Parameters
    ----------
    y
        Wrenches (n, 6) of the quasi-static samples in time order, N and N·m.
    labels, k
        Dwell of each sample (n,), 0..k−1, non-decreasing, and the number of dwells.
    rob
        ``step_min_samples``, ``reject_sigma``, ``dwell_disagreement_p``,
        ``min_payload_change_kg``, noise floors; ``mid_dwell_change`` off skips the test.
    gravity_mps2
        Magnitude of gravity, m/s² (a mass change of Δm moves the force by Δm g).

    Returns
    -------
    labels, k, steps
        The new labels (n,) and number of dwells, and the first sample (index into y) of
        each new second half.
    """
    if not rob.mid_dwell_change:
        return labels, k, []
    floor = np.array([rob.min_force_noise_n] * 3 + [rob.min_torque_noise_nm] * 3)
    bounds = dwell_bounds(labels, k)
    steps = []
    for d in range(k):
        a, b = int(bounds[d]), int(bounds[d + 1])
        at = _step_at(y[a:b], floor, rob, gravity_mps2)
        if at is not None:
            steps.append(a + at)
    if not steps:
        return labels, k, []
    marks = np.zeros(labels.shape[0], dtype=np.int64)
    marks[np.asarray(steps)] = 1
    return labels + np.cumsum(marks), k + len(steps), steps
