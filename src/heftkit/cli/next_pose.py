"""``heftkit next-pose EST.json``: the wrist rotation that most reduces COM uncertainty."""

from __future__ import annotations

import argparse
import math
from dataclasses import replace
from typing import Any

import numpy as np

from heftkit.cli._common import emit_json, fail
from heftkit.estimation import (
    GravityFrame,
    NextPoseConfig,
    PayloadEstimate,
    propose_from_estimate,
)
from heftkit.io._estimate import read_estimate_document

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
    default = NextPoseConfig()
    p.add_argument(
        "--max-tilt-deg",
        type=float,
        default=default.max_tilt_deg,
        metavar="DEG",
        help=f"largest tilt, deg, in (0, 90] (default {default.max_tilt_deg:g})",
    )
    p.add_argument(
        "--top", type=int, default=5, metavar="N", help="how many candidates to list (default 5)"
    )
    p.add_argument("--out", metavar="POSE.json", help="write JSON here (default: stdout)")
    p.set_defaults(func=run)


def _check_proposable(estimate: PayloadEstimate, source: str) -> None:
    """Fail with one line unless the estimate can rank poses (a payload, a proper posterior).

    A COM is defined only for a positive mass; the expected information gain needs a
    covariance that is symmetric positive definite (its inverse and log-determinant).
    """
    if not estimate.mass_kg > 0:
        fail(
            f"{source}: mass_kg is {estimate.mass_kg:g}; a next pose needs a held payload "
            "(mass > 0)"
        )
    if estimate.theta_cov is not None:
        name, cov = "posterior.cov", estimate.theta_cov
    else:
        name, cov = "com_cov_m2", estimate.com_cov_m2
    try:
        np.linalg.cholesky(0.5 * (cov + cov.T))
    except np.linalg.LinAlgError:
        fail(f"{source}: {name} is not positive definite (singular or indefinite covariance)")


def run(args: argparse.Namespace) -> int:
    """Run ``next-pose``."""
    if not (math.isfinite(args.max_tilt_deg) and 0 < args.max_tilt_deg <= 90):
        fail(f"--max-tilt-deg must be in (0, 90] degrees, got {args.max_tilt_deg:g}")
    if args.top < 1:
        fail(f"--top must be >= 1, got {args.top}")
    config = NextPoseConfig(max_tilt_deg=args.max_tilt_deg)
    doc = read_estimate_document(args.estimate)
    estimate = doc.estimate
    _check_proposable(estimate, args.estimate)
    # Propose in the frame whose −z is gravity (tilts about horizontal axes), answer in
    # the recording's world frame.
    gravity = GravityFrame(doc.gravity_world_mps2)
    diag = estimate.diagnostics
    if diag is not None and diag.n_dwell:
        aligned = replace(diag, dwell_quats_wxyz=gravity.to_gravity_frame(diag.dwell_quats_wxyz))
        estimate = replace(estimate, diagnostics=aligned)
    try:
        with np.errstate(over="raise", divide="raise", invalid="raise"):
            proposals = [
                replace(
                    p,
                    quat_world_sensor_wxyz=gravity.to_world(p.quat_world_sensor_wxyz),
                    tilt_axis_world=gravity.vector_to_world(p.tilt_axis_world),
                )
                for p in propose_from_estimate(estimate, config)
            ]
    except (np.linalg.LinAlgError, FloatingPointError, OverflowError) as exc:
        fail(f"{args.estimate}: the posterior is numerically unusable for ranking poses ({exc})")
    shown = proposals[: args.top]
    if not all(
        math.isfinite(p.expected_info_gain_nats) and np.all(np.isfinite(p.com_std_after_m))
        for p in shown
    ):
        fail(f"{args.estimate}: the expected information gain is not finite; check the posterior")
    out = shown[0].to_json_dict()
    out["candidates"] = [p.to_json_dict() for p in shown]
    emit_json(out, args.out)
    return 0
