"""Shapes and colours the view draws, as plain arrays (no viser): ellipsoids, arrows,
frame orientations, σ and score colour ramps. Everything is in the EE1 frame, metres."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit._validation import as_array
from heftkit.errors import InvalidValueError

__all__ = [
    "HIGH_COLOUR",
    "LOW_COLOUR",
    "arrow_segments",
    "ellipsoid_mesh",
    "ramp_colours",
    "wxyz_with_z_along",
]

Array = NDArray[np.float64]

#: Colour (RGB, 0–255) of the low end of a ramp: small σ, a poor score.
LOW_COLOUR = np.array([40.0, 90.0, 220.0])
#: Colour of the high end of a ramp: large σ, a good score.
HIGH_COLOUR = np.array([230.0, 60.0, 40.0])
#: Unit icosahedron refinements of an ellipsoid mesh (2: 320 faces).
ELLIPSOID_SUBDIVISIONS = 2


def _unit_sphere(subdivisions: int) -> tuple[Array, NDArray[np.int64]]:
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=subdivisions, radius=1.0)
    return np.asarray(sphere.vertices, dtype=float), np.asarray(sphere.faces, dtype=np.int64)


def ellipsoid_mesh(
    center_m: ArrayLike,
    cov_m2: ArrayLike,
    k_sigma: float,
    subdivisions: int = ELLIPSOID_SUBDIVISIONS,
) -> tuple[Array, NDArray[np.int64]]:
    """The ``k_sigma`` ellipsoid of a 3-D Gaussian as a triangle mesh.

    Parameters
    ----------
    center_m
        Mean (3,), m.
    cov_m2
        Covariance (3, 3), m²; symmetric positive semi-definite (negative eigenvalues
        from round-off are clipped to 0).
    k_sigma
        Radius in standard deviations (> 0): 1 and 3 for the COM's 1σ/3σ shells.
    subdivisions
        Icosphere refinements.

    Returns
    -------
    vertices : ndarray (v, 3)
        m.
    faces : ndarray (f, 3)
        Vertex indices.

    Raises
    ------
    InvalidValueError
        ``k_sigma`` ≤ 0 or a covariance that is not symmetric.
    """
    c = as_array(center_m, (3,), "center_m")
    cov = as_array(cov_m2, (3, 3), "cov_m2")
    if not k_sigma > 0:
        raise InvalidValueError(f"k_sigma must be > 0, got {k_sigma}")
    if not np.allclose(cov, cov.T, rtol=1e-6, atol=1e-12):
        raise InvalidValueError(f"cov_m2 must be symmetric, got {cov.tolist()}")
    eigval, eigvec = np.linalg.eigh(cov)
    axes = eigvec * (k_sigma * np.sqrt(np.clip(eigval, 0.0, None)))
    unit, faces = _unit_sphere(subdivisions)
    return c + unit @ axes.T, faces


def arrow_segments(origins_m: ArrayLike, vectors: ArrayLike, scale: float) -> Array:
    """Arrows from ``origins_m`` (n, 3) along ``vectors`` (n, 3) × ``scale``: (n, 2, 3)."""
    o = np.atleast_2d(np.asarray(origins_m, dtype=float))
    v = np.atleast_2d(np.asarray(vectors, dtype=float))
    o = as_array(o, (None, 3), "origins_m")
    v = as_array(v, (len(o), 3), "vectors")
    return np.stack([o, o + scale * v], axis=1)


def wxyz_with_z_along(direction: ArrayLike) -> Array:
    """A unit quaternion (w, x, y, z) rotating the frame's z axis onto ``direction`` (3,).

    Raises
    ------
    InvalidValueError
        A zero direction.
    """
    d = as_array(direction, (3,), "direction")
    n = float(np.linalg.norm(d))
    if not n > 0:
        raise InvalidValueError(f"direction must be non-zero, got {d.tolist()}")
    z = d / n
    # an x axis orthogonal to z, from whichever world axis is farthest from z (stable)
    ref = np.eye(3)[int(np.argmin(np.abs(z)))]
    x = np.cross(ref, z)
    x /= np.linalg.norm(x)
    R = np.column_stack([x, np.cross(z, x), z])
    from scipy.spatial.transform import Rotation

    x_, y_, z_, w_ = Rotation.from_matrix(R).as_quat()  # scipy's order is (x, y, z, w)
    return np.array([w_, x_, y_, z_], dtype=float)


def ramp_colours(
    values: ArrayLike, lo: float | None = None, hi: float | None = None
) -> NDArray[np.uint8]:
    """RGB colours (n, 3) from :data:`LOW_COLOUR` at ``lo`` to :data:`HIGH_COLOUR` at ``hi``.

    ``lo``/``hi`` default to the values' range; non-finite values get the low colour.
    """
    v = np.asarray(values, dtype=float).reshape(-1)
    finite = v[np.isfinite(v)]
    a = float(finite.min()) if lo is None and finite.size else (lo or 0.0)
    b = float(finite.max()) if hi is None and finite.size else (hi if hi is not None else 1.0)
    span = b - a if b > a else 1.0
    t = np.clip(np.where(np.isfinite(v), (v - a) / span, 0.0), 0.0, 1.0)
    rgb = LOW_COLOUR + t[:, None] * (HIGH_COLOUR - LOW_COLOUR)
    return np.asarray(np.round(rgb), dtype=np.uint8)
