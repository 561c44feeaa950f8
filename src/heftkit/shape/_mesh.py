"""The zero level set of an implicit surface model as a triangle mesh, with per-vertex σ.

The posterior mean μ of the model is sampled on a regular grid over a box and its zero level
set extracted by marching cubes (Lorensen & Cline 1987; Lewiner et al. 2003, as implemented by
:func:`skimage.measure.marching_cubes`). The mean is evaluated only where the surface can
be: a coarse grid (every ``coarse_step``-th node) flags the coarse cells whose corners change
sign, the flags are dilated by one cell across each face, and the fine grid is evaluated in
the flagged cells only; elsewhere each node takes the value of its coarse cell's lower
corner, which has the sign of all that cell's corners, so no surface appears there. This is
a heuristic: a closed bubble of the surface that fits between coarse nodes without touching a
flagged cell is missed (at the default step of 3 nodes the tests and benchmark shapes give
the dense grid's mesh exactly, with 30-45 % of its mean evaluations). ``coarse_step=1``
evaluates every node. The predictive standard deviation σ is then evaluated at the mesh
vertices only.

The mesh is in the model's input frame (metres), its triangles face outwards (towards μ > 0),
the vertex attribute ``"sigma"`` holds σ (m) and the vertex colours map σ through a colour map
(warm = uncertain, as in the paper's Figs. 5-6), so PLY/GLB viewers show the uncertainty.
The colour scale is fixed, in metres (:func:`sigma_colours`: 0 → :data:`SIGMA_COLOUR_MAX_M`,
30 mm, clipped above), so that two meshes' colours compare; :attr:`MeshConfig.sigma_color_max_m`
changes it.

Files (:func:`export_mesh`): PLY and OBJ are in the model's frame (heftkit's z-up frames, e.g.
EE1); GLB follows glTF's convention that +y is up, so its vertices are rotated by
:data:`R_GLTF_FRAME` (x → x, z → y, y → −z) and standard viewers show the object upright.
:func:`read_mesh` reads any of the three back into the model's frame.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from numpy.typing import ArrayLike, NDArray
from scipy.ndimage import binary_dilation, generate_binary_structure

from heftkit._validation import as_array
from heftkit.errors import ConfigError, DataFormatError, InsufficientDataError, InvalidValueError
from heftkit.io._atomic import atomic_path
from heftkit.surface import SurfaceModel

__all__ = [
    "MESH_FORMATS",
    "R_GLTF_FRAME",
    "SIGMA_COLOURMAP",
    "SIGMA_COLOUR_MAX_M",
    "MeshConfig",
    "export_mesh",
    "extract_mesh",
    "grid_axes",
    "read_mesh",
    "sigma_colours",
]

#: File extensions :func:`export_mesh` writes.
MESH_FORMATS: tuple[str, ...] = (".ply", ".obj", ".glb")
#: σ drawn at the top of the colour map by default, m (larger σ is clipped to it). 30 mm: on
#: the catalogue objects probed with 15-40 touches, 95 % of the mesh vertices have σ below
#: 16-28 mm and the largest σ is 18-35 mm, so the scale spans measured (≈ 2 mm) to unknown.
SIGMA_COLOUR_MAX_M = 0.03
#: Matplotlib colour map of σ (dark = measured, bright = uncertain).
SIGMA_COLOURMAP = "inferno"
#: Rotation from a heftkit (z-up) frame to glTF's y-up axes: ``p_gltf = R_GLTF_FRAME @ p``
#: (x → x, z → y, y → −z; a −90° turn about x). Applied to GLB files only.
R_GLTF_FRAME: NDArray[np.float64] = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


@dataclass(frozen=True)
class MeshConfig:
    """Settings of :func:`extract_mesh`."""

    resolution: int = 64
    """Grid nodes along each axis; default 64 (a 64³ grid)."""
    coarse_step: int = 3
    """Spacing of the coarse pre-pass in fine nodes; 1 evaluates every node. Default 3."""
    chunk_points: int = 65_536
    """Query points per ``predict`` call (bounds memory for any model). Default 65536."""
    with_sigma: bool = True
    """Evaluate σ at the vertices (attribute ``"sigma"`` and vertex colours). Default True."""
    colormap: str = SIGMA_COLOURMAP
    """Matplotlib colour map for σ (low → high); default ``"inferno"``."""
    sigma_color_max_m: float | None = SIGMA_COLOUR_MAX_M
    """σ mapped to the top of the colour map, m (σ = 0 is the bottom; larger σ is clipped);
    default :data:`SIGMA_COLOUR_MAX_M` (0.03 m), the same for every mesh so colours compare.
    None maps the mesh's own largest σ to the top (colours then do not compare)."""
    max_grow: int = 3
    """When the solid (μ < 0) touches a side of the model's suggested box (``bounds_m`` not
    given), that side is moved out and the grid sampled again, at most this many times
    (0 = never); default 3. Needed when the touches
    cover only part of the object, so the estimate extends past the data box."""
    grow_fraction: float = 0.5
    """Each growth moves an offending side out by this fraction of the box's extent along
    that axis; default 0.5. A model with ``in_domain`` caps the box at its domain ball's
    bounding cube, and nodes outside the ball count as outside the solid."""

    def __post_init__(self) -> None:
        for name, low in (
            ("resolution", 4),
            ("coarse_step", 1),
            ("chunk_points", 1),
            ("max_grow", 0),
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < low:
                raise ConfigError(f"MeshConfig.{name} must be an integer >= {low}, got {value!r}")
        if not (np.isfinite(self.grow_fraction) and self.grow_fraction > 0):
            raise ConfigError(
                f"MeshConfig.grow_fraction must be finite and > 0, got {self.grow_fraction!r}"
            )
        from matplotlib import colormaps  # imported on use: keeps `import heftkit.shape` light

        if self.colormap not in colormaps:
            raise ConfigError(
                f"MeshConfig.colormap: unknown matplotlib colour map {self.colormap!r}"
            )
        if self.sigma_color_max_m is not None and not (
            np.isfinite(self.sigma_color_max_m) and self.sigma_color_max_m > 0
        ):
            raise ConfigError(
                "MeshConfig.sigma_color_max_m must be finite and > 0, "
                f"got {self.sigma_color_max_m!r}"
            )


def grid_axes(bounds_m: NDArray[np.float64], resolution: int) -> list[NDArray[np.float64]]:
    """The node coordinates along x, y, z: ``resolution`` evenly spaced values each, m."""
    return [np.linspace(bounds_m[0, a], bounds_m[1, a], resolution) for a in range(3)]


def _predict_mean(
    model: SurfaceModel, points: NDArray[np.float64], chunk: int
) -> NDArray[np.float64]:
    """μ at the points; points outside ``model.in_domain`` get +inf (outside)."""
    out = np.full(len(points), np.inf)
    ok = np.asarray(model.in_domain(points), dtype=bool)
    idx = np.flatnonzero(ok)
    for start in range(0, len(idx), chunk):
        rows = idx[start : start + chunk]
        pred = model.predict(points[rows], return_var=False, return_grad=False)
        out[rows] = np.asarray(pred.mean, dtype=float)
    return out


def _grid_points(axes: list[NDArray[np.float64]], idx: NDArray[np.intp]) -> NDArray[np.float64]:
    """Coordinates (k, 3) of grid nodes given as index triples (k, 3)."""
    return np.column_stack([axes[a][idx[:, a]] for a in range(3)])


def _sample_grid(
    model: SurfaceModel, axes: list[NDArray[np.float64]], cfg: MeshConfig
) -> NDArray[np.float64]:
    """φ's mean on the full grid, evaluated exactly near the surface (see module doc)."""
    n = cfg.resolution
    if cfg.coarse_step == 1 or n <= 2 * cfg.coarse_step:
        all_idx = np.indices((n, n, n)).reshape(3, -1).T
        return _predict_mean(model, _grid_points(axes, all_idx), cfg.chunk_points).reshape(n, n, n)
    ci = np.unique(np.r_[np.arange(0, n, cfg.coarse_step), n - 1])
    m = len(ci)
    cidx = np.stack(np.meshgrid(ci, ci, ci, indexing="ij"), axis=-1).reshape(-1, 3)
    coarse = _predict_mean(model, _grid_points(axes, cidx), cfg.chunk_points).reshape(m, m, m)
    positive = coarse > 0
    corners = [
        positive[i : m - 1 + i, j : m - 1 + j, k : m - 1 + k]
        for i in (0, 1)
        for j in (0, 1)
        for k in (0, 1)
    ]
    flagged = np.logical_or.reduce(corners) & ~np.logical_and.reduce(corners)
    flagged = binary_dilation(flagged, structure=generate_binary_structure(3, 1))
    # Fine node i lies in coarse cell lo[i]; a node on a coarse boundary also in cell hi[i].
    cell_lo = np.clip(np.searchsorted(ci, np.arange(n), side="right") - 1, 0, m - 2)
    on_boundary = np.isin(np.arange(n), ci[1:-1])
    cell_hi = np.where(on_boundary, cell_lo - 1, cell_lo)
    needed = np.zeros((n, n, n), dtype=bool)
    for a in (cell_lo, cell_hi):
        for b in (cell_lo, cell_hi):
            for c in (cell_lo, cell_hi):
                needed |= flagged[np.ix_(a, b, c)]
    # Outside the band, a coarse cell's corners share one sign: fill with its lower corner.
    values: NDArray[np.float64] = coarse[np.ix_(cell_lo, cell_lo, cell_lo)]
    fine_idx = np.argwhere(needed)
    values[needed] = _predict_mean(model, _grid_points(axes, fine_idx), cfg.chunk_points)
    return values


def _domain_cube(model: SurfaceModel) -> NDArray[np.float64] | None:
    """The bounding cube (2, 3) of the model's domain ball, if it exposes one."""
    try:
        center: NDArray[np.float64] = np.asarray(model.center_m_, dtype=np.float64)  # type: ignore[attr-defined]
        radius = float(model.domain_radius_m_)  # type: ignore[attr-defined]
    except AttributeError:
        return None
    return np.array([center - radius, center + radius])


def _grow(
    box: NDArray[np.float64],
    values: NDArray[np.float64],
    fraction: float,
    cap: NDArray[np.float64] | None,
) -> NDArray[np.float64] | None:
    """The box with each side where μ < 0 moved out, or None if no side can or need move."""
    new = box.copy()
    extent = box[1] - box[0]
    for axis in range(3):
        for side, face in ((0, 0), (1, -1)):
            if np.any(np.take(values, face, axis=axis) < 0):
                step = fraction * extent[axis]
                new[side, axis] += step if side else -step
    if cap is not None:
        new = np.array([np.maximum(new[0], cap[0]), np.minimum(new[1], cap[1])])
    return None if np.allclose(new, box, rtol=0.0, atol=1e-12) else new


def _colour_top_m(sigma_m: ArrayLike, config: MeshConfig | None = None) -> float:
    """The σ at the top of the colour map for these vertex σ (m) under ``config``, m."""
    cfg = config or MeshConfig()
    if cfg.sigma_color_max_m is not None:
        return float(cfg.sigma_color_max_m)
    s = np.asarray(sigma_m, dtype=np.float64)
    top = float(np.max(s)) if s.size else 0.0
    return top if top > 0 else SIGMA_COLOUR_MAX_M


def sigma_colours(
    sigma_m: ArrayLike,
    sigma_max_m: float = SIGMA_COLOUR_MAX_M,
    colormap: str = SIGMA_COLOURMAP,
) -> NDArray[np.uint8]:
    """RGBA vertex colours (n, 4) of σ on the fixed scale 0 → ``sigma_max_m``.

    The one σ colouring of heftkit (mesh files, ``heftkit shape --figure``, ``heftkit view``).

    Parameters
    ----------
    sigma_m : array_like, shape (n,)
        Posterior standard deviations, m, finite and ≥ 0.
    sigma_max_m
        σ at the top of the colour map, m, > 0 (default :data:`SIGMA_COLOUR_MAX_M`);
        larger σ is clipped to the top colour.
    colormap
        Matplotlib colour map name (default :data:`SIGMA_COLOURMAP`).

    Returns
    -------
    ndarray of uint8, shape (n, 4)
        RGBA, 0-255.

    Raises
    ------
    InvalidValueError
        A σ that is negative or not finite, or ``sigma_max_m`` ≤ 0.
    ConfigError
        An unknown colour map.
    """
    s = np.asarray(sigma_m, dtype=np.float64).reshape(-1)
    bad = ~np.isfinite(s) | (s < 0)
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise InvalidValueError(f"sigma_m must be finite and >= 0, got {s[i]!r} at index {i}")
    if not (np.isfinite(sigma_max_m) and sigma_max_m > 0):
        raise InvalidValueError(f"sigma_max_m must be finite and > 0, got {sigma_max_m!r}")
    from matplotlib import colormaps  # imported on use: keeps `import heftkit.shape` light

    if colormap not in colormaps:
        raise ConfigError(f"unknown matplotlib colour map {colormap!r}")
    rgba = colormaps[colormap](np.clip(s / sigma_max_m, 0.0, 1.0))
    return np.asarray(np.round(255 * np.asarray(rgba)), dtype=np.uint8).reshape(-1, 4)


def _colours(sigma: NDArray[np.float64], cfg: MeshConfig) -> NDArray[np.uint8]:
    return sigma_colours(sigma, _colour_top_m(sigma, cfg), cfg.colormap)


def extract_mesh(
    model: SurfaceModel,
    bounds_m: ArrayLike | None = None,
    config: MeshConfig | None = None,
) -> trimesh.Trimesh:
    """The zero level set of ``model``'s posterior mean inside a box, as a triangle mesh.

    Parameters
    ----------
    model
        A fitted implicit model with ``predict(query_m (q, 3), return_var, return_grad)``
        returning ``.mean`` (q,) and ``.var`` (q,) (φ > 0 outside, < 0 inside).
    bounds_m
        (2, 3) box [min, max] to mesh, m, used as given; None starts from
        ``model.bounds_m_`` (the GPIS's suggested meshing box) and grows it where the
        estimated solid reaches its sides (see :attr:`MeshConfig.max_grow`).
    config
        Grid resolution and σ colouring (:class:`MeshConfig` defaults when None).

    Returns
    -------
    trimesh.Trimesh
        Outward-facing triangles in the model's frame, m; ``vertex_attributes["sigma"]``
        (v,) posterior σ of φ at each vertex (m), and σ-coloured vertex colours, when
        ``config.with_sigma``.

    Raises
    ------
    InsufficientDataError
        If the mean has no zero crossing in the box (all inside or all outside).
    InvalidValueError
        If the box is degenerate or the model returns non-finite values.
    """
    cfg = config or MeshConfig()
    box = as_array(bounds_m if bounds_m is not None else model.bounds_m_, (2, 3), "bounds_m")  # type: ignore[attr-defined]
    if np.any(box[1] <= box[0]):
        raise InvalidValueError(f"bounds_m must have max > min on every axis, got {box.tolist()}")
    cap = _domain_cube(model)
    max_grow = cfg.max_grow if bounds_m is None else 0
    for attempt in range(max_grow + 1):
        axes = grid_axes(box, cfg.resolution)
        values = _sample_grid(model, axes, cfg)
        if np.any(np.isnan(values) | (values == -np.inf)):
            raise InvalidValueError("the model returned non-finite mean values on the grid")
        grown = _grow(box, values, cfg.grow_fraction, cap)
        if attempt == max_grow or grown is None:
            break
        box = grown
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        raise InsufficientDataError(
            f"no grid node of bounds {box.tolist()} is in the model's domain"
        )
    lo, hi = float(finite.min()), float(values.max())
    if not (lo < 0.0 < hi):
        raise InsufficientDataError(
            f"the implicit surface has no zero crossing in bounds {box.round(4).tolist()} "
            f"(mean ranges over [{lo:.4g}, {hi:.4g}] m); nothing to mesh"
        )
    values[~np.isfinite(values)] = max(float(finite.max()), 0.0) + 1.0  # outside the domain
    spacing = tuple(float(ax[1] - ax[0]) for ax in axes)
    from skimage.measure import marching_cubes  # imported on use (slow import)

    verts, faces, _, _ = marching_cubes(  # type: ignore[no-untyped-call]
        values, level=0.0, spacing=spacing, gradient_direction="descent"
    )
    # With gradient_direction="descent" skimage winds the triangles towards increasing φ,
    # i.e. outwards (checked by the tests through a positive enclosed volume).
    mesh = trimesh.Trimesh(vertices=verts + box[0], faces=faces, process=False)
    if cfg.with_sigma:
        pred = model.predict(np.asarray(mesh.vertices), return_var=True, return_grad=False)
        if pred.var is None:
            raise InvalidValueError("the model returned no variance although return_var=True")
        sigma = np.sqrt(np.maximum(np.asarray(pred.var, dtype=float), 0.0))
        mesh.vertex_attributes["sigma"] = sigma
        mesh.visual = trimesh.visual.ColorVisuals(mesh, vertex_colors=_colours(sigma, cfg))
    return mesh


def _mesh_suffix(path: str | os.PathLike[str]) -> str:
    suffix = Path(path).suffix.lower()
    if suffix not in MESH_FORMATS:
        raise ConfigError(
            f"unknown mesh format {Path(path).suffix or '(no extension)'!r} for {str(path)!r}; "
            f"valid: {', '.join(MESH_FORMATS)}"
        )
    return suffix


def _homogeneous(R: NDArray[np.float64]) -> NDArray[np.float64]:
    T = np.eye(4)
    T[:3, :3] = R
    return T


def export_mesh(mesh: trimesh.Trimesh, path: str | os.PathLike[str]) -> None:
    """Write ``mesh`` atomically as PLY, OBJ or GLB, chosen by the file extension.

    PLY keeps the ``"sigma"`` vertex attribute as a float property besides the colours; OBJ
    and GLB carry the σ colours. PLY and OBJ are written in the mesh's frame; GLB in glTF's
    y-up axes, ``R_GLTF_FRAME @ p`` (x → x, z → y, y → −z), so that viewers show a z-up
    object upright (:func:`read_mesh` turns it back). ``mesh`` itself is not changed.

    Raises
    ------
    ConfigError
        If the extension is not one of :data:`MESH_FORMATS`.
    """
    suffix = _mesh_suffix(path)
    with atomic_path(path, suffix=suffix) as tmp:
        if suffix == ".obj":
            mesh.export(tmp, file_type="obj", include_color=True, include_normals=True)
        elif suffix == ".glb":
            gltf = mesh.copy()
            gltf.apply_transform(_homogeneous(R_GLTF_FRAME))
            gltf.export(tmp, file_type="glb")
        else:
            mesh.export(tmp, file_type=suffix[1:])


def read_mesh(path: str | os.PathLike[str], *, process: bool = False) -> trimesh.Trimesh:
    """Read a mesh file in heftkit's (z-up) frame: a GLB or glTF is turned back from y-up.

    The inverse of :func:`export_mesh` for the geometry: the vertices of a ``.glb``/``.gltf``
    (y-up by the glTF convention) are rotated by ``R_GLTF_FRAME.T``; PLY, OBJ and any other
    format trimesh reads are returned as stored. ``process=True`` lets trimesh merge
    duplicate vertices and drop degenerate faces (default False: the vertices as stored).

    Raises
    ------
    DataFormatError
        If the file cannot be read as a mesh or holds no triangles.
    """
    try:
        mesh = trimesh.load(str(path), force="mesh", process=process)
    except Exception as exc:  # trimesh raises many unrelated types for bad files
        raise DataFormatError(f"{path}: not a readable mesh ({exc})") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise DataFormatError(f"{path}: no triangles in the mesh")
    if Path(path).suffix.lower() in (".glb", ".gltf"):
        mesh.apply_transform(_homogeneous(R_GLTF_FRAME.T))
    return mesh
