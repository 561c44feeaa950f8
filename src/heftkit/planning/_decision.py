"""The Fig. 8 decision: grasp, probe the COM again, or probe the shape — and where.

Paper Sec. V-E: if the best particle's heuristic is below ``h_th`` no grasp is attempted.
The property to improve follows from ``α = 1 − h_sp/h_m`` over the particle set, with
``h_sp`` the shape heuristic: ``α < 0`` (``h_m < h_sp``) asks for a better COM/weight — the
object is rotated again (Sec. III-A); ``α > 0`` asks for more shape — EE2 probes "near the
most uncertain portions of the GPIS". Whichever sign holds for most of the set decides.

The next shape probe is a point on the estimated (mean) surface inside the reachable
workspace with the largest GPIS variance, among the particles whose wrench heuristic is in
the upper part of the on-surface set (a probe where a good support could be); its direction
is the estimated inward normal (the approach). For a COM probe the "point" is the current
COM estimate and the direction its least certain axis (the covariance's leading
eigenvector); the wrist rotation itself is chosen by the estimation stage.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit._validation import as_array
from heftkit.errors import InsufficientDataError, InvalidValueError
from heftkit.planning._config import DecisionConfig

__all__ = [
    "Action",
    "NextProbe",
    "decide",
    "next_com_probe",
    "next_shape_probe",
    "probe_fraction",
]

Action = Literal["grasp", "probe_com", "probe_shape"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class NextProbe:
    """Where to probe next: a point and a unit direction in the EE1 frame."""

    kind: Literal["shape", "com"]
    """``"shape"``: touch ``point_m`` moving along ``direction``; ``"com"``: re-estimate the
    COM, ``point_m`` its current estimate and ``direction`` its least certain axis."""
    point_m: Array
    """Point (3,), m."""
    direction: Array
    """Unit direction (3,)."""

    def to_json_dict(self) -> dict[str, Any]:
        """``{"kind", "point_m", "direction"}`` for PLAN.json."""
        return {
            "kind": self.kind,
            "point_m": self.point_m.tolist(),
            "direction": self.direction.tolist(),
        }


def probe_fraction(h_shape: ArrayLike, h_m: float, weights: ArrayLike | None = None) -> float:
    """Weighted fraction of particles with ``α = 1 − h_shape/h_m < 0``.

    Parameters
    ----------
    h_shape
        Shape heuristics (n,) of the particle set.
    h_m
        COM/weight heuristic, > 0.
    weights
        Multiplicities (n,) ≥ 0 (e.g. resampling counts); default equal.
    """
    hs = as_array(h_shape, (None,), "h_shape")
    if len(hs) == 0:
        raise InsufficientDataError("the particle set is empty")
    if not h_m > 0:
        raise InvalidValueError(f"h_m must be > 0, got {h_m!r}")
    w = np.ones(len(hs)) if weights is None else as_array(weights, (len(hs),), "weights")
    if np.any(w < 0) or w.sum() <= 0:
        raise InvalidValueError("weights must be non-negative and not all zero")
    alpha = 1.0 - hs / h_m
    return float(w[alpha < 0].sum() / w.sum())


def next_shape_probe(
    points_m: ArrayLike,
    mean: ArrayLike,
    var: ArrayLike,
    inward_normals: ArrayLike,
    h_wrench: ArrayLike,
    config: DecisionConfig | None = None,
) -> NextProbe:
    """The most uncertain on-surface particle worth touching (see the module docstring).

    Parameters
    ----------
    points_m
        Particles (n, 3) in EE1 (all inside the reachable workspace), m.
    mean, var
        GPIS mean (n,) and variance (n,) there.
    inward_normals
        Unit inward normals (n, 3).
    h_wrench
        Wrench heuristics (n,).
    config
        Surface band and wrench quantile.
    """
    cfg = config or DecisionConfig()
    x = as_array(points_m, (None, 3), "points_m")
    mu = as_array(mean, (len(x),), "mean")
    v = as_array(var, (len(x),), "var")
    n_in = as_array(inward_normals, (len(x), 3), "inward_normals")
    hw = as_array(h_wrench, (len(x),), "h_wrench")
    if len(x) == 0:
        raise InsufficientDataError("no particles to choose a probe from")
    candidates = np.flatnonzero(np.abs(mu) <= cfg.surface_band_m)
    if len(candidates) == 0:
        candidates = np.array([int(np.argmin(np.abs(mu)))])
    good = candidates[hw[candidates] >= np.quantile(hw[candidates], cfg.probe_wrench_quantile)]
    best = int(good[np.argmax(v[good])])
    # The touch target: the particle moved onto the mean surface along the normal.
    target = x[best] + mu[best] * n_in[best]
    return NextProbe(kind="shape", point_m=target, direction=n_in[best].copy())


def next_com_probe(com_m: ArrayLike, com_cov_m2: ArrayLike) -> NextProbe:
    """COM probe: the COM estimate (3,) and the leading eigenvector of its covariance (3, 3)."""
    c = as_array(com_m, (3,), "com_m")
    cov = as_array(com_cov_m2, (3, 3), "com_cov_m2")
    _, vecs = np.linalg.eigh(0.5 * (cov + cov.T))
    axis = vecs[:, -1]
    if axis[int(np.argmax(np.abs(axis)))] < 0:
        axis = -axis
    return NextProbe(kind="com", point_m=c.copy(), direction=axis / np.linalg.norm(axis))


def decide(
    confidence: float,
    h_shape: ArrayLike,
    h_m: float,
    h_threshold: float,
    weights: ArrayLike | None = None,
) -> tuple[Action, float]:
    """The Fig. 8 rule: ``"grasp"`` when ``confidence ≥ h_threshold``, else the probe kind.

    Returns
    -------
    action, com_fraction
        The action and the weighted fraction of the set with ``α < 0``; a COM probe when that
        fraction exceeds one half.
    """
    if not np.isfinite(confidence) or not 0.0 <= confidence <= 1.0:
        raise InvalidValueError(f"confidence must lie in [0, 1], got {confidence!r}")
    frac = probe_fraction(h_shape, h_m, weights)
    if confidence >= h_threshold:
        return "grasp", frac
    return ("probe_com" if frac > 0.5 else "probe_shape"), frac
