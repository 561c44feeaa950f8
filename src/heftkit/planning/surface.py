"""What planning needs from a shape model: the Protocol a GPIS (or any implicit surface) meets.

Planning does not import :mod:`heftkit.shape`; any object with a ``predict`` like
:class:`heftkit.shape.GPIS`'s will do (an analytic signed distance in the tests). The
implicit function follows the paper's convention (Sec. IV): ``μ < 0`` inside, ``> 0``
outside, so the estimated **inward** normal is ``−∇μ/‖∇μ‖``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit._validation import check_finite
from heftkit.errors import InvalidValueError, ShapeError

__all__ = [
    "DomainAware",
    "SurfaceModel",
    "SurfacePrediction",
    "SurfaceSample",
    "check_prediction",
    "evaluate_surface",
    "inward_normals",
]

Array = NDArray[np.float64]


class SurfacePrediction(Protocol):
    """A prediction at q query points: mean (q,), variance (q,) and gradient (q, 3)."""

    @property
    def mean(self) -> Array: ...

    @property
    def var(self) -> Array | None: ...

    @property
    def grad(self) -> Array | None: ...


class SurfaceModel(Protocol):
    """An implicit-surface model with a posterior: ``predict(query_m (q, 3), ...)``."""

    def predict(
        self, query_m: ArrayLike, *, return_var: bool = ..., return_grad: bool = ...
    ) -> SurfacePrediction: ...


@runtime_checkable
class DomainAware(Protocol):
    """A surface model that knows where its prediction is valid."""

    def in_domain(self, query_m: ArrayLike) -> NDArray[np.bool_]: ...


@dataclass(frozen=True)
class SurfaceSample:
    """Checked surface quantities at p particles."""

    mean: Array
    """Implicit-function mean μ (p,)."""
    var: Array
    """Predictive variance σ² (p,), ≥ 0."""
    grad: Array
    """Gradient ∇μ (p, 3)."""


def evaluate_surface(model: SurfaceModel, points_m: Array) -> SurfaceSample:
    """Mean, variance and gradient of ``model`` at ``points_m`` (p, 3), checked for shape/NaN.

    Raises
    ------
    ShapeError, InvalidValueError
        If the model returns wrong shapes, NaN, or a negative variance.
    """
    pred = model.predict(points_m, return_var=True, return_grad=True)
    return check_prediction(pred.mean, pred.var, pred.grad, len(points_m))


def check_prediction(
    mean: ArrayLike, var: ArrayLike | None, grad: ArrayLike | None, n: int
) -> SurfaceSample:
    """Validate raw prediction arrays for ``n`` points into a :class:`SurfaceSample`."""
    if var is None or grad is None:
        raise ShapeError("the surface model must return a variance and a gradient")
    mu = np.asarray(mean, dtype=np.float64).reshape(-1)
    v = np.asarray(var, dtype=np.float64).reshape(-1)
    g = np.asarray(grad, dtype=np.float64)
    if mu.shape != (n,) or v.shape != (n,) or g.shape != (n, 3):
        raise ShapeError(
            f"surface prediction for {n} points has mean {mu.shape}, var {v.shape}, "
            f"grad {g.shape}; expected ({n},), ({n},), ({n}, 3)"
        )
    for arr, name in ((mu, "surface mean"), (v, "surface variance"), (g, "surface gradient")):
        check_finite(arr, name)
    if np.any(v < 0):
        raise InvalidValueError(f"surface variance must be >= 0, got min {v.min()!r}")
    return SurfaceSample(mean=mu, var=v, grad=g)


def inward_normals(grad: Array, min_gradient: float) -> tuple[Array, NDArray[np.bool_]]:
    """Unit inward normals ``−∇μ/‖∇μ‖`` (p, 3) and a mask (p,) of usable ones.

    Where ``‖∇μ‖ < min_gradient`` there is no direction; those rows are set to a placeholder
    unit vector (+z) and flagged False.
    """
    length = np.linalg.norm(grad, axis=1)
    ok = length >= min_gradient
    out = np.zeros_like(grad)
    out[:, 2] = 1.0
    out[ok] = -grad[ok] / length[ok, None]
    return out, ok
