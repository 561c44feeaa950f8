"""Plausibility of touch data before a fit: the object's size and the normals' orientation.

Well-formed numbers can still be wrong: one row in millimetres, contacts from two frames, a
file in feet, normals that point into the object (a sign flipped in a force-to-normal
conversion). The GP fits any of them and meshes a blob; these checks refuse them instead and
name the rows that look wrong (issue 13 §3).

* **Extent.** The contacts' bounding-box diagonal must lie in
  [:attr:`GPISConfig.min_extent_m`, :attr:`GPISConfig.max_extent_m`] (the smallest object the
  touch noise resolves, the robot's reach). Rows far from the contacts' median are named.
* **Normals.** Outward normals point, mostly, away from the contacts' centroid. On a
  non-convex object many legitimately point toward it (the inner faces of a truss's struts:
  up to 67 % on the catalogue), so only a set in which more than
  :attr:`GPISConfig.max_inward_fraction` (80 %) do is refused, naming the inward rows. This
  catches a flipped sign on compact objects, not on open frames (a heuristic, not a proof).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from heftkit.errors import PlausibilityError
from heftkit.shape._config import GPISConfig

__all__ = ["MAX_NAMED_ROWS", "check_extent", "check_normals", "extent_m", "row_norms"]

#: Rows listed by name in a message (the count of the rest follows).
MAX_NAMED_ROWS = 8


def row_norms(v: NDArray[np.float64]) -> NDArray[np.float64]:
    """Euclidean norms (m,) of rows (m, 3), without overflow for entries up to ~1e308."""
    scale = np.max(np.abs(v), axis=1)
    safe = np.where(scale > 0.0, scale, 1.0)
    out: NDArray[np.float64] = scale * np.linalg.norm(v / safe[:, None], axis=1)
    return out


def extent_m(points: NDArray[np.float64]) -> float:
    """Bounding-box diagonal of points (m, 3), m (overflow-safe)."""
    span = np.ptp(points, axis=0)[None, :]
    return float(row_norms(span)[0])


def _rows(indices: NDArray[np.intp]) -> str:
    shown = ", ".join(str(int(i)) for i in indices[:MAX_NAMED_ROWS])
    more = indices.size - MAX_NAMED_ROWS
    return shown + (f" and {more} more" if more > 0 else "")


def check_extent(points: NDArray[np.float64], cfg: GPISConfig, what: str = "contact") -> float:
    """Refuse surface points (m, 3), m, whose extent the robot could not have touched.

    Parameters
    ----------
    points : ndarray, shape (m, 3)
        Contacts (and cloud points), m, input frame.
    cfg : GPISConfig
        ``min_extent_m`` and ``max_extent_m``.
    what : str
        What the rows are, for the message.

    Returns
    -------
    float
        The bounding-box diagonal, m.

    Raises
    ------
    PlausibilityError
        Diagonal above ``max_extent_m`` (naming the rows farthest from the median and their
        distance) or below ``min_extent_m``.
    """
    diag = extent_m(points)
    if diag > cfg.max_extent_m:
        median = np.median(points, axis=0)
        dist = row_norms(points - median)
        far = np.flatnonzero(dist > 0.5 * cfg.max_extent_m)
        far = far[np.argsort(-dist[far], kind="stable")]
        worst = int(far[0]) if far.size else int(np.argmax(dist))
        raise PlausibilityError(
            f"the {what}s span {diag:.3g} m (bounding-box diagonal), more than the robot's "
            f"reach GPISConfig.max_extent_m = {cfg.max_extent_m:g} m: {what} row(s) "
            f"{_rows(far) if far.size else worst} (0-based, in the order given) lie farther "
            f"than {0.5 * cfg.max_extent_m:g} m from the median of the {what}s "
            f"{np.round(median, 4).tolist()} (row {worst} at {points[worst].tolist()}, "
            f"{dist[worst]:.3g} m away); millimetres instead of metres, or rows from another "
            f"frame?"
        )
    if diag < cfg.min_extent_m:
        raise PlausibilityError(
            f"the {what}s span {diag:.3g} m (bounding-box diagonal), less than the smallest "
            f"object the shape model resolves, GPISConfig.min_extent_m = {cfg.min_extent_m:g} m "
            f"(contact noise {np.sqrt(cfg.noise_contact) * 1e3:.3g} mm); kilometres instead of "
            f"metres, or one spot touched repeatedly?"
        )
    return diag


def check_normals(
    points: NDArray[np.float64], normals: NDArray[np.float64], cfg: GPISConfig
) -> None:
    """Refuse contact normals (m, 3) that mostly point into the object.

    Parameters
    ----------
    points : ndarray, shape (m, 3)
        Contacts, m.
    normals : ndarray, shape (m, 3)
        Their unit normals, supposedly outward.
    cfg : GPISConfig
        ``max_inward_fraction``.

    Raises
    ------
    PlausibilityError
        More than ``max_inward_fraction`` of the normals point toward the contacts' centroid
        (the message names them).
    """
    radial = points - points.mean(axis=0)
    r = row_norms(radial)
    ok = r > 0.0
    cos = np.zeros(points.shape[0])
    cos[ok] = np.einsum("ij,ij->i", radial[ok], normals[ok]) / r[ok]
    inward = np.flatnonzero(cos < 0.0)
    counted = int(np.count_nonzero(ok))
    if counted and inward.size > cfg.max_inward_fraction * counted:
        raise PlausibilityError(
            f"{inward.size} of {counted} contact normals point toward the contacts' centroid "
            f"(more than GPISConfig.max_inward_fraction = {cfg.max_inward_fraction:g}): rows "
            f"{_rows(inward)} (0-based, in the order given); normals must point out of the "
            f"object (a flipped sign, e.g. the force on the object instead of on the finger?)"
        )
