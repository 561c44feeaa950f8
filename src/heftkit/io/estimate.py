"""Reading the ``heftkit estimate`` JSON (EST.json) back into a :class:`PayloadEstimate`."""

from __future__ import annotations

import json
import os
from typing import Any

from heftkit.errors import DataFormatError, HeftkitError
from heftkit.estimation import (
    STANDARD_GRAVITY_MPS2,
    EstimateEvent,
    FitDiagnostics,
    PayloadEstimate,
)

__all__ = ["CONTRACT_FIELDS", "parse_estimate", "read_estimate_json"]

#: Fields every EST.json must hold.
CONTRACT_FIELDS = (
    "mass_kg",
    "mass_std_kg",
    "com_m",
    "com_cov_m2",
    "force_bias_n",
    "torque_bias_nm",
    "n_samples",
    "n_used",
    "n_rejected",
    "warnings",
)


def parse_estimate(obj: Any, source: str = "estimate") -> PayloadEstimate:
    """Validate a decoded EST.json object and build the estimate.

    The contract fields are required; ``posterior`` (θ and its covariance) and the
    diagnostics fields (``rejected``, ``noise``, ``dwell_quats_wxyz``,
    ``samples_per_dwell``) and ``events`` are read where present; any other field is ignored.

    Raises
    ------
    DataFormatError
        If a contract field is missing or has the wrong type or shape.
    """
    if not isinstance(obj, dict):
        raise DataFormatError(f"{source}: expected a JSON object, got {type(obj).__name__}")
    missing = [k for k in CONTRACT_FIELDS if k not in obj]
    if missing:
        raise DataFormatError(f"{source}: missing field(s) {', '.join(missing)}")
    try:
        post: Any = obj.get("posterior")
        has_posterior = isinstance(post, dict) and "mean" in post and "cov" in post
        has_diagnostics = all(k in obj for k in FitDiagnostics.JSON_FIELDS)
        return PayloadEstimate(
            mass_kg=float(obj["mass_kg"]),
            mass_std_kg=float(obj["mass_std_kg"]),
            com_m=obj["com_m"],
            com_cov_m2=obj["com_cov_m2"],
            force_bias_n=obj["force_bias_n"],
            torque_bias_nm=obj["torque_bias_nm"],
            n_samples=int(obj["n_samples"]),
            n_used=int(obj["n_used"]),
            n_rejected=int(obj["n_rejected"]),
            warnings=tuple(str(w) for w in obj["warnings"]),
            gravity_mps2=float(obj.get("gravity_mps2", STANDARD_GRAVITY_MPS2)),
            theta=post["mean"] if has_posterior else None,
            theta_cov=post["cov"] if has_posterior else None,
            diagnostics=FitDiagnostics.from_json_fields(obj) if has_diagnostics else None,
            events=tuple(EstimateEvent.from_json_dict(e) for e in obj.get("events", [])),
        )
    except HeftkitError as exc:
        raise DataFormatError(f"{source}: {exc}") from None
    except KeyError as exc:
        raise DataFormatError(f"{source}: missing field {exc}") from None
    except (TypeError, ValueError) as exc:
        raise DataFormatError(f"{source}: {exc}") from None


def read_estimate_json(path: str | os.PathLike[str]) -> PayloadEstimate:
    """Read EST.json as written by ``heftkit estimate``."""
    try:
        with open(path, encoding="utf-8") as fh:
            obj = json.load(fh)
    except json.JSONDecodeError as exc:
        raise DataFormatError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
    return parse_estimate(obj, str(path))
