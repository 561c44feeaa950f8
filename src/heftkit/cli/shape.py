"""``heftkit shape CONTACTS.csv --out MESH.ply``: the GPIS zero-level-set mesh of touches.

Reads CONTACTS.csv (docs/formats-contacts.md), fits the GP implicit surface to the contacts
and free-space points, meshes the zero level set (format by the extension of --out: .ply,
.obj, .glb) with each vertex coloured by its σ on a fixed scale (0 to 30 mm, brighter = less
certain), and optionally writes SUMMARY.json (--json) and a picture (--figure). PLY and OBJ
are in CONTACTS.csv's frame; GLB is y-up, as glTF viewers expect (x, z, -y of the CSV's
frame). More than 500 contacts (GPISConfig.max_contacts) are thinned to that many
(n_contacts_used). A mesh of more than one connected piece is reported with a warning.
Contacts beyond the robot's reach, normals pointing into the object and files that are not
UTF-8 text are refused with exit status 2 and one line naming the rows.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from heftkit.cli._common import emit_json, stdout_is_terminal, warn
from heftkit.errors import ConfigError

if TYPE_CHECKING:  # the heavy modules are imported when a command runs, not to build --help
    import trimesh

    from heftkit.io._contacts import ContactSet
    from heftkit.shape import GPIS, GPISConfig, MeshConfig

#: Mesh file extensions ``--out`` accepts (the same as :data:`heftkit.shape.MESH_FORMATS`).
MESH_SUFFIXES = (".ply", ".obj", ".glb")
#: ``GPISConfig.symmetry``'s values, spelt out so the parser does not import heftkit.shape
#: (trimesh) at start-up; a test keeps them equal.
SYMMETRY_CHOICES = ("none", "detect")
#: ``--model``'s values: :data:`heftkit.shape.GPIS_PRESETS` with hyphens (a test keeps them
#: equal). The default is the model chosen by measurement on thin-member furniture.
MODEL_CHOICES = ("thin-members", "paper")
DEFAULT_MODEL = "thin-members"

__all__ = [
    "component_volumes_m3",
    "fit_contacts",
    "model_config",
    "register",
    "run",
    "summary",
    "working",
]

#: Accepted ``--resolution`` range (grid nodes per axis).
RESOLUTION_RANGE = (8, 256)
#: What SUMMARY.json's ``glb_axes`` says of a GLB (its axes against CONTACTS.csv's).
GLB_AXES = "y-up (glTF): file (x, y, z) = CONTACTS.csv frame (x, z, -y)"


def check_resolution(value: int) -> int:
    """Return ``value`` if it is within :data:`RESOLUTION_RANGE`, else raise ConfigError."""
    lo, hi = RESOLUTION_RANGE
    if not lo <= value <= hi:
        raise ConfigError(f"--resolution must be between {lo} and {hi}, got {value}")
    return value


@contextlib.contextmanager
def working(what: str) -> Iterator[None]:
    """A spinner saying ``what`` runs, on stderr when it is a terminal (else nothing)."""
    isatty = getattr(sys.stderr, "isatty", None)
    if not (isatty and isatty()):
        yield
        return
    from rich.console import Console

    with Console(stderr=True).status(what):
        yield


def add_symmetry_argument(parser: argparse.ArgumentParser) -> None:
    """The ``--model`` and ``--symmetry`` options shared by ``shape`` and ``next-touch``."""
    parser.add_argument(
        "--model",
        choices=MODEL_CHOICES,
        default=DEFAULT_MODEL,
        help="'thin-members' (default): mirror planes the touches support, σ from "
        "leave-one-touch-out cross-validation, kernel range 1.7 (GPISConfig.preset"
        "('thin_members'); docs/benchmarks-shape.md: 4.29 → 2.96 %% Chamfer at 15 touches on "
        "generated furniture); 'paper': the paper's GPIS, one fit, faster",
    )
    parser.add_argument(
        "--symmetry",
        choices=SYMMETRY_CHOICES,
        default=None,
        help="override the model's mirror symmetry: 'detect' (mirror planes the touches "
        "support count touches of one side for the other) or 'none'",
    )


def model_config(model: str = DEFAULT_MODEL) -> GPISConfig:
    """The :class:`~heftkit.shape.GPISConfig` of a ``--model`` choice (hyphens or
    underscores); ConfigError listing the valid choices otherwise."""
    from heftkit.shape import GPISConfig

    if model.replace("_", "-") not in MODEL_CHOICES:
        raise ConfigError(f"--model must be one of {', '.join(MODEL_CHOICES)}, got {model!r}")
    return GPISConfig.preset(model.replace("-", "_"))


def fit_contacts(
    data: ContactSet,
    config: GPISConfig | None = None,
    symmetry: str | None = None,
    model: str = DEFAULT_MODEL,
) -> GPIS:
    """Fit a GPIS to a CONTACTS.csv data set (contacts, normals, free points and segments).

    ``config`` (default: the ``model`` preset, see :func:`model_config`) is the fit's
    settings; ``symmetry`` (``"none"`` | ``"detect"``), when given, replaces its symmetry.
    """
    import dataclasses

    from heftkit.shape import GPIS

    cfg = config or model_config(model)
    if symmetry is not None:
        cfg = dataclasses.replace(cfg, symmetry=symmetry)  # type: ignore[arg-type]
    return GPIS(cfg).fit(
        data.contacts_m,
        data.normals,
        free_m=data.free_m if data.n_free else None,
        free_rays_m=data.free_segments_m if data.n_free_segments else None,
    )


def component_volumes_m3(mesh: trimesh.Trimesh) -> list[tuple[float, list[float]]]:
    """The mesh's connected pieces (shared edges), largest first: (|volume| m³, centroid m)."""
    import numpy as np

    parts = mesh.split(only_watertight=False)
    out = [
        (abs(float(p.volume)), np.asarray(p.vertices, dtype=float).mean(axis=0).tolist())
        for p in parts
    ]
    return sorted(out, key=lambda vc: -vc[0])


