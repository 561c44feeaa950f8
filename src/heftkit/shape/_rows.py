"""Training rows of the shape GP: kinds, and the rows one contact contributes (paper Sec. IV)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit._validation import as_array
from heftkit.shape.config import GPISConfig

__all__ = [
    "KIND_BOUNDARY",
    "KIND_CLOUD",
    "KIND_CONTACT",
    "KIND_FREE",
    "KIND_NORMAL",
    "KIND_TANGENT",
    "Rows",
    "block_rows",
    "contact_rows",
    "optional_points",
]

#: Row kinds of the training set.
KIND_BOUNDARY, KIND_CONTACT, KIND_NORMAL, KIND_TANGENT, KIND_CLOUD, KIND_FREE = range(6)


#: A block of training rows: inputs (k, 3), targets (k,), noise (k,), kinds (k,), contact ids.
Rows = tuple[
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.int8],
    NDArray[np.intp],
]


def block_rows(X: NDArray[np.float64], y: ArrayLike, noise: float, kind: int) -> Rows:
    """Rows of one kind and one noise level (not tied to a contact: id −1)."""
    k = X.shape[0]
    return (
        X,
        np.asarray(y, dtype=np.float64),
        np.full(k, noise),
        np.full(k, kind, dtype=np.int8),
        np.full(k, -1, dtype=np.intp),
    )


def contact_rows(
    x: NDArray[np.float64], nrm: NDArray[np.float64], first_index: int, cfg: GPISConfig
) -> Rows:
    """Rows of contacts x (m, 3) with outward unit normals (m, 3), contact-major order.

    Each contact gives φ(x) = 0 and φ(x ± εn) = ±ε (the paper), plus, with
    ``cfg.tangent_points``, φ = 0 at three points ``x + ε_t t`` on tangents 120° apart, which
    pin the tangential slope of φ so that ∇φ ∥ n at the contact.
    """
    from heftkit.shape._fused import contact_points  # numba: imported on first use

    eps = cfg.epsilon_m
    m = x.shape[0]
    X = contact_points(
        np.ascontiguousarray(x, dtype=np.float64),
        np.ascontiguousarray(nrm, dtype=np.float64),
        eps,
        eps * cfg.tangent_scale,
        cfg.tangent_points,
    )
    y = [0.0, eps, -eps]
    noise = [cfg.noise_contact, cfg.noise_normal, cfg.noise_normal]
    kind = [KIND_CONTACT, KIND_NORMAL, KIND_NORMAL]
    if cfg.tangent_points:
        y += [0.0] * 3
        noise += [cfg.noise_tangent] * 3
        kind += [KIND_TANGENT] * 3
    r = len(y)
    shape = (m, r)
    return (
        X,
        np.broadcast_to(np.array(y), shape).ravel(),
        np.broadcast_to(np.array(noise), shape).ravel(),
        np.broadcast_to(np.array(kind, dtype=np.int8), shape).ravel(),
        np.repeat(np.arange(first_index, first_index + m, dtype=np.intp), r),
    )


def optional_points(value: ArrayLike | None, name: str) -> NDArray[np.float64]:
    """An optional (k, 3) point array, empty (0, 3) when None."""
    if value is None:
        return np.zeros((0, 3))
    return as_array(value, (None, 3), name)
