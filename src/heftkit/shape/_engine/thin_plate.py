"""The thin-plate kernel, compiled: the one copy of its formula the engine's loops share.

:class:`~heftkit.shape._model.kernel.ThinPlateKernel` owns this form. Its ``params`` (the
tuple ``(R,)``) travel to every loop, which turns them into constants once per call with
:func:`constants` and then evaluates the kernel per pair of points with :func:`value`,
:func:`excess` and :func:`grad_factor`. All four are numba functions inlined into the loops
(``inline="always"``: the formula compiles into each loop with the loop's fastmath flags, as
if written there, so there is no call per pair).

With ``s = ‖x − x'‖²`` and ``d = √s``:

    k(d) = s (d/6 − R/4) + R³/12           (paper Eq. 3, written for few operations)
    k(d) − k(0) = s (d/6 − R/4)           (the loops that sum ``w_j k`` add ``k(0) Σ w`` once)
    ∂k/∂x = (d − R)/2 · (x − x')

A new kernel gets a module of its own with these four functions (same signatures) and a
kernel class whose ``params`` they read; see docs/architecture.md.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["constants", "excess", "grad_factor", "value"]

#: The numba type of the kernel constants: (k(0) = R³/12, R/4, R).
Constants = tuple[float, float, float]


@njit(inline="always")
def constants(params: tuple[float]) -> Constants:  # pragma: no cover - compiled
    """Constants of the kernel for ``params = (R,)``: ``(R³/12, R/4, R)``."""
    R = params[0]
    return R**3 / 12.0, R / 4.0, R


@njit(inline="always")
def excess(s: float, c: Constants) -> float:  # pragma: no cover - compiled
    """``k(d) − k(0)`` at squared distance ``s``."""
    out: float = s * (np.sqrt(s) * (1.0 / 6.0) - c[1])
    return out


@njit(inline="always")
def value(s: float, c: Constants) -> float:  # pragma: no cover - compiled
    """``k(d)`` at squared distance ``s``."""
    return excess(s, c) + c[0]


@njit(inline="always")
def grad_factor(d: float, c: Constants) -> float:  # pragma: no cover - compiled
    """``(1/d) dk/dd = (d − R)/2`` at distance ``d``: ``∂k/∂x = grad_factor · (x − x')``."""
    return 0.5 * (d - c[2])
