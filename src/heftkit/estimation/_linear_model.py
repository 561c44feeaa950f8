"""The static wrench model, linear in (mass, mass × COM, force bias, torque bias).

At rest the payload exerts on the sensor, in the sensor frame,

    f = m g_s + b_f
    τ = c × (m g_s) + b_τ = −[g_s]× h + b_τ,      h = m c,

with ``g_s = R_world_sensorᵀ (0, 0, −g)``. Given the orientation, the wrench is linear in
θ = (m, h, b_f, b_τ), so a Gaussian prior on θ gives an exact Gaussian posterior (Bayesian
linear regression; Bishop, *Pattern Recognition and Machine Learning*, 2006, §3.3). The
mass and COM follow from θ by c = h/m, whose covariance is propagated to first order.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import linalg

from heftkit._validation import as_array

__all__ = [
    "N_PARAMS",
    "PARAMETER_NAMES",
    "channel_precision",
    "com_from_params",
    "design_matrices",
    "fill_gravity_entries",
    "information",
    "parameter_names",
    "spd_inverse",
    "spd_solve",
]

#: Names of θ's entries when the bias is estimated.
PARAMETER_NAMES: tuple[str, ...] = (
    "mass_kg",
    "mass_com_x_kg_m",
    "mass_com_y_kg_m",
    "mass_com_z_kg_m",
    "force_bias_x_n",
    "force_bias_y_n",
    "force_bias_z_n",
    "torque_bias_x_nm",
    "torque_bias_y_nm",
    "torque_bias_z_nm",
)

#: Number of parameters with (True) and without (False) bias.
N_PARAMS = {True: 10, False: 4}


def parameter_names(with_bias: bool) -> tuple[str, ...]:
    """Names of θ's entries."""
    return PARAMETER_NAMES[: N_PARAMS[with_bias]]


def channel_precision(force_noise_n: float, torque_noise_nm: float) -> NDArray[np.float64]:
    """Diagonal of the per-sample precision W (6,): 1/σ_f² on force, 1/σ_τ² on torque."""
    return np.array([force_noise_n**-2] * 3 + [torque_noise_nm**-2] * 3)


def design_matrices(g_sensor_mps2: NDArray[np.float64], with_bias: bool) -> NDArray[np.float64]:
    """Stacked design matrices A_i (n, 6, p) with ``(f_i, τ_i) = A_i θ`` at rest.

    Parameters
    ----------
    g_sensor_mps2
        Gravity vectors in the sensor frame (n, 3), m/s².
    with_bias
        Include the six bias parameters (p = 10) or not (p = 4).
    """
    g = as_array(g_sensor_mps2, (None, 3), "g_sensor_mps2")
    A = np.zeros((g.shape[0], 6, N_PARAMS[with_bias]))
    if with_bias:
        A[:, 0:3, 4:7] = np.eye(3)
        A[:, 3:6, 7:10] = np.eye(3)
    fill_gravity_entries(A, g)
    return A


# The gravity-dependent entries of A(g): (row, column, component of g, sign). Rows 0–2 are
# the force m g; rows 3–5 the torque −[g]× h (columns 1–3 hold h = m c).
_GRAVITY_ENTRIES = (
    (0, 0, 0, 1.0),
    (1, 0, 1, 1.0),
    (2, 0, 2, 1.0),
    (3, 2, 2, 1.0),
    (3, 3, 1, -1.0),
    (4, 1, 2, -1.0),
    (4, 3, 0, 1.0),
    (5, 1, 1, 1.0),
    (5, 2, 0, -1.0),
)
_G_ROW, _G_COL, _G_SRC = (np.array([e[k] for e in _GRAVITY_ENTRIES]) for k in range(3))
_G_SIGN = np.array([e[3] for e in _GRAVITY_ENTRIES])


def fill_gravity_entries(A: NDArray[np.float64], g_sensor_mps2: NDArray[np.float64]) -> None:
    """Write the gravity-dependent entries of design matrices in place.

    The one place the static model's ``(f, τ) = A(g) θ`` is spelled out (the table
    ``_GRAVITY_ENTRIES``): the force rows ``m g`` and the torque rows ``−[g]× h``. The bias
    columns (identity blocks) do not depend on gravity and are left as they are, so the
    online update rewrites one preallocated A per sample with a single scatter (≈ 1 µs).

    Parameters
    ----------
    A
        Design matrices (..., 6, p), overwritten at the gravity entries of columns 0–3.
    g_sensor_mps2
        Gravity in the sensor frame (..., 3), m/s², unchecked (callers validate).
    """
    A[..., _G_ROW, _G_COL] = g_sensor_mps2[..., _G_SRC] * _G_SIGN


def information(
    A: NDArray[np.float64],
    y: NDArray[np.float64] | None,
    precision_diag: NDArray[np.float64],
    weights: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """Data information ``Σ w_i A_iᵀ W A_i`` (p, p) and vector ``Σ w_i A_iᵀ W y_i`` (p,).

    Parameters
    ----------
    A
        Design matrices (n, 6, p).
    y
        Wrenches (n, 6) ordered (f, τ), or None to skip the vector.
    precision_diag
        Diagonal of W (6,): 1/σ² per channel.
    weights
        Per-sample precision multipliers w_i (n,); ones if None.
    """
    w = np.ones(A.shape[0]) if weights is None else weights
    WA = A * (precision_diag[None, :, None] * w[:, None, None])
    info = np.einsum("nki,nkj->ij", WA, A, optimize=True)
    vec = None if y is None else np.einsum("nki,nk->i", WA, y, optimize=True)
    return info, vec


def com_from_params(
    theta_in: NDArray[np.floating[Any]], cov_in: NDArray[np.floating[Any]]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """COM c = h/m (3,) and its first-order covariance (3, 3) from θ and Cov(θ).

    The Jacobian of c with respect to (m, h) is ``[−h/m², I/m]``.
    """
    theta = np.asarray(theta_in, dtype=np.float64)
    cov = np.asarray(cov_in, dtype=np.float64)
    m = float(theta[0])
    h = theta[1:4]
    J = np.zeros((3, theta.shape[0]))
    J[:, 0] = -h / m**2
    J[:, 1:4] = np.eye(3) / m
    return h / m, J @ cov @ J.T


def _scaled_cholesky(
    H: NDArray[np.float64],
) -> tuple[NDArray[np.float64], tuple[NDArray[np.float64], bool]]:
    d = 1.0 / np.sqrt(np.diag(H))
    return d, linalg.cho_factor(H * d[:, None] * d[None, :])


def spd_solve(H: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Solve ``H x = b`` for a symmetric positive definite H (p, p).

    Jacobi-scaled Cholesky: the prior (kg², (kg·m)², N², (N·m)²) and the data make entries
    of H differ by many orders of magnitude; scaling to a unit diagonal first keeps the
    factorisation accurate. Raises ``numpy.linalg.LinAlgError`` if H is not positive definite.
    """
    d, cho = _scaled_cholesky(H)
    return np.asarray(d * linalg.cho_solve(cho, d * b))


def spd_inverse(H: NDArray[np.float64]) -> NDArray[np.float64]:
    """Inverse of a symmetric positive definite H (p, p), Jacobi-scaled (see spd_solve)."""
    d, cho = _scaled_cholesky(H)
    inv = linalg.cho_solve(cho, np.eye(H.shape[0]))
    return np.asarray(inv * d[:, None] * d[None, :])
