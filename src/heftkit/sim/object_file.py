"""Objects from files (``OBJ.json``): a user adds an object to the simulator without code.

The JSON names a mesh (STL, OBJ or PLY in metres, a path relative to the JSON's folder),
the mass, an optional COM and the operator grasps, all in the mesh's frame (format:
``docs/formats-object.md``). :func:`load_object_file` returns the same
:class:`~heftkit.sim.objects.SimObject` as the catalogue, so file objects run through the
same behaviour; any departure from the format raises :class:`~heftkit.errors.DataFormatError`
naming the file, the field and the problem.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import trimesh
from numpy.typing import NDArray

from heftkit.errors import DataFormatError
from heftkit.sim.objects import Grasp, SimObject

__all__ = [
    "APPROACH_MIN_COS",
    "GRASP_SURFACE_TOLERANCE_M",
    "MESH_SUFFIXES",
    "load_object_file",
]

#: Mesh formats accepted (lower-case suffixes).
MESH_SUFFIXES: tuple[str, ...] = (".stl", ".obj", ".ply")
#: A grasp point may lie at most this far from the mesh surface, m.
GRASP_SURFACE_TOLERANCE_M = 0.005
#: An approach must point into the object: its cosine with the inward surface normal at the
#: grasp point must be at least this (about 78° off the normal at most).
APPROACH_MIN_COS = 0.2
#: Fields a file may hold.
_FIELDS = ("name", "mesh", "mass_kg", "com_m", "grasps", "description")


def _fail(path: Path, field: str, problem: str) -> DataFormatError:
    return DataFormatError(f"{path}: field {field!r}: {problem}")


def _vector(path: Path, field: str, value: Any) -> NDArray[np.float64]:
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise _fail(path, field, f"must be 3 numbers, got {value!r}") from None
    if v.shape != (3,) or not np.isfinite(v).all():
        raise _fail(path, field, f"must be 3 finite numbers, got {value!r}")
    return v


def _load_mesh(path: Path, value: Any) -> trimesh.Trimesh:
    if not isinstance(value, str) or not value:
        raise _fail(path, "mesh", f"must be a file name, got {value!r}")
    mesh_path = path.parent / value
    if mesh_path.suffix.lower() not in MESH_SUFFIXES:
        raise _fail(path, "mesh", f"{value!r} must be one of {', '.join(MESH_SUFFIXES)}")
    if not mesh_path.is_file():
        raise _fail(path, "mesh", f"file {mesh_path} not found")
    try:
        mesh = trimesh.load(mesh_path, force="mesh")
    except Exception as exc:  # trimesh raises many types on a corrupt file
        raise _fail(path, "mesh", f"cannot read {mesh_path}: {exc}") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise _fail(path, "mesh", f"{mesh_path} holds no triangles")
    if not mesh.is_watertight:
        raise _fail(path, "mesh", f"{mesh_path} is not watertight (a closed solid is needed)")
    if mesh.volume < 0:
        mesh.invert()
    if not mesh.volume > 0:
        raise _fail(path, "mesh", f"{mesh_path} encloses no volume")
    return mesh


def _grasps(path: Path, value: Any, mesh: trimesh.Trimesh) -> tuple[Grasp, ...]:
    if not isinstance(value, list) or not value:
        raise _fail(path, "grasps", "must be a non-empty list of {point_m, approach}")
    out = []
    for i, g in enumerate(value):
        field = f"grasps[{i}]"
        if not isinstance(g, dict) or not {"point_m", "approach"} <= set(g):
            raise _fail(path, field, f"must hold 'point_m' and 'approach', got {g!r}")
        point = _vector(path, f"{field}.point_m", g["point_m"])
        approach = _vector(path, f"{field}.approach", g["approach"])
        size = float(np.linalg.norm(approach))
        if size == 0:
            raise _fail(path, f"{field}.approach", "must be non-zero")
        approach = approach / size
        closest, dist, tri = mesh.nearest.on_surface(point[None])
        if dist[0] > GRASP_SURFACE_TOLERANCE_M:
            raise _fail(
                path,
                f"{field}.point_m",
                f"{point.tolist()} is {dist[0] * 1000:.1f} mm from the surface "
                f"(at most {GRASP_SURFACE_TOLERANCE_M * 1000:.0f} mm)",
            )
        inward = -np.asarray(mesh.face_normals[tri[0]], dtype=float)
        cos = float(approach @ inward)
        if cos < APPROACH_MIN_COS:
            raise _fail(
                path,
                f"{field}.approach",
                f"{approach.round(3).tolist()} does not point into the object (cosine "
                f"{cos:.2f} with the inward normal, at least {APPROACH_MIN_COS} needed)",
            )
        label = str(g.get("label", f"grasp {i}"))
        out.append(Grasp(np.asarray(closest[0], dtype=float), approach, label))
    return tuple(out)


def load_object_file(path: str | Path) -> SimObject:
    """The object described by an ``OBJ.json`` file (see ``docs/formats-object.md``).

    Raises
    ------
    DataFormatError
        The file is missing or not JSON, a field is missing, unknown or invalid: the mesh
        missing, unreadable or not watertight, ``mass_kg`` ≤ 0, ``com_m`` outside the mesh's
        bounding box, a grasp point more than 5 mm from the surface or an approach not
        pointing into the object. The message names the file, the field and the problem.
    """
    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise DataFormatError(f"{p}: file not found") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise DataFormatError(f"{p}: not valid JSON: {exc}") from None
    if not isinstance(data, dict):
        raise DataFormatError(f"{p}: must hold a JSON object, got {type(data).__name__}")
    unknown = sorted(set(data) - set(_FIELDS))
    if unknown:
        raise _fail(p, unknown[0], f"unknown field; valid fields: {', '.join(_FIELDS)}")
    for required in ("name", "mesh", "mass_kg", "grasps"):
        if required not in data:
            raise _fail(p, required, "missing")
    name = data["name"]
    if not isinstance(name, str) or not name.strip():
        raise _fail(p, "name", f"must be a non-empty string, got {name!r}")
    mass = data["mass_kg"]
    if isinstance(mass, bool) or not isinstance(mass, int | float) or not np.isfinite(mass):
        raise _fail(p, "mass_kg", f"must be a number, got {mass!r}")
    if not mass > 0:
        raise _fail(p, "mass_kg", f"must be > 0, got {mass!r}")
    mesh = _load_mesh(p, data["mesh"])
    if data.get("com_m") is None:
        com = np.asarray(mesh.center_mass, dtype=float)
    else:
        com = _vector(p, "com_m", data["com_m"])
        lo, hi = mesh.bounds
        if np.any(com < lo) or np.any(com > hi):
            raise _fail(
                p,
                "com_m",
                f"{com.tolist()} lies outside the mesh's bounding box "
                f"{np.round(lo, 4).tolist()} .. {np.round(hi, 4).tolist()}",
            )
    grasps = _grasps(p, data["grasps"], mesh)
    return SimObject(
        name=name,
        description=str(data.get("description", f"from {p.name}")),
        parts=(),
        mesh=mesh,
        mass_kg=float(mass),
        com_m=com,
        grasp_point_m=grasps[0].point_m.copy(),
        grasp_normal=-grasps[0].approach.copy(),
        grasps=grasps,
    )
