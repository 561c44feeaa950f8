"""Helpers of the planning tests: an analytic implicit surface standing in for a GPIS."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit.estimation import PayloadEstimate


@dataclass(frozen=True)
class Prediction:
    mean: NDArray[np.float64]
    var: NDArray[np.float64] | None
    grad: NDArray[np.float64] | None


class SphereSurface:
    """Signed distance to a sphere; variance grows with the distance to "known" points.

    ``var(x) = var_scale · min_i ‖x − k_i‖²`` over the known points ``k_i`` (a made-up but
    GP-like variance: zero at the data, growing away from it). ``in_domain`` accepts a ball.
    """

    def __init__(
        self,
        center: ArrayLike,
        radius: float,
        known: ArrayLike,
        var_scale: float = 1.0,
        domain_radius: float = 10.0,
    ) -> None:
        self.center = np.asarray(center, dtype=float)
        self.radius = float(radius)
        self.known = np.asarray(known, dtype=float).reshape(-1, 3)
        self.var_scale = var_scale
        self.domain_radius = domain_radius
        self.calls = 0

    def predict(
        self, query_m: ArrayLike, *, return_var: bool = True, return_grad: bool = False
    ) -> Prediction:
        q = np.asarray(query_m, dtype=float)
        self.calls += len(q)
        rel = q - self.center
        dist = np.linalg.norm(rel, axis=1)
        mean = dist - self.radius
        var = None
        if return_var:
            d2 = ((q[:, None, :] - self.known[None, :, :]) ** 2).sum(-1).min(axis=1)
            var = self.var_scale * d2
        grad = rel / np.maximum(dist, 1e-12)[:, None] if return_grad else None
        return Prediction(mean, var, grad)

    def in_domain(self, query_m: ArrayLike) -> NDArray[np.bool_]:
        q = np.asarray(query_m, dtype=float)
        return np.asarray(np.linalg.norm(q - self.center, axis=1) <= self.domain_radius)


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
