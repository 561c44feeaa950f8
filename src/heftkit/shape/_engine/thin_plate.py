"""The thin-plate kernel, compiled: the one copy of its formula the engine's loops share.

:class:`~heftkit.shape._model.kernel.ThinPlateKernel` owns this form. Its ``params`` (the
tuple ``(R, σ_loc², 1/ℓ)``) travel to every loop, which turns them into constants once per call with
:func:`constants` and then evaluates the kernel per pair of points with :func:`value`,
:func:`excess` and :func:`grad_factor`. All four are numba functions inlined into the loops
(``inline="always"``: the formula compiles into each loop with the loop's fastmath flags, as
if written there, so there is no call per pair).

With ``s = ‖x − x'‖²`` and ``d = √s``:

    k(d) = s (d/6 − R/4) + R³/12 + σ_loc² q⁴ (5 − 4q)    (paper Eq. 3 + the local term)
    k(d) − k(0) = s (d/6 − R/4) + σ_loc² (q⁴ (5 − 4q) − 1)
    ∂k/∂x = [(d − R)/2 − 20 σ_loc² q³ / ℓ²] · (x − x')

with ``q = 1 − min(d/ℓ, 1)`` (Wendland's ψ_{3,1}; branch-free, so the loops still vectorise).
The paper's kernel has ``σ_loc² = 0`` and ``1/ℓ = 0`` (q = 1, every local term 0).

A new kernel gets a module of its own with these four functions (same signatures) and a
kernel class whose ``params`` they read; see docs/architecture.md.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["constants", "excess", "grad_factor", "value"]

#: The numba type of the kernel constants: (k(0), R/4, R, σ_loc², 1/ℓ, 20 σ_loc²/ℓ²).
Constants = tuple[float, float, float, float, float, float]


@njit(inline="always")
def constants(params: tuple[float, ...]) -> Constants:  # pragma: no cover - compiled
    """Constants for ``params = (R, σ_loc², 1/ℓ)``: ``(k(0), R/4, R, σ_loc², 1/ℓ, 20σ_loc²/ℓ²)``."""
    R, w, inv_l = params[0], params[1], params[2]
    return R**3 / 12.0 + w, R / 4.0, R, w, inv_l, 20.0 * w * inv_l * inv_l


@njit(inline="always")
def excess(s: float, c: Constants) -> float:  # pragma: no cover - compiled
    """``k(d) − k(0)`` at squared distance ``s``."""
    d = np.sqrt(s)
    q = 1.0 - min(d * c[4], 1.0)
    q2 = q * q
    out: float = s * (d * (1.0 / 6.0) - c[1]) + c[3] * (q2 * q2 * (5.0 - 4.0 * q) - 1.0)
    return out


@njit(inline="always")
def value(s: float, c: Constants) -> float:  # pragma: no cover - compiled
    """``k(d)`` at squared distance ``s``."""
    return excess(s, c) + c[0]


@njit(inline="always")
def grad_factor(d: float, c: Constants) -> float:  # pragma: no cover - compiled
    """``(1/d) dk/dd`` at distance ``d``: ``∂k/∂x = grad_factor · (x − x')``."""
    q = 1.0 - min(d * c[4], 1.0)
    return 0.5 * (d - c[2]) - c[5] * q * q * q
