"""``heftkit next-touch CONTACTS.csv``: where to probe next, most informative first.

Fits the GPIS to CONTACTS.csv, meshes its zero level set, and ranks touches on that estimated
surface by greedy posterior-variance reduction (:func:`heftkit.shape.next_touches`). Prints (or
writes to ``--out``) a JSON object whose ``touches`` list gives, per touch, the target point,
the estimated outward normal, the approach direction (−normal), the ray start and σ.
"""

from __future__ import annotations

import argparse
from typing import Any

from heftkit.cli._common import emit_json, parse_floats
from heftkit.cli.shape import check_resolution, fit_contacts
from heftkit.errors import ConfigError

__all__ = ["register", "run"]


def run(args: argparse.Namespace) -> int:
    """Fit, mesh, rank, write; returns exit status 0."""
    if args.count < 1:
        raise ConfigError(f"--count must be >= 1, got {args.count}")
    if args.standoff < 0:
        raise ConfigError(f"--standoff must be >= 0, got {args.standoff}")
    if args.keep_out_radius < 0:
        raise ConfigError(f"--keep-out-radius must be >= 0, got {args.keep_out_radius}")
    keep_out = [parse_floats(text, 3, "--keep-out") for text in args.keep_out or []]
    resolution = check_resolution(args.resolution)
    # Heavy imports here, so that building the CLI parser stays cheap.
    import numpy as np

    from heftkit.io._contacts import read_contacts
    from heftkit.shape import MeshConfig, NextTouchConfig, extract_mesh, next_touches

    data = read_contacts(args.contacts)
    gp = fit_contacts(data)
    surface = extract_mesh(gp, None, MeshConfig(resolution=resolution, with_sigma=False))
    touches = next_touches(
        gp,
        surface,
        NextTouchConfig(
            count=args.count, standoff_m=args.standoff, keep_out_radius_m=args.keep_out_radius
        ),
        keep_out_m=np.array(keep_out) if keep_out else None,
    )
    emit_json(
        {
            "contacts_csv": str(args.contacts),
            "frame": "same as CONTACTS.csv",
            "n_contacts": data.n_contacts,
            "n_free": data.n_free,
            "keep_out_m": keep_out,
            "keep_out_radius_m": args.keep_out_radius,
            "touches": [t.as_dict() for t in touches],
        },
        args.out,
    )
    return 0


def register(subparsers: Any) -> None:
    """Add the ``next-touch`` sub-command."""
    parser = subparsers.add_parser(
        "next-touch",
        help="rank the next shape probes on the most uncertain part of the estimated surface",
        description=__doc__.split("\n\n")[1] if __doc__ else None,
    )
    parser.add_argument("contacts", metavar="CONTACTS.csv", help="touches: x,y,z,nx,ny,nz,kind")
    parser.add_argument("--count", type=int, default=5, help="number of touches (default 5)")
    parser.add_argument("--out", metavar="NEXT.json", help="write the JSON here (default stdout)")
    parser.add_argument(
        "--resolution", type=int, default=40, help="grid nodes per axis of the surface (40)"
    )
    parser.add_argument(
        "--standoff", type=float, default=0.05, help="ray start outside the surface, m (0.05)"
    )
    parser.add_argument(
        "--keep-out",
        action="append",
        metavar="X,Y,Z",
        help="no touch within --keep-out-radius of this point, m (repeatable; e.g. the grasp)",
    )
    parser.add_argument(
        "--keep-out-radius", type=float, default=0.1, help="keep-out radius, m (0.1)"
    )
    parser.set_defaults(func=run)
