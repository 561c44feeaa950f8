"""The payload estimate: what every estimator reports and the ``estimate`` CLI writes."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from heftkit._validation import as_array, check_positive
from heftkit.errors import InvalidValueError
from heftkit.estimation._linear_model import N_PARAMS, parameter_names

__all__ = [
    "EVENT_KINDS",
    "STANDARD_GRAVITY_MPS2",
    "EstimateEvent",
    "FitDiagnostics",
    "PayloadEstimate",
]

#: Standard gravity, m/s² (the CLI's default ``--gravity``).
STANDARD_GRAVITY_MPS2 = 9.80665


#: Kinds of :class:`EstimateEvent`: the payload changed mid-log, samples clipped at the
#: sensor's range, dwells that disagree beyond the noise.
EVENT_KINDS: tuple[str, ...] = ("payload_change", "saturation", "dwell_disagreement")


@dataclass(frozen=True)
class EstimateEvent:
    """Something a fit detected in the log, machine-readable (EST.json ``events``)."""

    kind: str
    """One of :data:`EVENT_KINDS`."""
    t_s: float
    """When it happened (log time), s: the change, the first clipped sample, the start of
    the dwell that disagrees most."""
    message: str
    """The same, for a human (it is also in ``warnings``)."""
    values: Mapping[str, float] = field(default_factory=dict)
    """Numbers that go with it (e.g. ``mass_before_kg``), units in the names."""

    def __post_init__(self) -> None:
        if self.kind not in EVENT_KINDS:
            raise InvalidValueError(
                f"event kind must be one of {', '.join(EVENT_KINDS)}, got {self.kind!r}"
            )
        object.__setattr__(self, "t_s", float(self.t_s))
        object.__setattr__(self, "values", {str(k): float(v) for k, v in self.values.items()})

    def to_json_dict(self) -> dict[str, Any]:
        """``{"kind", "t_s", "message", "values"}``."""
        return {
            "kind": self.kind,
            "t_s": self.t_s,
            "message": self.message,
            "values": dict(self.values),
        }

    @classmethod
    def from_json_dict(cls, obj: Mapping[str, Any]) -> EstimateEvent:
        """Inverse of :meth:`to_json_dict` (``message`` and ``values`` optional)."""
        return cls(
            kind=str(obj["kind"]),
            t_s=float(obj["t_s"]),
            message=str(obj.get("message", "")),
            values=dict(obj.get("values", {})),
        )


@dataclass(frozen=True)
class FitDiagnostics:
    """What a batch fit did with the samples (rejections, noise levels, dwell poses).

    Serialised into EST.json as ``rejected``, ``noise``, ``dwell_quats_wxyz`` and
    ``samples_per_dwell`` (:meth:`to_json_fields`, :meth:`from_json_fields`).
    """

    n_invalid: int
    """Rows with a non-finite field."""
    n_moving: int
    """Valid rows taken while the wrist rotated."""
    n_outliers: int
    """Quasi-static rows rejected as gross errors (kicks, spikes)."""
    force_noise_n: float
    """Estimated force noise σ_f, N."""
    torque_noise_nm: float
    """Estimated torque noise σ_τ, N·m."""
    autocorrelation: float
    """Lag-1 autocorrelation of the residuals (covariance inflated by (1+ρ)/(1−ρ))."""
    dwell_quats_wxyz: NDArray[np.float64]
    """Mean sensor orientation in the world of each dwell that entered the fit (k, 4),
    unit quaternions (w, x, y, z), in time order, in the hemisphere ``w >= 0`` (q and −q are
    the same rotation; one sign is kept so that files and comparisons agree)."""
    samples_per_dwell: float
    """Samples that entered the fit per dwell (the size of the next dwell, for
    :func:`~heftkit.estimation.propose_from_estimate`)."""
    iterations: int | None = None
    """EM iterations run; None when read back from EST.json (which does not store it)."""
    n_saturated: int = 0
    """Quasi-static rows left out because a channel was clipped at the sensor's range."""
    n_other_segment: int = 0
    """Quasi-static rows left out because they belong to another payload (after a change,
    only the selected segment is estimated)."""
    noise_std_per_axis: NDArray[np.float64] | None = None
    """Estimated noise std of each channel (6,): fx, fy, fz (N), τx, τy, τz (N·m)."""
    dwell_spread: NDArray[np.float64] | None = None
    """Estimated per-dwell random effect (3,): orientation error std (rad), force-bias
    and torque-bias wander std (N, N·m); zeros when the dwells agree up to noise."""

    def __post_init__(self) -> None:
        for name in ("n_invalid", "n_moving", "n_outliers", "n_saturated", "n_other_segment"):
            object.__setattr__(self, name, int(getattr(self, name)))
        for name, n in (("noise_std_per_axis", 6), ("dwell_spread", 3)):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, as_array(getattr(self, name), (n,), name))
        for name in ("force_noise_n", "torque_noise_nm", "autocorrelation", "samples_per_dwell"):
            object.__setattr__(self, name, float(getattr(self, name)))
        quats = np.asarray(self.dwell_quats_wxyz, dtype=np.float64).reshape(-1, 4)
        quats = np.where(quats[:, :1] < 0, -quats, quats)  # one hemisphere: w >= 0
        object.__setattr__(self, "dwell_quats_wxyz", as_array(quats, (None, 4), "dwell_quats_wxyz"))

    @property
    def n_dwell(self) -> int:
        """Number of dwells that entered the fit."""
        return int(self.dwell_quats_wxyz.shape[0])

    def to_json_fields(self) -> dict[str, Any]:
        """The EST.json fields ``rejected``, ``noise``, ``dwell_quats_wxyz``,
        ``samples_per_dwell``."""
        noise: dict[str, Any] = {
            "force_std_n": self.force_noise_n,
            "torque_std_nm": self.torque_noise_nm,
            "lag1_autocorrelation": self.autocorrelation,
        }
        if self.noise_std_per_axis is not None:
            noise["std_per_axis"] = self.noise_std_per_axis.tolist()
        if self.dwell_spread is not None:
            noise["dwell_orientation_std_rad"] = float(self.dwell_spread[0])
            noise["dwell_force_bias_std_n"] = float(self.dwell_spread[1])
            noise["dwell_torque_bias_std_nm"] = float(self.dwell_spread[2])
        return {
            "rejected": {
                "invalid": self.n_invalid,
                "moving": self.n_moving,
                "outlier": self.n_outliers,
                "saturated": self.n_saturated,
                "other_segment": self.n_other_segment,
            },
            "noise": noise,
            "dwell_quats_wxyz": self.dwell_quats_wxyz.tolist(),
            "samples_per_dwell": self.samples_per_dwell,
        }

    @classmethod
    def from_json_fields(cls, obj: dict[str, Any]) -> FitDiagnostics:
        """Inverse of :meth:`to_json_fields`.

        Raises
        ------
        KeyError, TypeError, ValueError
            On a missing or malformed field (the EST.json reader turns them into
            :class:`~heftkit.errors.DataFormatError`).
        """
        rejected, noise = obj["rejected"], obj["noise"]
        spread_keys = (
            "dwell_orientation_std_rad",
            "dwell_force_bias_std_n",
            "dwell_torque_bias_std_nm",
        )
        spread = (
            np.array([noise[k] for k in spread_keys], dtype=np.float64)
            if all(k in noise for k in spread_keys)
            else None
        )
        return cls(
            n_invalid=rejected["invalid"],
            n_moving=rejected["moving"],
            n_outliers=rejected["outlier"],
            force_noise_n=noise["force_std_n"],
            torque_noise_nm=noise["torque_std_nm"],
            autocorrelation=noise["lag1_autocorrelation"],
            dwell_quats_wxyz=obj["dwell_quats_wxyz"],
            samples_per_dwell=obj["samples_per_dwell"],
            n_saturated=rejected.get("saturated", 0),
            n_other_segment=rejected.get("other_segment", 0),
            noise_std_per_axis=noise.get("std_per_axis"),
            dwell_spread=spread,
        )

    #: The EST.json keys :meth:`to_json_fields` writes.
    JSON_FIELDS = ("rejected", "noise", "dwell_quats_wxyz", "samples_per_dwell")


