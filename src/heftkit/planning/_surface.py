"""Planning's reads of a surface model (:class:`heftkit.surface.SurfaceModel`): checked
mean, variance and gradient at the particles, and inward normals.

Planning does not import :mod:`heftkit.shape`; any :class:`~heftkit.surface.SurfaceModel`
will do (an analytic signed distance in the tests). The
implicit function follows the paper's convention (Sec. IV): ``μ < 0`` inside, ``> 0``
outside, so the estimated **inward** normal is ``−∇μ/‖∇μ‖``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from heftkit.surface import SurfaceModel, SurfaceSample, check_prediction

__all__ = ["evaluate_surface", "inward_normals"]

Array = NDArray[np.float64]


def evaluate_surface(model: SurfaceModel, points_m: Array) -> SurfaceSample:
    """Mean, variance and gradient of ``model`` at ``points_m`` (p, 3), checked for shape/NaN.

    Raises
    ------
    ShapeError, InvalidValueError
        If the model returns wrong shapes, NaN, or a negative variance.
    """
    pred = model.predict(points_m, return_var=True, return_grad=True)
    return check_prediction(pred.mean, pred.var, pred.grad, len(points_m))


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
