"""Reading the ``heftkit estimate`` JSON (EST.json) back into a :class:`PayloadEstimate`."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from heftkit.errors import DataFormatError, HeftkitError
from heftkit.estimation import EstimateEvent, FitDiagnostics, PayloadEstimate
from heftkit.spatial import Transform

__all__ = [
    "CONTRACT_FIELDS",
    "EstimateDocument",
    "parse_estimate",
    "read_estimate_document",
    "read_estimate_json",
]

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
    ``samples_per_dwell``) are read where present; any other field is ignored.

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
    name = "posterior"
    try:
        post: Any = obj.get("posterior")
        has_posterior = isinstance(post, dict) and "mean" in post and "cov" in post
        has_diagnostics = all(k in obj for k in FitDiagnostics.JSON_FIELDS)
        name = "warnings"
        warnings = obj["warnings"]
        if not isinstance(warnings, list) or not all(isinstance(w, str) for w in warnings):
            raise TypeError(f"expected a list of strings, got {json.dumps(warnings)[:60]}")
        fields: dict[str, Any] = {}
        for name, convert in _CONVERTERS.items():
            if name in obj:
                fields[name] = convert(obj[name])
        name = "posterior"
        fields["theta"] = _float_array(post["mean"]) if has_posterior else None
        fields["theta_cov"] = _float_array(post["cov"]) if has_posterior else None
        name = "rejected/noise/dwell_quats_wxyz/samples_per_dwell"
        diagnostics = FitDiagnostics.from_json_fields(obj) if has_diagnostics else None
        name = "events"
        events = tuple(EstimateEvent.from_json_dict(e) for e in obj.get("events", []))
        name = "estimate"
        return PayloadEstimate(
            warnings=tuple(warnings), diagnostics=diagnostics, events=events, **fields
        )
    except HeftkitError as exc:
        raise DataFormatError(f"{source}: {exc}") from None
    except KeyError as exc:
        raise DataFormatError(f"{source}: field {name}: missing entry {exc}") from None
    except (TypeError, ValueError, OverflowError) as exc:
        raise DataFormatError(f"{source}: field {name}: {exc}") from None


def _number(value: Any) -> float:
    """A JSON number as float (booleans and strings are not numbers)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise TypeError(f"expected a number, got {json.dumps(value)[:60]}")
    return float(value)


def _count(value: Any) -> int:
    """A JSON integer ≥ 0."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise TypeError(f"expected an integer >= 0, got {json.dumps(value)[:60]}")
    return int(value)


def _float_array(value: Any) -> NDArray[np.float64]:
    """Nested JSON lists of numbers as a float array (strings and booleans refused)."""
    arr = np.asarray(value, dtype=object)
    flat = arr.reshape(-1)
    if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in flat):
        raise TypeError(f"expected numbers, got {json.dumps(value)[:60]}")
    return arr.astype(np.float64)


def _optional_array(value: Any) -> NDArray[np.float64] | None:
    return None if value is None else _float_array(value)


#: How each contract field (and ``gravity_mps2``) is converted; errors name the field.
_CONVERTERS: dict[str, Any] = {
    "mass_kg": _number,
    "mass_std_kg": _number,
    "com_m": _float_array,
    "com_cov_m2": _float_array,
    "force_bias_n": _optional_array,
    "torque_bias_nm": _optional_array,
    "n_samples": _count,
    "n_used": _count,
    "n_rejected": _count,
    "gravity_mps2": _number,
}


def _load(path: str | os.PathLike[str]) -> Any:
    try:
        with open(path, encoding="utf-8-sig") as fh:
            return json.load(fh)
    except json.JSONDecodeError as exc:
        raise DataFormatError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
    except UnicodeDecodeError as exc:
        raise DataFormatError(f"{path}: not UTF-8 text ({exc.reason})") from None


def read_estimate_json(path: str | os.PathLike[str]) -> PayloadEstimate:
    """Read EST.json as written by ``heftkit estimate``."""
    return parse_estimate(_load(path), str(path))


@dataclass(frozen=True)
class EstimateDocument:
    """EST.json with the fields the CLI adds around the estimate."""

    estimate: PayloadEstimate
    """The estimate (``com_m``/``com_cov_m2`` in the frame named by ``frame``)."""
    gravity_world_mps2: NDArray[np.float64]
    """Gravity in the recording's world frame (3,), m/s²; (0, 0, −gravity_mps2) when the
    file predates the field."""
    frame: str
    """Frame of ``com_m``: ``"sensor"`` (default) or ``"hand"``."""
    T_sensor_frame: Transform
    """Pose of that frame in the sensor frame (identity for ``"sensor"``)."""
    source: dict[str, Any]
    """EST.json's ``source`` (empty when absent): for bags the world and sensor frames."""


def read_estimate_document(path: str | os.PathLike[str]) -> EstimateDocument:
    """Read EST.json with ``gravity_world_mps2`` and ``frame`` (defaults where absent).

    Raises
    ------
    DataFormatError
        As :func:`read_estimate_json`, or a malformed ``gravity_world_mps2`` / ``frame``.
    """
    obj = _load(path)
    estimate = parse_estimate(obj, str(path))
    try:
        g_raw = obj.get("gravity_world_mps2")
        g = (
            np.array([0.0, 0.0, -estimate.gravity_mps2])
            if g_raw is None
            else _float_array(g_raw).reshape(3)
        )
        if not (np.all(np.isfinite(g)) and np.linalg.norm(g) > 0):
            raise ValueError(f"must be finite and non-zero, got {g.tolist()}")
    except (TypeError, ValueError) as exc:
        raise DataFormatError(f"{path}: field gravity_world_mps2: {exc}") from None
    frame_obj = obj.get("frame", {"name": "sensor"})
    frame = frame_obj.get("name") if isinstance(frame_obj, dict) else None
    if frame not in ("sensor", "hand"):
        raise DataFormatError(f"{path}: field frame: name must be sensor or hand, got {frame!r}")
    T = Transform.identity()
    if frame == "hand":
        try:
            pose = frame_obj["T_sensor_frame"]
            T = Transform.from_quat_wxyz(
                _float_array(pose["quat_wxyz"]), _float_array(pose["translation_m"])
            )
        except (KeyError, TypeError, ValueError, HeftkitError) as exc:
            raise DataFormatError(f"{path}: field frame.T_sensor_frame: {exc}") from None
    source = obj.get("source")
    return EstimateDocument(estimate, g, frame, T, source if isinstance(source, dict) else {})
