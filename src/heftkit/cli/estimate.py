"""``heftkit estimate LOG.csv``: mass, COM and sensor bias from a wrist F/T log."""

from __future__ import annotations

import argparse
from typing import Any

from heftkit.cli._common import emit_json, fail
from heftkit.estimation import (
    STANDARD_GRAVITY_MPS2,
    JointPayloadEstimator,
    PayloadConfig,
    PlausibilityConfig,
)
from heftkit.estimation._config import BIAS_MODES, SEGMENT_CHOICES
from heftkit.io.wrench_log import read_wrench_log

__all__ = ["register"]


def register(sub: Any) -> None:
    """Add the ``estimate`` sub-command."""
    p: argparse.ArgumentParser = sub.add_parser(
        "estimate",
        help="estimate mass, COM and F/T bias from a wrist log",
        description="Estimate a held payload's mass, COM and the F/T sensor bias from LOG.csv "
        "(columns t,fx,fy,fz,tx,ty,tz,qw,qx,qy,qz).",
    )
    p.add_argument("log", metavar="LOG.csv", help="wrist F/T log")
    p.add_argument("--gravity", type=float, default=STANDARD_GRAVITY_MPS2, help="gravity, m/s²")
    p.add_argument(
        "--bias", choices=BIAS_MODES, default="estimate", help="estimate or none (tared)"
    )
    p.add_argument(
        "--segment",
        choices=SEGMENT_CHOICES,
        default="last",
        help="after a payload change, estimate this payload (default last)",
    )
    p.add_argument(
        "--accept-implausible",
        action="store_true",
        help="write the estimate even if it is physically implausible (mass <= 0, COM out "
        "of reach...); by default such a log exits 2 naming the likely cause",
    )
    p.add_argument("--out", metavar="EST.json", help="write JSON here instead of stdout")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``estimate``."""
    if not args.gravity > 0:
        fail(f"--gravity must be > 0, got {args.gravity}")
    samples = read_wrench_log(args.log)
    config = PayloadConfig(
        gravity_mps2=args.gravity,
        bias=args.bias,
        segment=args.segment,
        plausibility=PlausibilityConfig(check=not args.accept_implausible),
    )
    estimate = JointPayloadEstimator(config).fit(samples).estimate_
    emit_json(estimate.to_json_dict(), args.out)
    return 0
