"""Cramér–Rao bounds of the static payload model: the best any unbiased estimator can do."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from heftkit._validation import as_array
from heftkit.estimation._linear_model import com_from_params, design_matrices, information

__all__ = ["cramer_rao_bound"]


def cramer_rao_bound(
    g_sensor_mps2: NDArray[np.float64],
    mass_kg: float,
    com_m: NDArray[np.float64],
    force_noise_n: float,
    torque_noise_nm: float,
    *,
    with_bias: bool = True,
) -> tuple[float, NDArray[np.float64]]:
    """CRB of the mass std (kg) and the COM covariance (3, 3) (m²).

    Parameters
    ----------
    g_sensor_mps2
        Gravity in the sensor frame at each static sample (n, 3), m/s².
    mass_kg, com_m
        True mass and COM (3,), sensor frame.
    force_noise_n, torque_noise_nm
        True white noise per axis.
    with_bias
        Whether the bias is unknown (estimated) too.

    Notes
    -----
    The Fisher information of the linear-Gaussian model is ``Σ A_iᵀ W A_i``; the COM bound
    follows by the delta method, exact to first order.
    """
    g = as_array(g_sensor_mps2, (None, 3), "g_sensor_mps2")
    com = as_array(com_m, (3,), "com_m")
    A = design_matrices(g, with_bias)
    W = np.array([force_noise_n**-2] * 3 + [torque_noise_nm**-2] * 3)
    fisher, _ = information(A, None, W)
    crb = np.linalg.pinv(fisher)
    theta = np.zeros(A.shape[2])
    theta[0] = mass_kg
    theta[1:4] = mass_kg * com
    _, com_cov = com_from_params(theta, crb)
    return float(np.sqrt(crb[0, 0])), com_cov
