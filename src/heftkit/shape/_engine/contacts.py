"""The training inputs of contacts: each contact point, its two normal points and its three
tangent points, in one compiled loop (numba, cached to disk; loaded with the engine)."""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["contact_points"]


#: cos and sin of the three tangent-point directions of a contact, 120° apart.
_TANGENT_COS = (1.0, -0.5, -0.5)
_TANGENT_SIN = (0.0, 0.5 * np.sqrt(3.0), -0.5 * np.sqrt(3.0))


@njit(cache=True, nogil=True)
def contact_points(  # pragma: no cover - compiled
    x: NDArray[np.float64], nrm: NDArray[np.float64], eps: float, et: float, tangent: bool
) -> NDArray[np.float64]:
    """Training inputs of contacts x (m, 3) with unit normals (m, 3): per contact x, x + εn,
    x − εn and, with ``tangent``, ``x + ε_t (c t1 + s t2)`` for the three tangent directions;
    (m · r, 3). ``t1 = n × e`` (e the axis of n's smallest component, normalised),
    ``t2 = n × t1``. One compiled loop (the numpy version was a fifth of a GPIS update, see
    docs/benchmarks-gpis.md)."""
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
