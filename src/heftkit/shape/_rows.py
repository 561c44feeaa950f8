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


def _cross(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Row-wise cross product of (m, 3) arrays (``np.cross`` costs ~25 µs of axis handling
    per call, a third of a one-contact update of the GPIS factor)."""
    out = np.empty_like(a)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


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
    r = 6 if cfg.tangent_points else 3
    offsets = np.empty((m, r, 3))
    offsets[:, 0] = 0.0
    offsets[:, 1] = eps * nrm
    offsets[:, 2] = -eps * nrm
    y = [0.0, eps, -eps]
    noise = [cfg.noise_contact, cfg.noise_normal, cfg.noise_normal]
    kind = [KIND_CONTACT, KIND_NORMAL, KIND_NORMAL]
    if cfg.tangent_points:
        helper = np.zeros((m, 3))
        helper[np.arange(m), np.argmin(np.abs(nrm), axis=1)] = 1.0
        t1 = _cross(nrm, helper)
        t1 /= np.sqrt(np.einsum("ij,ij->i", t1, t1))[:, None]
        t2 = _cross(nrm, t1)
        et = eps * cfg.tangent_scale
        for i, (c, s) in enumerate(_TANGENT_DIRS):
            offsets[:, 3 + i] = et * (c * t1 + s * t2)
        y += [0.0] * 3
        noise += [cfg.noise_tangent] * 3
        kind += [KIND_TANGENT] * 3
    X = (x[:, None, :] + offsets).reshape(m * r, 3)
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
