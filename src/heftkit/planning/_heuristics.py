"""The paper's three particle heuristics (Section V A–C), each in [0, 1].

* Shape (V-A): ``h_shape = ½ e^{−C1 μ(x)²} + ½ e^{−C2 σ(x)²}`` with the GPIS mean ``μ`` and
  predictive standard deviation ``σ`` (so ``σ² `` is the GPIS variance); 1 on a surface
  point known exactly.
* Wrench equality (V-B): ``h_we = ½ e^{−C1 (1 − ‖w_r¹‖/‖w_r²‖)²} +
  ½ e^{−C2 (1 − ‖w‖/‖w‖_min)²}``; 1 where both hands carry equal norms and the norm is the
  smallest over the set. The second term's ``‖w‖`` is the paper's ``‖w_r²‖`` or the larger of
  the two norms (:attr:`~heftkit.planning.HeuristicConfig.wrench_reference`).
* COM and weight (V-C): ``h_m = ½ e^{−C1 Tr Λ} + ½ e^{−C2 σ_m/m}``, the same for every
  particle; ``Λ`` the COM covariance (m²) and ``σ_m/m`` the mass's **relative** standard
  deviation. The paper's ``σ_w`` in newtons made the confidence depend on the payload's
  size (200 kg ± 1 % scored as unsure, 0.1 kg ± 50 % as sure); a relative spread does not.

A zero denominator in a ratio is read as its limit: ``0/0 = 1`` (both zero: equal) and
``a/0 = ∞`` for ``a > 0`` (the term becomes 0), so no NaN can appear.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit._validation import as_array, check_positive
from heftkit.errors import InvalidValueError, ShapeError
from heftkit.planning._config import WRENCH_REFERENCES, HeuristicConfig, WrenchReference

__all__ = [
    "HeuristicValues",
    "combine_heuristics",
    "mass_heuristic",
    "shape_heuristic",
    "wrench_equality_heuristic",
]

Array = NDArray[np.float64]


def _ratio(num: Array, den: Array) -> Array:
    """``num / den`` with the limits ``0/0 = 1`` and ``a/0 = ∞`` (a > 0)."""
    out = np.full(np.broadcast(num, den).shape, np.inf)
    nz = den > 0
    with np.errstate(over="ignore"):
        np.divide(num, den, out=out, where=nz)
    out[~nz & (num == 0)] = 1.0
    return out


def shape_heuristic(mean: ArrayLike, var: ArrayLike, c1: float, c2: float) -> Array:
    """``h_shape`` (n,) from GPIS means (n,) and variances (n,) ≥ 0 (paper Sec. V-A)."""
    check_positive(c1, "c1")
    check_positive(c2, "c2")
    mu = as_array(mean, (None,), "mean")
    v = as_array(var, (len(mu),), "var")
    if np.any(v < 0):
        raise InvalidValueError(f"var must be >= 0, got min {v.min()!r}")
    return np.asarray(0.5 * np.exp(-c1 * mu**2) + 0.5 * np.exp(-c2 * v), dtype=np.float64)


def wrench_equality_heuristic(
    norm_ee1: ArrayLike,
    norm_ee2: ArrayLike,
    c1: float,
    c2: float,
    reference: WrenchReference = "max",
) -> Array:
    """``h_we`` (n,) from both hands' wrench norms (n,) ≥ 0 (paper Sec. V-B).

    Parameters
    ----------
    norm_ee1, norm_ee2
        Wrench norms ``‖w_r¹‖`` and ``‖w_r²‖`` per particle.
    c1, c2
        Positive constants of the equality and minimisation terms.
    reference
        ``"ee2"``: the minimisation term uses ``‖w_r²‖`` (the paper); ``"max"``: the larger
        of the two norms.
    """
    check_positive(c1, "c1")
    check_positive(c2, "c2")
    if reference not in WRENCH_REFERENCES:
        raise InvalidValueError(f"reference must be one of {WRENCH_REFERENCES}, got {reference!r}")
    n1 = as_array(norm_ee1, (None,), "norm_ee1")
    n2 = as_array(norm_ee2, (len(n1),), "norm_ee2")
    if len(n1) == 0:
        raise ShapeError("norm_ee1 must hold at least one particle")
    if np.any(n1 < 0) or np.any(n2 < 0):
        raise InvalidValueError("wrench norms must be >= 0")
    w = np.maximum(n1, n2) if reference == "max" else n2
    with np.errstate(over="ignore"):  # a huge ratio squares to inf: the term is then 0
        equal = np.exp(-c1 * (1.0 - _ratio(n1, n2)) ** 2)
        least = np.exp(-c2 * (1.0 - _ratio(w, np.full_like(w, w.min()))) ** 2)
    return np.asarray(0.5 * equal + 0.5 * least, dtype=np.float64)


def mass_heuristic(com_cov_m2: ArrayLike, mass_rel_std: float, c1: float, c2: float) -> float:
    """``h_m`` from the COM covariance (3, 3), m², and the mass's relative std ``σ_m/m`` ≥ 0
    (dimensionless) (paper Sec. V-C, made scale-free)."""
    check_positive(c1, "c1")
    check_positive(c2, "c2")
    cov = as_array(com_cov_m2, (3, 3), "com_cov_m2")
    trace = float(np.trace(cov))
    if trace < 0 or mass_rel_std < 0 or not np.isfinite(mass_rel_std):
        raise InvalidValueError(
            f"Tr Λ and the relative mass std must be >= 0, got {trace!r} and {mass_rel_std!r}"
        )
    return float(0.5 * np.exp(-c1 * trace) + 0.5 * np.exp(-c2 * mass_rel_std))


@dataclass(frozen=True)
class HeuristicValues:
    """The three heuristics per particle and their combination."""

    shape: Array
    """``h_shape`` (n,)."""
    wrench: Array
    """``h_we`` (n,)."""
    mass: float
    """``h_m`` (the same for every particle)."""
    combined: Array
    """``(h_shape + h_we + h_m)/3`` (n,): the paper's sum scaled to [0, 1]."""


def combine_heuristics(
    mean: ArrayLike,
    var: ArrayLike,
    norm_ee1: ArrayLike,
    norm_ee2: ArrayLike,
    com_cov_m2: ArrayLike,
    mass_rel_std: float,
    config: HeuristicConfig | None = None,
) -> HeuristicValues:
    """All three heuristics and their combination for one particle set (shapes as above)."""
    cfg = config or HeuristicConfig()
    hs = shape_heuristic(mean, var, cfg.shape_c1, cfg.shape_c2)
    hw = wrench_equality_heuristic(
        norm_ee1, norm_ee2, cfg.wrench_c1, cfg.wrench_c2, cfg.wrench_reference
    )
    hm = mass_heuristic(com_cov_m2, mass_rel_std, cfg.mass_c1, cfg.mass_c2)
    return HeuristicValues(shape=hs, wrench=hw, mass=hm, combined=(hs + hw + hm) / 3.0)
