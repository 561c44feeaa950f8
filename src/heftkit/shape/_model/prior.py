"""Prior pieces of the shape GP: the prior mean, boundary points and free-space sites.

* Sphere prior mean: ``m(x) = ‖x − c‖ − r``, the signed distance to a sphere fitted to the
  contacts *and their normals* by linear least squares, ``min_{c,r} Σ ‖x_i − r n_i − c‖²``
  (each contact says "the centre lies r behind me along my normal").
* Boundary points S: a Fibonacci lattice, evenly spread on a sphere.
* Free-space sites: a point known to be outside is the inequality φ(x) > δ. Given the
  current posterior N(μ, s²) at x, assumed-density filtering / expectation propagation
  (Minka 2001; Rasmussen & Williams 2006, Sec. 3.6) replaces the step likelihood by the
  Gaussian site N(ỹ, ν̃) whose product with N(μ, s²) has the moments of the truncated
  posterior. The site's value and noise both follow from the data; a satisfied constraint
  (μ ≫ δ) yields ν̃ → ∞ and is skipped, so no made-up value is ever imposed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.special import log_ndtr

__all__ = ["PriorMean", "fibonacci_sphere", "fit_sphere", "free_space_site", "sphere_mean"]

_LOG_SQRT_2PI = 0.5 * np.log(2.0 * np.pi)
#: Floor on the truncated-posterior variance, as a fraction of the cavity variance.
_MIN_TILTED_FRACTION = 1e-8


def fibonacci_sphere(n: int, radius: float) -> NDArray[np.float64]:
    """``n`` points spread evenly on a sphere of ``radius`` (m) about the origin, (n, 3)."""
    i = np.arange(n, dtype=np.float64) + 0.5
    z = 1.0 - 2.0 * i / n
    rho = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    theta = np.pi * (3.0 - np.sqrt(5.0)) * i
    return radius * np.column_stack([rho * np.cos(theta), rho * np.sin(theta), z])


def fit_sphere(
    points: NDArray[np.float64], normals: NDArray[np.float64], max_radius: float
) -> tuple[NDArray[np.float64], float]:
    """Sphere ``(centre (3,), radius)`` fitted to contacts with outward normals, m.

    Solves ``min_{c,r} Σ ‖x_i − r n_i − c‖²``; falls back to the centroid and the mean
    distance to it when the fit is degenerate (r outside ``(0, max_radius]``).
    """
    n = points.shape[0]
    A = np.zeros((3 * n, 4))
    A[:, :3] = np.tile(np.eye(3), (n, 1))
    A[:, 3] = normals.reshape(-1)
    sol, *_ = np.linalg.lstsq(A, points.reshape(-1), rcond=None)
    centre: NDArray[np.float64] = np.asarray(sol[:3], dtype=np.float64)
    radius = float(sol[3])
    if not (0.0 < radius <= max_radius) or not np.all(np.isfinite(sol)):
        centre = points.mean(axis=0)
        radius = float(np.mean(np.linalg.norm(points - centre, axis=1)))
    return centre, radius


def sphere_mean(
    x: NDArray[np.float64], centre: NDArray[np.float64], radius: float, *, grad: bool = False
) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """Signed distance to the sphere, (q,), and optionally its gradient, (q, 3)."""
    diff = x - centre
    dist = np.sqrt(np.einsum("ij,ij->i", diff, diff))
    value = dist - radius
    if not grad:
        return value, None
    return value, diff / np.maximum(dist, np.finfo(np.float64).tiny)[:, None]


@dataclass(frozen=True)
class PriorMean:
    """The prior mean m(x) of φ, centred frame: zero, or the signed distance to a sphere."""

    center: NDArray[np.float64]
    """Centre of the sphere (3,), m (zeros for the zero mean)."""
    radius: float
    """Radius of the sphere, m (0 for the zero mean)."""
    is_zero: bool
    """The zero mean (``GPISConfig.prior_mean = "zero"``): m ≡ 0."""

    @classmethod
    def zero(cls) -> PriorMean:
        """m(x) = 0 (the paper's GP)."""
        return cls(center=np.zeros(3), radius=0.0, is_zero=True)

    @classmethod
    def sphere(cls, center: NDArray[np.float64], radius: float) -> PriorMean:
        """m(x) = ‖x − center‖ − radius."""
        return cls(center=center, radius=radius, is_zero=False)

    def __call__(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """m at points x (q, 3), (q,)."""
        return self.with_gradient(x, False)[0]

    def with_gradient(
        self, x: NDArray[np.float64], grad: bool
    ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
        """m (q,) and, with ``grad``, ∇m (q, 3) at points x (q, 3)."""
        if self.is_zero:
            return np.zeros(x.shape[0]), (np.zeros((x.shape[0], 3)) if grad else None)
        return sphere_mean(x, self.center, self.radius, grad=grad)


def free_space_site(
    mu: NDArray[np.float64], var: NDArray[np.float64], margin: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Gaussian site for the constraint ``φ > margin`` given the posterior N(mu, var).

    Parameters
    ----------
    mu, var : ndarray, shape (k,)
        Posterior mean (m) and latent variance (m², > 0) of φ at the free points.
    margin : float
        The constraint threshold δ, m.

    Returns
    -------
    value : ndarray, shape (k,)
        Pseudo-observation ỹ, m.
    noise : ndarray, shape (k,)
        Its noise variance ν̃, m² (``inf`` where the constraint adds nothing).
    relative_precision : ndarray, shape (k,)
        ``var / ν̃``: how much the site sharpens the posterior.
    """
    s = np.sqrt(var)
    alpha = (mu - margin) / s
    # λ = N(α)/Φ(α), stable for very negative α through log Φ.
    lam = np.exp(-0.5 * alpha**2 - _LOG_SQRT_2PI - log_ndtr(alpha))
    m_hat = mu + s * lam
    shrink = np.maximum(1.0 - lam * (lam + alpha), _MIN_TILTED_FRACTION)
    v_hat = var * shrink
    tau = 1.0 / v_hat - 1.0 / var  # site precision
    rel = tau * var
    with np.errstate(divide="ignore", invalid="ignore"):
        noise = np.where(rel > 0.0, 1.0 / tau, np.inf)
        value = np.where(rel > 0.0, (m_hat / v_hat - mu / var) / tau, mu)
    return value, noise, np.maximum(rel, 0.0)