def _component_warning(parts: list[tuple[float, list[float]]], fraction: float) -> str:
    rest = parts[1]
    where = ", ".join(f"{c:+.3f}" for c in rest[1])
    return (
        f"the mesh has {len(parts)} separate pieces; the largest holds {100 * fraction:.1f} % "
        f"of the volume, the next ({1e6 * rest[0]:.0f} cm³) is centred at ({where}) m: "
        "unless the object is in pieces, the touches between them are too sparse (a thin "
        "part cut off, or a spurious blob): touch there (heftkit next-touch) or check "
        "CONTACTS.csv for stray rows"
    )


def summary(
    gp: GPIS,
    data: ContactSet,
    mesh: trimesh.Trimesh,
    resolution: int,
    mesh_config: MeshConfig | None = None,
    mesh_suffix: str = ".ply",
) -> dict[str, Any]:
    """The SUMMARY.json fields of a fitted model and its mesh (docs/formats-contacts.md).

    ``mesh`` is in CONTACTS.csv's frame (as :func:`heftkit.shape.extract_mesh` returns it);
    ``mesh_suffix`` is the file's extension, which decides ``glb_axes``.
    """
    import numpy as np

    from heftkit.shape import R_GLTF_FRAME, MeshConfig

    cfg = mesh_config or MeshConfig()
    sigma = np.asarray(mesh.vertex_attributes.get("sigma", []), dtype=float)
    parts = component_volumes_m3(mesh)
    total = sum(v for v, _ in parts)
    fraction = parts[0][0] / total if parts and total > 0 else 1.0
    warnings = [_component_warning(parts, fraction)] if len(parts) > 1 else []
    glb = mesh_suffix.lower() == ".glb"
    top = cfg.sigma_color_max_m
    return {
        "n_contacts": data.n_contacts,
        "n_contacts_used": int(gp.n_contacts_),
        "n_free": data.n_free,
        "n_free_segments": data.n_free_segments,
        "n_free_sites": int(gp.n_free_sites_),
        "n_train": int(gp.n_train_),
        "symmetry_planes": np.asarray(gp.symmetry_planes_).tolist(),
        "R_m": float(gp.R_),
        "domain_center_m": np.asarray(gp.center_m_).tolist(),
        "domain_radius_m": float(gp.domain_radius_m_),
        "bounds_m": np.asarray(gp.bounds_m_).tolist(),
        "mesh_bounds_m": np.asarray(mesh.bounds).tolist(),
        "resolution": resolution,
        "n_vertices": len(mesh.vertices),
        "n_faces": len(mesh.faces),
        "n_components": len(parts),
        "component_volumes_m3": [v for v, _ in parts],
        "largest_component_volume_fraction": float(fraction),
        "mean_surface_sigma_m": float(np.mean(sigma)) if sigma.size else None,
        "max_surface_sigma_m": float(np.max(sigma)) if sigma.size else None,
        "sigma_colour_scale_m": None if top is None else [0.0, float(top)],
        "sigma_colormap": cfg.colormap,
        "volume_m3": float(mesh.volume),
        "watertight": bool(mesh.is_watertight),
        "frame": "same as CONTACTS.csv",
        "glb_axes": GLB_AXES if glb else None,
        "R_file_frame": (R_GLTF_FRAME if glb else np.eye(3)).tolist(),
        "warnings": warnings,
    }