@dataclass(frozen=True)
class PayloadEstimate:
    """Posterior summary of a held payload, in the sensor (EE1) frame.

    The JSON form (:meth:`to_json_dict`) is the ``heftkit estimate`` output contract.
    """

    mass_kg: float
    """Posterior mean mass, kg."""
    mass_std_kg: float
    """Posterior standard deviation of the mass, kg."""
    com_m: NDArray[np.float64]
    """Posterior mean centre of mass (3,) in the sensor frame, m."""
    com_cov_m2: NDArray[np.float64]
    """Posterior covariance of the COM (3, 3), m²."""
    force_bias_n: NDArray[np.float64] | None = None
    """Estimated force offset of the sensor (3,), N; None when the sensor is taken as tared."""
    torque_bias_nm: NDArray[np.float64] | None = None
    """Estimated torque offset of the sensor (3,), N·m; None when taken as tared."""
    n_samples: int = 0
    """Rows in the input log."""
    n_used: int = 0
    """Samples that entered the fit."""
    n_rejected: int = 0
    """Samples left out (invalid rows, motion, outliers): ``n_samples - n_used``."""
    warnings: tuple[str, ...] = ()
    """Human-readable notes on poorly observed directions and rejected data."""
    gravity_mps2: float = STANDARD_GRAVITY_MPS2
    """Magnitude of gravity used to turn weight into mass, m/s²."""
    theta: NDArray[np.float64] | None = None
    """Posterior mean of θ = (m, m·c, b_f, b_τ) (p,), p = 10 with bias and 4 without (units:
    kg, kg·m, N, N·m); None when the estimator has no such posterior."""
    theta_cov: NDArray[np.float64] | None = None
    """Posterior covariance of θ (p, p); given exactly when ``theta`` is."""
    diagnostics: FitDiagnostics | None = None
    """What the batch fit did (rejections, noise, dwells); None after online updates and for
    the reference estimators."""
    events: tuple[EstimateEvent, ...] = ()
    """What the fit detected in the log, machine-readable (payload change, saturation,
    dwell disagreement); each is also worded in ``warnings``."""

    def __post_init__(self) -> None:
        for name in ("mass_kg", "mass_std_kg"):
            value = float(getattr(self, name))
            if not np.isfinite(value):
                raise InvalidValueError(f"{name} must be finite, got {value!r}")
            object.__setattr__(self, name, value)
        check_positive(self.gravity_mps2, "gravity_mps2")
        object.__setattr__(self, "com_m", as_array(self.com_m, (3,), "com_m"))
        cov = as_array(self.com_cov_m2, (3, 3), "com_cov_m2")
        object.__setattr__(self, "com_cov_m2", 0.5 * (cov + cov.T))
        for name in ("force_bias_n", "torque_bias_nm"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, as_array(value, (3,), name))
        object.__setattr__(self, "warnings", tuple(self.warnings))
        object.__setattr__(self, "events", tuple(self.events))
        if (self.theta is None) != (self.theta_cov is None):
            raise InvalidValueError("theta and theta_cov must be given together")
        if self.theta is not None and self.theta_cov is not None:
            theta = as_array(self.theta, (None,), "theta")
            if theta.shape[0] not in N_PARAMS.values():
                raise InvalidValueError(
                    f"theta must have {' or '.join(map(str, N_PARAMS.values()))} entries, "
                    f"got {theta.shape[0]}"
                )
            p = theta.shape[0]
            object.__setattr__(self, "theta", theta)
            object.__setattr__(self, "theta_cov", as_array(self.theta_cov, (p, p), "theta_cov"))

    @property
    def weight_n(self) -> float:
        """Posterior mean weight ``mass_kg * gravity_mps2``, N."""
        return self.mass_kg * self.gravity_mps2

    @property
    def weight_std_n(self) -> float:
        """Standard deviation of the weight, N."""
        return self.mass_std_kg * self.gravity_mps2

    def to_json_dict(self) -> dict[str, Any]:
        """The ``heftkit estimate`` JSON object: the contract fields, ``gravity_mps2``, then the
        diagnostics and the posterior of θ where present (docs/formats-log.md)."""
        out: dict[str, Any] = {
            "mass_kg": self.mass_kg,
            "mass_std_kg": self.mass_std_kg,
            "com_m": self.com_m.tolist(),
            "com_cov_m2": self.com_cov_m2.tolist(),
            "force_bias_n": None if self.force_bias_n is None else self.force_bias_n.tolist(),
            "torque_bias_nm": None if self.torque_bias_nm is None else self.torque_bias_nm.tolist(),
            "n_samples": int(self.n_samples),
            "n_used": int(self.n_used),
            "n_rejected": int(self.n_rejected),
            "warnings": list(self.warnings),
            "events": [e.to_json_dict() for e in self.events],
            "gravity_mps2": self.gravity_mps2,
        }
        if self.diagnostics is not None:
            out.update(self.diagnostics.to_json_fields())
        if self.theta is not None and self.theta_cov is not None:
            out["posterior"] = {
                "parameter_names": list(parameter_names(self.theta.shape[0] == N_PARAMS[True])),
                "mean": self.theta.tolist(),
                "cov": self.theta_cov.tolist(),
            }
        return out
