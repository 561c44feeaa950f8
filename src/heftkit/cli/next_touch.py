"""``heftkit next-touch CONTACTS.csv``: where to probe next, most informative first.

Fits the GPIS to CONTACTS.csv, meshes its zero level set, and ranks touches on that estimated
surface, most informative first (heftkit.shape.next_touches). Prints (or writes to --out)
NEXT.json: its "touches" list (rank 0 = best) has one entry per touch in the same shape as
PLAN.json's touch action (type, kind, frame_id, point_m, approach, start_m, standoff_m,
search_distance_m, reason), plus the rank, score, estimated normal and σ
(docs/formats-contacts.md).
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

from heftkit.cli._common import emit_json, parse_floats
from heftkit.cli.shape import (
    add_symmetry_argument,
    check_resolution,
    fit_contacts,
    working,
)
from heftkit.errors import ConfigError

if TYPE_CHECKING:
    from heftkit.shape import TouchCandidate

__all__ = ["register", "run", "touch_json"]

#: The ``reason`` of every NEXT.json touch.
TOUCH_REASON = (
    "the shape is uncertain here: touch along approach from start_m, add what is met (or the "
    "free path) to CONTACTS.csv, and run again"
)


def touch_json(touch: TouchCandidate, standoff_m: float) -> dict[str, Any]:
    """One NEXT.json touch: ``rank``, then PLAN.json's touch-target shape, then the rest.

    The target fields come from the one function that writes every "touch here next"
    (:func:`heftkit.planning._result.touch_target_json`, ``kind`` ``"shape"``); the other
    fields of :meth:`heftkit.shape.TouchCandidate.as_dict` (``normal``, ``sigma_m``,
    ``sigma_prior_m``, ``path_start_m``, ``score``) follow it.
    """
    from heftkit.planning._result import touch_target_json

    target = touch_target_json("shape", touch.point_m, touch.approach, standoff_m, TOUCH_REASON)
    rest = {k: v for k, v in touch.as_dict().items() if k not in target and k != "rank"}
    return {"rank": touch.rank, **target, **rest}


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
    config = NextTouchConfig(
        count=args.count, standoff_m=args.standoff, keep_out_radius_m=args.keep_out_radius
    )
    keep_out_m = np.array(keep_out) if keep_out else None
    with working(f"fitting the GPIS to {data.n_contacts} contacts, ranking touches"):
        gp = fit_contacts(data, symmetry=args.symmetry, model=args.model)
        surface = extract_mesh(gp, None, MeshConfig(resolution=resolution, with_sigma=False))
        touches = next_touches(gp, surface, config, keep_out_m=keep_out_m)
    emit_json(
        {
            "contacts_csv": str(args.contacts),
            "frame": "same as CONTACTS.csv",
            "frame_id": "EE1",
            "n_contacts": data.n_contacts,
            "n_free": data.n_free,
            "n_free_segments": data.n_free_segments,
            "model": args.model,
            "rule": config.rule,
            "keep_out_m": keep_out,
            "keep_out_radius_m": args.keep_out_radius,
            "touches": [touch_json(t, args.standoff) for t in touches],
        },
        args.out,
    )
    return 0


def register(subparsers: Any) -> None:
    """Add the ``next-touch`` sub-command."""
    parser = subparsers.add_parser(
        "next-touch",
        help="rank where to touch next: the most informative probes of the estimated surface",
        description=__doc__.split("\n\n")[1] if __doc__ else None,
    )
    parser.add_argument("contacts", metavar="CONTACTS.csv", help="touches: x,y,z,nx,ny,nz,kind")
    parser.add_argument("--count", type=int, default=5, help="number of touches (default 5)")
    parser.add_argument("--out", metavar="NEXT.json", help="write the JSON here (default stdout)")
    parser.add_argument(
        "--resolution", type=int, default=40, help="grid nodes per axis of the surface (40)"
    )
    parser.add_argument(
        "--standoff",
        type=float,
        default=0.05,
        help="the touch starts this far before the point along its approach (start_m), m (0.05)",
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
    add_symmetry_argument(parser)
    parser.set_defaults(func=run)
