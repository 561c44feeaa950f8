"""``heftkit plan``: where the second hand supports a held object (paper Sec. V).

``heftkit plan EST.json CONTACTS.csv --gravity=gx,gy,gz
[--workspace=xmin,ymin,zmin,xmax,ymax,zmax] [--out PLAN.json]``

(``--estimate EST.json`` and ``--contacts CONTACTS.csv``, the spelling of heftkit 0.1, are
deprecated aliases of the two inputs until heftkit 0.3.)

Everything is in the EE1 frame (the holding hand's sensor frame, origin at the sensor): the
COM and covariance of EST.json, the contacts and free points of CONTACTS.csv, the gravity
vector (m/s²; the weight is ``mass_kg · ‖g‖`` along it) and the workspace box (default: the
contacts' bounding box grown by 0.25 m, clipped to the GPIS's valid domain). PLAN.json is
described in ``docs/formats-plan.md``.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from heftkit.cli._common import add_deprecated_alias, emit_json, fail, parse_floats

__all__ = ["DEFAULT_WORKSPACE_MARGIN_M", "register", "run"]

#: Margin by which the contacts' bounding box is grown into the default workspace, m.
DEFAULT_WORKSPACE_MARGIN_M = 0.25


def register(sub: Any) -> None:
    """Add the ``plan`` sub-command."""
    p: argparse.ArgumentParser = sub.add_parser(
        "plan",
        usage="heftkit plan [-h] EST.json CONTACTS.csv --gravity=gx,gy,gz "
        "[--workspace=xmin,ymin,zmin,xmax,ymax,zmax] [--out PLAN.json] [--figure FILE.png]",
        help="choose where the second hand supports the held object",
        description="Plan the second hand's support point, force and confidence from a "
        "payload estimate and touches (all in the EE1 frame); or say what to probe next.",
    )
    # Inputs are positional, as in every other command; nargs="?" only so that the
    # deprecated flags below can still stand in for them (run() checks both are there).
    p.add_argument(
        "estimate_path", nargs="?", metavar="EST.json", help="output of heftkit estimate (EE1)"
    )
    p.add_argument(
        "contacts_path", nargs="?", metavar="CONTACTS.csv", help="touches and free points (EE1)"
    )
    add_deprecated_alias(p, "--estimate", "the positional EST.json", "estimate_flag")
    add_deprecated_alias(p, "--contacts", "the positional CONTACTS.csv", "contacts_flag")
    p.add_argument(
        "--gravity",
        required=True,
        metavar="gx,gy,gz",
        help="gravity vector in the EE1 frame, m/s² (write --gravity=-9.8,0,0 for negatives)",
    )
    p.add_argument(
        "--workspace",
        metavar="xmin,ymin,zmin,xmax,ymax,zmax",
        help="box of reachable EE2 contact points in EE1, m "
        f"(default: contacts' bounding box grown by {DEFAULT_WORKSPACE_MARGIN_M} m)",
    )
    p.add_argument("--out", metavar="PLAN.json", help="write JSON here (default: stdout)")
    p.add_argument(
        "--figure",
        metavar="FILE.png",
        help="also draw the touches, the chosen support and push, and EE1's load before/after",
    )
    p.set_defaults(func=run)


def _input(args: argparse.Namespace, name: str, label: str) -> str:
    positional = getattr(args, f"{name}_path")
    flag = getattr(args, f"{name}_flag", None)
    if positional is not None and flag is not None:
        fail(f"plan: give {label} once (positionally), not also as --{name}")
    if positional is None and flag is None:
        fail(
            f"plan: missing input {label}; usage: heftkit plan EST.json CONTACTS.csv "
            "--gravity=gx,gy,gz"
        )
    return str(positional if positional is not None else flag)


def run(args: argparse.Namespace) -> int:
    """Run ``plan``."""
    # Heavy imports here, so that building the CLI parser stays cheap.
    from heftkit.errors import HeftkitError
    from heftkit.io._contacts import read_contacts
    from heftkit.io._estimate import read_estimate_json
    from heftkit.planning import SupportPlanner, Workspace
    from heftkit.planning._statics import check_gravity
    from heftkit.shape import GPIS, GPISConfig

    try:
        gravity, _ = check_gravity(parse_floats(args.gravity, 3, "--gravity"))
    except HeftkitError as exc:
        fail(f"--gravity: {exc} (got {args.gravity!r})")
    bounds = None
    if args.workspace is not None:
        bounds = parse_floats(args.workspace, 6, "--workspace")
        if not np.all(np.isfinite(bounds)):
            fail(f"--workspace must be finite, got {args.workspace!r}")
    estimate_path = _input(args, "estimate", "EST.json")
    contacts_path = _input(args, "contacts", "CONTACTS.csv")
    estimate = read_estimate_json(estimate_path)
    if not estimate.mass_kg > 0:
        fail(f"{estimate_path}: mass_kg must be > 0 to plan a support, got {estimate.mass_kg}")
    contacts = read_contacts(contacts_path)
    workspace = (
        Workspace.from_bounds(bounds)
        if bounds is not None
        else Workspace.around(contacts.contacts_m, DEFAULT_WORKSPACE_MARGIN_M)
    )
    free = contacts.free_m if contacts.n_free else None
    gp = GPIS(GPISConfig()).fit(contacts.contacts_m, contacts.normals, free_m=free)
    plan = SupportPlanner().plan(
        estimate,
        gp,
        gravity,
        workspace,
        seeds_m=contacts.contacts_m,
        seed_normals=contacts.normals,
    )
    doc = plan.to_json_dict()
    emit_json(doc, args.out)
    if args.figure is not None:
        from heftkit.cli._figures import plan_figure

        plan_figure(doc, contacts.contacts_m, args.figure)
    return 0
