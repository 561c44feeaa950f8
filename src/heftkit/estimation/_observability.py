"""Which directions of the COM and of the sensor bias the data actually constrain.

With one orientation, or small tilts, the COM along gravity cannot be seen and the bias
cannot be told from the mass and COM; the posterior then stays close to the prior in those
directions. These checks compare posterior and prior spread per principal direction and
word the result for the user.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["observability_warnings", "poorly_observed_directions"]


def poorly_observed_directions(
    cov: NDArray[np.float64], prior_var: NDArray[np.float64] | float, ratio: float, min_std: float
) -> list[tuple[NDArray[np.float64], float]]:
    """Principal directions (unit (3,), posterior std) of ``cov`` (3, 3) whose std exceeds
    both ``ratio`` × the prior std along that direction and ``min_std``."""
    vals, vecs = np.linalg.eigh(0.5 * (cov + cov.T))
    prior = np.broadcast_to(np.asarray(prior_var, dtype=float), (3,))
    out = []
    for k in range(3):
        v = vecs[:, k]
        std = float(np.sqrt(max(vals[k], 0.0)))
        prior_std = float(np.sqrt(v**2 @ prior))
        if std > min_std and std > ratio * prior_std:
            v = v * np.sign(v[np.argmax(np.abs(v))])
            out.append((v, std))
    return out


def _fmt(v: NDArray[np.float64]) -> str:
    return "[" + ", ".join(f"{x:+.2f}" for x in v) + "]"


def observability_warnings(
    com_cov: NDArray[np.float64],
    prior_com_var: float,
    *,
    theta_cov: NDArray[np.float64],
    prior_prec: NDArray[np.float64],
    with_bias: bool,
    ratio: float,
    min_std_m: float,
) -> list[str]:
    """Warnings naming poorly observed COM and bias directions (sensor frame)."""
    out = []
    for v, std in poorly_observed_directions(com_cov, prior_com_var, ratio, min_std_m):
        out.append(
            f"COM poorly observed along sensor-frame direction {_fmt(v)} (std {std:.3f} m): "
            "tilt the wrist about an axis perpendicular to it (see `heftkit next-pose`)"
        )
    if with_bias:
        prior_var = 1.0 / np.diag(prior_prec)
        for name, sl, unit in (("force", slice(4, 7), "N"), ("torque", slice(7, 10), "N·m")):
            block = theta_cov[sl, sl]
            for v, std in poorly_observed_directions(block, prior_var[sl], ratio, 0.0):
                out.append(
                    f"{name} bias poorly separated from the payload along {_fmt(v)} "
                    f"(std {std:.3g} {unit}, close to its prior): add dwell poses with larger tilts"
                )
    return out
