"""``heftkit export EST.json --urdf OUT.urdf --yaml OUT.yaml``: the payload for other tools.

URDF: an ``<inertial>`` (mass, COM, inertia from ``--mesh`` or ``--box``, else a small
sphere; the assumption written beside it). YAML: ROS 2 control_toolbox's
GravityCompensation filter parameters. See docs/formats-export.md.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

import numpy as np

from heftkit.cli._common import fail, parse_floats

__all__ = ["register"]


def register(sub: Any) -> None:
    """Add the ``export`` sub-command."""
    from heftkit.io._export import DEFAULT_SPHERE_RADIUS_M

    p: argparse.ArgumentParser = sub.add_parser(
        "export",
        help="write the payload estimate as a URDF inertial and/or ROS gravity-compensation YAML",
        description="Export EST.json for other tools: a URDF link whose <inertial> holds "
        "the mass, COM and an inertia (from --mesh or --box, else a solid sphere), and the "
        "YAML of ROS 2 control_toolbox's GravityCompensation filter.",
    )
    p.add_argument("estimate", metavar="EST.json", help="output of heftkit estimate")
    p.add_argument("--urdf", metavar="OUT.urdf", help="URDF to write")
    p.add_argument("--yaml", metavar="OUT.yaml", help="gravity-compensation YAML to write")
    p.add_argument(
        "--mesh",
        metavar="MESH",
        help="closed mesh of the object in the sensor frame (e.g. heftkit shape's PLY/OBJ/GLB; "
        "a GLB is y-up and turned back) for the inertia: uniform density assumed",
    )
    p.add_argument(
        "--box",
        metavar="LX,LY,LZ",
        help="solid box edges for the inertia, m, along the COM frame's axes",
    )
    p.add_argument(
        "--sphere-radius",
        type=float,
        default=DEFAULT_SPHERE_RADIUS_M,
        metavar="M",
        help="radius of the solid sphere assumed without --mesh or --box, m "
        f"(default {DEFAULT_SPHERE_RADIUS_M})",
    )
    p.add_argument(
        "--world-frame",
        help="YAML world_frame (default: the bag's world frame, else world)",
    )
    p.add_argument(
        "--sensor-frame",
        help="YAML sensor_frame (default: the bag's sensor frame, else ft_sensor)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``export``."""
    from heftkit.io._estimate import read_estimate_document
    from heftkit.io._export import (
        box_inertia,
        mesh_inertia,
        sphere_inertia,
        write_urdf,
        write_yaml,
    )

    if args.urdf is None and args.yaml is None:
        fail("nothing to write: give --urdf OUT.urdf and/or --yaml OUT.yaml")
    if args.mesh is not None and args.box is not None:
        fail("give the shape as --mesh or --box, not both")
    doc = read_estimate_document(args.estimate)
    mass = doc.estimate.mass_kg
    if not mass > 0:
        fail(f"{args.estimate}: mass_kg is {mass:g}; an export needs a payload (mass > 0)")
    if args.urdf is not None:
        if args.mesh is not None:
            inertia = mesh_inertia(
                mass, args.mesh, doc.estimate.com_m, doc.T_sensor_frame.inverse()
            )
        elif args.box is not None:
            inertia = box_inertia(mass, np.array(parse_floats(args.box, 3, "--box")))
        else:
            if not (np.isfinite(args.sphere_radius) and args.sphere_radius > 0):
                fail(f"--sphere-radius must be > 0, got {args.sphere_radius}")
            inertia = sphere_inertia(mass, args.sphere_radius)
        write_urdf(args.urdf, doc, inertia)
        sys.stderr.write(f"heftkit: inertia assumption: {inertia.assumption}\n")
    if args.yaml is not None:
        world = args.world_frame or doc.source.get("world_frame") or "world"
        sensor = args.sensor_frame or doc.source.get("sensor_frame") or "ft_sensor"
        write_yaml(args.yaml, doc, world_frame=str(world), sensor_frame=str(sensor))
    return 0
