"""Confirming touches: a better support off the probed contacts, trusted only once touched.

The planner's best answer is usually one of the probed contacts (their position and normal
are measured), yet the best support on the object is rarely exactly there. A GPIS cannot say
whether a face seen at one touch continues a centimetre further: its variance depends on
where the data are, not on their values (docs/benchmarks-planning.md: AUC ≈ 0.6 between
safe and unsafe off-contact supports). So instead of trusting the mean surface, the planner
names the most promising off-contact support and asks for one touch there along the very
push EE2 would make; the touch either confirms it (a new measured contact, which the next
plan can choose) or refutes it (free space along the approach). This is the paper's Fig. 8
probing loop aimed at the support itself rather than at the most uncertain region.

Two kinds of candidates are compared by their expected larger wrench norm
``max(E‖w_r¹‖, ‖f₂‖)`` (the planner's own statics and force model):

``"particle"``
    Evaluated particles on the GPIS mean surface (``|μ| ≤ max_surface_offset_m``), away
    from the probed contacts.
``"curvature"``
    Hypotheses next to each probed contact: on a convex part the outward normal turns
    towards the direction of travel, so stepping ``r sin θ / sin θ_max`` along the tangent
    ``t`` hypothesises the normal ``cos θ n + sin θ t``. Thin members, edges and rounded
    parts (where the best support is often just around the corner from a touch) are found
    this way; a touch tells whether the hypothesis holds.

A candidate is proposed only when it beats the best probed contact by ``margin`` of the
initial EE1 norm, and never within ``exclusion_radius_m`` of an earlier touch's target.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from heftkit._validation import as_array
from heftkit.planning._config import ConfirmationConfig, ForceConfig
from heftkit.planning._pool import ParticleEvaluation, ParticleOrigin
from heftkit.planning._support import choose_support_forces
from heftkit.planning._uncertainty import PayloadHypotheses

__all__ = ["CandidateSource", "ConfirmingTouch", "curvature_candidates", "propose_confirming_touch"]

Array = NDArray[np.float64]

CandidateSource = Literal["particle", "curvature"]


@dataclass(frozen=True)
class ConfirmingTouch:
    """A touch that would confirm a support better than any probed contact (EE1 frame)."""

    point_m: Array
    """Candidate support point (3,), m."""
    direction: Array
    """Unit push direction (3,) (the hypothesised inward normal): the touch approaches
    ``point_m`` along it, as EE2 would."""
    force_n: Array
    """The support force (3,) EE2 would apply there if confirmed, N."""
    predicted_larger_norm: float
    """Expected larger wrench norm ``max(E‖w_r¹‖, ‖f₂‖)`` there, N (the planner's norm,
    :attr:`heftkit.planning.ForceConfig.wrench_norm`)."""
    best_contact_larger_norm: float
    """The same for the best probed contact."""
    source: CandidateSource
    """``"particle"`` (on the GPIS mean surface) or ``"curvature"`` (next to a contact)."""

    def start_m(self, approach_m: float) -> Array:
        """Where the touch starts: ``approach_m`` outside the candidate along the push."""
        out: Array = self.point_m - approach_m * self.direction
        return out

    def to_json_dict(self) -> dict[str, Any]:
        """``{"point_m", "direction", "force_n", "predicted_larger_norm", ...}``."""
        return {
            "point_m": self.point_m.tolist(),
            "direction": self.direction.tolist(),
            "force_n": self.force_n.tolist(),
            "predicted_larger_norm": self.predicted_larger_norm,
            "best_contact_larger_norm": self.best_contact_larger_norm,
            "source": self.source,
        }


def curvature_candidates(
    contacts_m: ArrayLike, normals: ArrayLike, config: ConfirmationConfig
) -> tuple[Array, Array]:
    """Hypothesised supports next to each contact (module docstring, ``"curvature"``).

    Parameters
    ----------
    contacts_m : array_like, shape (k, 3)
        Probed contact points, m.
    normals : array_like, shape (k, 3)
        Their measured outward unit normals.
    config
        Tilts, azimuths and step length.

    Returns
    -------
    points_m : ndarray, shape (k · T · A, 3)
        Candidate points (T tilts, A azimuths per contact), m.
    normals : ndarray, shape (k · T · A, 3)
        Hypothesised outward unit normals there.
    """
    p = as_array(contacts_m, (None, 3), "contacts_m")
    n = as_array(normals, (len(p), 3), "normals")
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    # Two unit tangents per contact: the null space of the normal.
    helper = np.where(np.abs(n[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    a = np.cross(n, helper)
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b = np.cross(n, a)
    tilts = np.deg2rad(np.asarray(config.local_tilts_deg, dtype=float))
    az = np.linspace(0.0, 2.0 * np.pi, config.local_azimuths, endpoint=False)
    # t (k, A, 3): tangent directions; combined with tilts (T,) → (k, T, A, 3).
    t = np.cos(az)[None, :, None] * a[:, None, :] + np.sin(az)[None, :, None] * b[:, None, :]
    step = config.local_radius_m * np.sin(tilts) / np.sin(tilts.max())
    pts = p[:, None, None, :] + step[None, :, None, None] * t[:, None, :, :]
    nrm = (
        np.cos(tilts)[None, :, None, None] * n[:, None, None, :]
        + np.sin(tilts)[None, :, None, None] * t[:, None, :, :]
    )
    return pts.reshape(-1, 3), nrm.reshape(-1, 3)


def propose_confirming_touch(
    pool: ParticleEvaluation,
    hypotheses: PayloadHypotheses,
    gravity_mps2: ArrayLike,
    initial_norm: float,
    *,
    config: ConfirmationConfig,
    force_config: ForceConfig,
    excluded_m: ArrayLike | None = None,
) -> ConfirmingTouch | None:
    """The most promising support off the probed contacts, or None when none beats them.

    Parameters
    ----------
    pool
        The planner's evaluated particles; those of origin
        :attr:`~heftkit.planning._pool.ParticleOrigin.PROBED_CONTACT` are the probed contacts
        (their ``surface.grad`` rows are the measured outward unit normals). Without any,
        there is nothing to confirm against: None.
    hypotheses
        COM/weight hypotheses of the plan.
    gravity_mps2 : array_like, shape (3,)
        Gravity in EE1, m/s².
    initial_norm
        EE1's wrench norm holding alone (the margin's scale).
    config
        Candidates, margin and exclusion.
    force_config
        The planner's force model (the candidates are judged as the particles are).
    excluded_m : array_like, shape (e, 3), optional
        Targets of earlier confirming touches (not proposed again).
    """
    cfg = config
    contact = pool.is_from(ParticleOrigin.PROBED_CONTACT)
    if not np.any(contact):
        return None
    larger = np.maximum(pool.forces.norm_ee1, pool.forces.norm_ee2)
    larger = np.where(pool.valid, larger, np.inf)
    best_contact = float(np.min(larger[contact]))
    seeds = pool.points_m[contact]
    seed_normals = pool.surface.grad[contact]
    dist, _ = cKDTree(seeds).query(pool.points_m)
    ok = (
        (np.asarray(dist) > cfg.min_seed_distance_m)
        & (np.abs(pool.surface.mean) <= cfg.max_surface_offset_m)
        & np.isfinite(larger)
        & pool.forces.within_limits
        & ~contact
    )
    excluded = None if excluded_m is None else as_array(excluded_m, (None, 3), "excluded_m")
    excluded_tree = cKDTree(excluded) if excluded is not None and len(excluded) else None

    def not_excluded(points: Array) -> NDArray[np.bool_]:
        if excluded_tree is None:
            return np.ones(len(points), dtype=bool)
        near, _ = excluded_tree.query(points)
        return np.asarray(near) > cfg.exclusion_radius_m

    ok &= not_excluded(pool.points_m)
    cand_p = np.where(ok, larger, np.inf)
    j = int(np.argmin(cand_p))
    best: tuple[float, Array, Array, Array, CandidateSource] | None = None
    if np.isfinite(cand_p[j]):
        f = pool.forces.forces_n[j]
        best = (float(cand_p[j]), pool.points_m[j], pool.inward_normals[j], f, "particle")

    pts, nrm_out = curvature_candidates(seeds, seed_normals, cfg)
    forces = choose_support_forces(pts, -nrm_out, hypotheses, gravity_mps2, force_config)
    local = np.where(
        not_excluded(pts) & forces.within_limits,
        np.maximum(forces.norm_ee1, forces.norm_ee2),
        np.inf,
    )
    k = int(np.argmin(local))
    if np.isfinite(local[k]) and (best is None or local[k] < best[0]):
        best = (float(local[k]), pts[k], -nrm_out[k], forces.forces_n[k], "curvature")
    if best is None or not best[0] < best_contact - cfg.margin * initial_norm:
        return None
    value, point, inward, force, source = best
    magnitude = float(np.linalg.norm(force))
    direction = force / magnitude if magnitude > 0 else inward
    return ConfirmingTouch(
        point_m=np.array(point, dtype=float),
        direction=np.array(direction, dtype=float),
        force_n=np.array(force, dtype=float),
        predicted_larger_norm=value,
        best_contact_larger_norm=best_contact,
        source=source,
    )
