"""``heftkit next-pose EST.json``: the wrist rotation that most reduces COM uncertainty."""

from __future__ import annotations

import argparse
from typing import Any

from heftkit.cli._common import emit_json
from heftkit.estimation import NextPoseConfig, propose_from_estimate
from heftkit.io.estimate import read_estimate_json

__all__ = ["register"]


def register(sub: Any) -> None:
    """Add the ``next-pose`` sub-command."""
    p: argparse.ArgumentParser = sub.add_parser(
        "next-pose",
        help="propose the next wrist pose (expected information gain about the COM)",
        description="Rank candidate wrist tilts by the expected information gain about the "
        "COM given the estimate in EST.json.",
    )
    p.add_argument("estimate", metavar="EST.json", help="output of heftkit estimate")
    p.add_argument("--max-tilt-deg", type=float, default=35.0, help="largest tilt, deg")
    p.add_argument("--top", type=int, default=5, help="how many candidates to list")
    p.add_argument("--out", metavar="POSE.json", help="write JSON here instead of stdout")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``next-pose``."""
    config = NextPoseConfig(max_tilt_deg=args.max_tilt_deg)
    proposals = propose_from_estimate(read_estimate_json(args.estimate), config)
    best = proposals[0]
    out = best.to_json_dict()
    out["candidates"] = [p.to_json_dict() for p in proposals[: max(args.top, 1)]]
    emit_json(out, args.out)
    return 0
