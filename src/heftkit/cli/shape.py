"""``heftkit shape CONTACTS.csv --out MESH.ply``: the GPIS zero-level-set mesh of touches.

Reads CONTACTS.csv (``docs/formats-contacts.md``), fits the GP implicit surface to the
contacts and free-space points, meshes the zero level set (format by the extension of
``--out``: .ply, .obj, .glb) in the same frame as the CSV, and optionally writes a summary
JSON (points used, kernel range R, meshing bounds, mean surface σ). More than
``GPISConfig.max_contacts`` (500) contacts are thinned to that many (``n_contacts_used``);
contacts beyond the robot's reach, normals pointing into the object and files that are not
UTF-8 text are refused with exit status 2 and one line naming the rows.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from heftkit.cli._common import emit_json
from heftkit.errors import ConfigError

if TYPE_CHECKING:  # the heavy modules are imported when a command runs, not to build --help
    import trimesh

    from heftkit.io._contacts import ContactSet
    from heftkit.shape import GPIS, GPISConfig

#: Mesh file extensions ``--out`` accepts (the same as :data:`heftkit.shape.MESH_FORMATS`).
MESH_SUFFIXES = (".ply", ".obj", ".glb")

__all__ = ["fit_contacts", "register", "run", "summary"]

#: Accepted ``--resolution`` range (grid nodes per axis).
RESOLUTION_RANGE = (8, 256)


def check_resolution(value: int) -> int:
    """Return ``value`` if it is within :data:`RESOLUTION_RANGE`, else raise ConfigError."""
    lo, hi = RESOLUTION_RANGE
    if not lo <= value <= hi:
        raise ConfigError(f"--resolution must be between {lo} and {hi}, got {value}")
    return value


def fit_contacts(data: ContactSet, config: GPISConfig | None = None) -> GPIS:
    """Fit a GPIS to a CONTACTS.csv data set (contacts, normals and free points)."""
    from heftkit.shape import GPIS, GPISConfig

    return GPIS(config or GPISConfig()).fit(
        data.contacts_m, data.normals, free_m=data.free_m if data.n_free else None
    )


def summary(gp: GPIS, data: ContactSet, mesh: trimesh.Trimesh, resolution: int) -> dict[str, Any]:
    """The SUMMARY.json fields of a fitted model and its mesh."""
    import numpy as np

    sigma = np.asarray(mesh.vertex_attributes.get("sigma", []), dtype=float)
    return {
        "n_contacts": data.n_contacts,
        "n_contacts_used": int(gp.n_contacts_),
        "n_free": data.n_free,
        "n_free_sites": int(gp.n_free_sites_),
        "n_train": int(gp.n_train_),
        "R_m": float(gp.R_),
        "domain_center_m": np.asarray(gp.center_m_).tolist(),
        "domain_radius_m": float(gp.domain_radius_m_),
        "bounds_m": np.asarray(gp.bounds_m_).tolist(),
        "mesh_bounds_m": np.asarray(mesh.bounds).tolist(),
        "resolution": resolution,
        "n_vertices": len(mesh.vertices),
        "n_faces": len(mesh.faces),
        "mean_surface_sigma_m": float(np.mean(sigma)) if sigma.size else None,
        "max_surface_sigma_m": float(np.max(sigma)) if sigma.size else None,
        "volume_m3": float(mesh.volume),
        "watertight": bool(mesh.is_watertight),
    }


def run(args: argparse.Namespace) -> int:
    """Fit, mesh, write; returns exit status 0."""
    suffix = Path(args.out).suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise ConfigError(
            f"--out {args.out!r}: unknown mesh format {suffix or '(none)'!r}; "
            f"valid: {', '.join(MESH_SUFFIXES)}"
        )
    resolution = check_resolution(args.resolution)
    from heftkit.io._contacts import read_contacts
    from heftkit.shape import MeshConfig, export_mesh, extract_mesh

    data = read_contacts(args.contacts)
    gp = fit_contacts(data)
    mesh = extract_mesh(gp, None, MeshConfig(resolution=resolution))
    export_mesh(mesh, args.out)
    info = summary(gp, data, mesh, resolution)
    info.update(contacts_csv=str(args.contacts), mesh=str(args.out))
    if args.json is not None:
        emit_json(info, args.json)
    return 0


def register(subparsers: Any) -> None:
    """Add the ``shape`` sub-command."""
    parser = subparsers.add_parser(
        "shape",
        help="mesh the GPIS zero level set of touches in CONTACTS.csv",
        description=__doc__.split("\n\n")[1] if __doc__ else None,
    )
    parser.add_argument("contacts", metavar="CONTACTS.csv", help="touches: x,y,z,nx,ny,nz,kind")
    parser.add_argument(
        "--out", required=True, metavar="MESH", help="mesh file to write (.ply, .obj or .glb)"
    )
    parser.add_argument(
        "--resolution", type=int, default=64, help="grid nodes per axis (default 64)"
    )
    parser.add_argument("--json", metavar="SUMMARY.json", help="also write a summary JSON here")
    parser.set_defaults(func=run)