def run(args: argparse.Namespace) -> int:
    """Fit, mesh, write; returns exit status 0."""
    suffix = Path(args.out).suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise ConfigError(
            f"--out {args.out!r}: unknown mesh format {suffix or '(none)'!r}; "
            f"valid: {', '.join(MESH_SUFFIXES)}"
        )
    if args.figure is not None and Path(args.figure).suffix.lower() != ".png":
        raise ConfigError(f"--figure must name a .png file, got {args.figure!r}")
    resolution = check_resolution(args.resolution)
    from heftkit.io._contacts import read_contacts
    from heftkit.shape import MeshConfig, export_mesh, extract_mesh

    data = read_contacts(args.contacts)
    cfg = MeshConfig(resolution=resolution)
    with working(f"fitting the GPIS to {data.n_contacts} contacts, meshing at {resolution}³"):
        gp = fit_contacts(data, symmetry=args.symmetry, model=args.model)
        mesh = extract_mesh(gp, None, cfg)
    export_mesh(mesh, args.out)
    info = summary(gp, data, mesh, resolution, cfg, suffix)
    info.update(contacts_csv=str(args.contacts), mesh=str(args.out), model=args.model)
    for line in info["warnings"]:
        warn(line)
    if args.json is not None:
        emit_json(info, args.json)
    if args.figure is not None:
        from heftkit.cli._figures import shape_figure

        shape_figure(mesh, data, args.figure, cfg)
    if stdout_is_terminal():
        print_summary(info, args.json, args.figure)
    return 0


def summary_lines(info: dict[str, Any]) -> list[tuple[str, str]]:
    """The human summary of a SUMMARY.json document: (quantity, value) rows."""
    closed = "" if info["watertight"] else " (not closed)"
    n = info["n_components"]
    share = 100 * info["largest_component_volume_fraction"]
    rows = [
        ("contacts used", f"{info['n_contacts_used']} of {info['n_contacts']}"),
        ("free points", f"{info['n_free']} ({info['n_free_sites']} active)"),
        ("mesh", f"{info['n_vertices']} vertices, {info['n_faces']} faces"),
        ("volume", f"{1e3 * info['volume_m3']:.2f} L{closed}"),
        ("pieces", "1" if n == 1 else f"{n} (the largest: {share:.1f} % of the volume)"),
    ]
    if info["mean_surface_sigma_m"] is not None:
        mean, top = 1e3 * info["mean_surface_sigma_m"], 1e3 * info["max_surface_sigma_m"]
        rows.append(("surface σ", f"mean {mean:.1f} mm, max {top:.1f} mm"))
    scale = info["sigma_colour_scale_m"]
    if scale is not None:
        what = f"{info['sigma_colormap']}, 0 → {1e3 * scale[1]:g} mm (clipped above)"
        rows.append(("σ colours", what))
    rows.append(("axes", info["glb_axes"] or "those of CONTACTS.csv"))
    return rows


def print_summary(info: dict[str, Any], json_path: str | None, figure: str | None) -> None:
    """Print the shape for a person: a table and where the other files went."""
    from rich.console import Console
    from rich.table import Table

    console = Console()
    table = Table(title=f"shape: {info['mesh']}", show_header=False)
    for name, value in summary_lines(info):
        table.add_row(name, value)
    console.print(table)  # the warnings went to stderr, one line each
    written = [p for p in (json_path, figure) if p is not None]
    console.print(
        "also written: " + ", ".join(written)
        if written
        else "SUMMARY.json: add --json FILE; a picture: --figure FILE.png",
        highlight=False,
    )


def register(subparsers: Any) -> None:
    """Add the ``shape`` sub-command."""
    parser = subparsers.add_parser(
        "shape",
        help="mesh the GPIS zero level set of touches in CONTACTS.csv",
        description=__doc__.split("\n\n")[1] if __doc__ else None,
    )
    parser.add_argument("contacts", metavar="CONTACTS.csv", help="touches: x,y,z,nx,ny,nz,kind")
    parser.add_argument(
        "--out",
        required=True,
        metavar="MESH",
        help="mesh file to write (.ply, .obj: CONTACTS.csv's frame; .glb: y-up)",
    )
    parser.add_argument(
        "--resolution", type=int, default=64, help="grid nodes per axis (default 64)"
    )
    parser.add_argument(
        "--json", metavar="SUMMARY.json", help="also write a summary JSON here (atomically)"
    )
    add_symmetry_argument(parser)
    parser.add_argument(
        "--figure",
        metavar="FILE.png",
        help="also draw the mesh coloured by σ (colour bar), the contacts with their normals "
        "and the free points (PNG, headless)",
    )
    parser.set_defaults(func=run)
