"""Helpers of the planning tests: payload estimates; the analytic surface is in tests/surfaces.py."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from heftkit.estimation import PayloadEstimate
from surfaces import SphereSurface

__all__ = ["SphereSurface", "make_estimate"]


def make_estimate(
    mass_kg: float = 10.0,
    com_m: ArrayLike = (0.0, 0.0, 0.3),
    com_std_m: float = 0.005,
    mass_std_kg: float = 0.05,
) -> PayloadEstimate:
    return PayloadEstimate(
        mass_kg=mass_kg,
        mass_std_kg=mass_std_kg,
        com_m=np.asarray(com_m, dtype=float),
        com_cov_m2=np.eye(3) * com_std_m**2,
    )
