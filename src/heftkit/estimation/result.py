"""The payload estimate: what every estimator reports and the ``estimate`` CLI writes."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from heftkit._validation import as_array, check_positive
from heftkit.errors import InvalidValueError

__all__ = ["STANDARD_GRAVITY_MPS2", "PayloadEstimate"]

#: Standard gravity, m/s² (the CLI's default ``--gravity``).
STANDARD_GRAVITY_MPS2 = 9.80665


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
    extras: dict[str, Any] = field(default_factory=dict)
    """Further JSON-serialisable details (rejection counts, noise, posterior, dwell poses)."""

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

    @property
    def weight_n(self) -> float:
        """Posterior mean weight ``mass_kg * gravity_mps2``, N."""
        return self.mass_kg * self.gravity_mps2

    @property
    def weight_std_n(self) -> float:
        """Standard deviation of the weight, N."""
        return self.mass_std_kg * self.gravity_mps2

    def to_json_dict(self) -> dict[str, Any]:
        """The ``heftkit estimate`` JSON object (contract fields first, then ``extras``)."""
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
            "gravity_mps2": self.gravity_mps2,
        }
        for key, value in self.extras.items():
            out.setdefault(key, value)
        return out
