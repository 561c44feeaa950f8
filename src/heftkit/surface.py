"""The surface-model interface every stage shares: query (mean, variance, gradient, domain)
and update (contacts, free space).

An implicit surface φ follows the paper's convention (Sec. IV): ``φ < 0`` inside the object,
``> 0`` outside, zero on the surface, so the estimated **inward** normal is ``−∇μ/‖∇μ‖``.
Two protocols, one extending the other:

* :class:`SurfaceModel` — what planning, meshing and the shape metrics read: ``predict``
  (posterior mean μ, variance σ², gradient ∇μ at query points) and ``in_domain`` (where the
  prediction is valid; an analytic surface answers all True).
* :class:`UpdatableSurface` — a :class:`SurfaceModel` that also learns: ``add_contacts``
  (points on the surface with outward normals) and ``add_free`` (points outside the object).

:class:`heftkit.shape.GPIS` implements both; tests use analytic signed distances.
:func:`check_surface_model` is the conformance check a new implementation runs against
(``tests/test_surface.py`` runs it over every implementation in the repository).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit._validation import as_array, check_finite
from heftkit.errors import InvalidValueError, ShapeError

__all__ = [
    "SurfaceModel",
    "SurfacePrediction",
    "SurfaceSample",
    "UpdatableSurface",
    "check_prediction",
    "check_surface_model",
]

Array = NDArray[np.float64]

#: Relative step of the central differences :func:`check_surface_model` compares ∇μ with.
FD_STEP_M = 1e-5
#: Tolerance of that comparison, relative to max(1, ‖∇μ‖).
FD_TOLERANCE = 1e-4


class SurfacePrediction(Protocol):
    """A prediction at q query points: mean (q,), variance (q,) and gradient (q, 3)."""

    @property
    def mean(self) -> Array:
        """Posterior mean μ (q,) of φ."""
        ...

    @property
    def var(self) -> Array | None:
        """Posterior variance σ² (q,) of φ, m²; None when not asked for."""
        ...

    @property
    def grad(self) -> Array | None:
        """Gradient ∇μ (q, 3); None when not asked for."""
        ...


@runtime_checkable
class SurfaceModel(Protocol):
    """An implicit-surface model with a posterior, in one frame (metres)."""

    def predict(
        self, query_m: ArrayLike, *, return_var: bool = ..., return_grad: bool = ...
    ) -> SurfacePrediction:
        """Posterior of φ at ``query_m`` (q, 3): ``.mean`` (q,), ``.var`` (q,) if
        ``return_var``, ``.grad`` (q, 3) if ``return_grad``. Points must be in the domain."""
        ...

    def in_domain(self, query_m: ArrayLike) -> NDArray[np.bool_]:
        """Mask (q,) of the query points (q, 3) where :meth:`predict` is valid."""
        ...


@runtime_checkable
class UpdatableSurface(SurfaceModel, Protocol):
    """A surface model that takes new contacts and free-space points (e.g. a GPIS)."""

    def add_contacts(self, points_m: ArrayLike, normals: ArrayLike) -> object:
        """Condition on contacts (k, 3), m, with outward unit normals (k, 3)."""
        ...

    def add_free(self, points_m: ArrayLike) -> object:
        """Condition on points (k, 3), m, known to lie outside the object (φ > 0)."""
        ...


@dataclass(frozen=True)
class SurfaceSample:
    """Checked surface quantities at p points."""

    mean: Array
    """Implicit-function mean μ (p,)."""
    var: Array
    """Predictive variance σ² (p,), ≥ 0."""
    grad: Array
    """Gradient ∇μ (p, 3)."""


def check_prediction(
    mean: ArrayLike, var: ArrayLike | None, grad: ArrayLike | None, n: int
) -> SurfaceSample:
    """Validate raw prediction arrays for ``n`` points into a :class:`SurfaceSample`.

    Raises
    ------
    ShapeError
        A missing variance or gradient, or arrays of the wrong shape.
    InvalidValueError
        NaN/inf anywhere, or a negative variance.
    """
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


def check_surface_model(model: object, points_m: ArrayLike) -> SurfaceSample:
    """Conformance check of a :class:`SurfaceModel` implementation at ``points_m`` (p, 3).

    Checks that ``model`` has the protocol's methods, that ``in_domain`` returns a boolean
    mask (p,) that holds for every point given, that ``predict`` returns finite arrays of the
    right shapes with σ² ≥ 0, that asking for fewer outputs gives the same mean, and that ∇μ
    matches central differences of μ (step :data:`FD_STEP_M`, tolerance
    :data:`FD_TOLERANCE` relative to max(1, ‖∇μ‖)).

    Parameters
    ----------
    model
        The implementation under test.
    points_m : array_like, shape (p, 3)
        Query points inside the model's domain, m, at least :data:`FD_STEP_M` from any kink
        of μ.

    Returns
    -------
    SurfaceSample
        The checked prediction at the points.

    Raises
    ------
    ShapeError, InvalidValueError
        The first violation found, naming it.
    """
    if not isinstance(model, SurfaceModel):
        raise ShapeError(
            f"{type(model).__name__} is not a SurfaceModel: it needs predict() and in_domain()"
        )
    pts = as_array(points_m, (None, 3), "points_m")
    n = len(pts)
    mask = np.asarray(model.in_domain(pts))
    if mask.shape != (n,) or mask.dtype != np.bool_:
        raise ShapeError(f"in_domain must return a bool mask ({n},), got {mask.dtype} {mask.shape}")
    if not np.all(mask):
        raise InvalidValueError(
            f"check points must lie in the model's domain; point {int(np.argmin(mask))} does not"
        )
    full = model.predict(pts, return_var=True, return_grad=True)
    sample = check_prediction(full.mean, full.var, full.grad, n)
    lean = model.predict(pts, return_var=False, return_grad=False)
    lean_mean = np.asarray(lean.mean, dtype=np.float64).reshape(-1)
    if lean_mean.shape != (n,) or not np.allclose(lean_mean, sample.mean, rtol=1e-9, atol=1e-10):
        raise InvalidValueError("predict's mean changes with return_var/return_grad")
    fd = np.empty((n, 3))
    for axis in range(3):
        step = np.zeros(3)
        step[axis] = FD_STEP_M
        up = np.asarray(model.predict(pts + step, return_var=False).mean, dtype=np.float64)
        down = np.asarray(model.predict(pts - step, return_var=False).mean, dtype=np.float64)
        fd[:, axis] = (up - down) / (2 * FD_STEP_M)
    err = np.linalg.norm(fd - sample.grad, axis=1)
    scale = np.maximum(1.0, np.linalg.norm(sample.grad, axis=1))
    worst = int(np.argmax(err / scale))
    if err[worst] > FD_TOLERANCE * scale[worst]:
        raise InvalidValueError(
            f"∇μ disagrees with finite differences at point {worst}: "
            f"{sample.grad[worst].tolist()} vs {fd[worst].tolist()}"
        )
    return sample
