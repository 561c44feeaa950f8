"""Training rows of the shape GP: kinds, and the rows one contact contributes (paper Sec. IV)."""

from __future__ import annotations

import numpy as np
from numba import njit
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

#: cos and sin of the three tangent-point directions, 120° apart.
_TANGENT_COS = (1.0, -0.5, -0.5)
_TANGENT_SIN = (0.0, 0.5 * np.sqrt(3.0), -0.5 * np.sqrt(3.0))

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


@njit(cache=True, nogil=True)
def _contact_points(  # pragma: no cover - compiled
    x: NDArray[np.float64], nrm: NDArray[np.float64], eps: float, et: float, tangent: bool
) -> NDArray[np.float64]:
    """Training inputs of contacts x (m, 3) with unit normals (m, 3): per contact x, x + εn,
    x − εn and, with ``tangent``, ``x + ε_t (c t1 + s t2)`` for the three tangent directions;
    (m · r, 3). ``t1 = n × e`` (e the axis of n's smallest component, normalised),
    ``t2 = n × t1``. One compiled loop: the numpy version cost ~70 µs per contact, a fifth of
    a GPIS update."""
    m = x.shape[0]
    r = 6 if tangent else 3
    out = np.empty((m * r, 3))
    for i in range(m):
        n0, n1, n2 = nrm[i, 0], nrm[i, 1], nrm[i, 2]
        o = i * r
        for d in range(3):
            out[o, d] = x[i, d]
            out[o + 1, d] = x[i, d] + eps * nrm[i, d]
            out[o + 2, d] = x[i, d] - eps * nrm[i, d]
        if not tangent:
            continue
        a0, a1, a2 = abs(n0), abs(n1), abs(n2)
        if a0 <= a1 and a0 <= a2:  # n × e0
            u0, u1, u2 = 0.0, n2, -n1
        elif a1 <= a2:  # n × e1
            u0, u1, u2 = -n2, 0.0, n0
        else:  # n × e2
            u0, u1, u2 = n1, -n0, 0.0
        norm = np.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
        u0, u1, u2 = u0 / norm, u1 / norm, u2 / norm
        v0 = n1 * u2 - n2 * u1
        v1 = n2 * u0 - n0 * u2
        v2 = n0 * u1 - n1 * u0
        for t in range(3):
            c, s = _TANGENT_COS[t], _TANGENT_SIN[t]
            out[o + 3 + t, 0] = x[i, 0] + et * (c * u0 + s * v0)
            out[o + 3 + t, 1] = x[i, 1] + et * (c * u1 + s * v1)
            out[o + 3 + t, 2] = x[i, 2] + et * (c * u2 + s * v2)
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
    X = _contact_points(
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
