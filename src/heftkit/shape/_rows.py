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

#: (cos, sin) of the three tangent-point directions, 120° apart.
_TANGENT_DIRS = ((1.0, 0.0), (-0.5, 0.5 * np.sqrt(3.0)), (-0.5, -0.5 * np.sqrt(3.0)))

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
    eps = cfg.epsilon_m
    m = x.shape[0]
    offsets = [np.zeros((m, 3)), eps * nrm, -eps * nrm]
    y = [0.0, eps, -eps]
    noise = [cfg.noise_contact, cfg.noise_normal, cfg.noise_normal]
    kind = [KIND_CONTACT, KIND_NORMAL, KIND_NORMAL]
    if cfg.tangent_points:
        helper = np.eye(3)[np.argmin(np.abs(nrm), axis=1)]
        t1 = np.cross(nrm, helper)
        t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
        t2 = np.cross(nrm, t1)
        et = eps * cfg.tangent_scale
        for c, s in _TANGENT_DIRS:
            offsets.append(et * (c * t1 + s * t2))
        y += [0.0] * 3
        noise += [cfg.noise_tangent] * 3
        kind += [KIND_TANGENT] * 3
    r = len(y)
    X = (x[:, None, :] + np.stack(offsets, axis=1)).reshape(m * r, 3)
    return (
        X,
        np.tile(y, m),
        np.tile(noise, m),
        np.tile(np.array(kind, dtype=np.int8), m),
        np.repeat(np.arange(first_index, first_index + m, dtype=np.intp), r),
    )


def optional_points(value: ArrayLike | None, name: str) -> NDArray[np.float64]:
    """An optional (k, 3) point array, empty (0, 3) when None."""
    if value is None:
        return np.zeros((0, 3))
    return as_array(value, (None, 3), name)
