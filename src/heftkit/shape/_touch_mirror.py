"""Touches that decide candidate mirror planes (opt-in ``NextTouchConfig.mirror_every``).

With ``GPISConfig(symmetry="detect")`` the largest drops in Chamfer come when a mirror plane
is accepted (docs/benchmarks-shape.md, round 4), and a plane is accepted or refused on the
mirror images of the contacts: *confirmed* where another touch saw the same face there,
*contradicted* where the model predicts otherwise (:mod:`heftkit.shape._model.symmetry`).
This rule aims a touch at the mirror image -- point and reflected normal -- of one existing
contact under the best candidate plane the model has not accepted: a hit there confirms the
plane (or, off the face, contradicts it); a miss puts free space where the plane says surface
is (an image with a free point the model holds within ``mirror_free_radius_m`` -- a probe
there missed -- counts as contradicted). Candidate planes are ranked by whether they pass
the score and outlier tests (those held back only by the support test first), then by
score; of a plane's contacts, those whose image is neither confirmed nor contradicted are
candidates, and the one whose image has the largest posterior σ is taken. The probe starts
``standoff_m`` outside the image along the reflected normal and approaches along its
opposite.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from heftkit.shape._config import GPISConfig
from heftkit.shape._model.symmetry import (
    MirrorPlane,
    candidate_planes,
    confirmed_images,
    plane_accepted,
    reflect_points,
    reflect_vectors,
)
from heftkit.shape._touch_config import NextTouchConfig, TouchCandidate
from heftkit.surface import UpdatableSurface

__all__ = ["mirror_due", "mirror_touch", "undecided_planes"]

#: A candidate plane whose normal is this close (|cos|) to an accepted one is that plane.
_SAME_PLANE_COS = 0.985


def _gpis_config(model: UpdatableSurface) -> GPISConfig | None:
    """The model's GPIS settings when it detects mirror planes, else None."""
    cfg = getattr(model, "config", None)
    if not isinstance(cfg, GPISConfig) or cfg.symmetry != "detect":
        return None
    return cfg


def _real_contacts(
    model: UpdatableSurface,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The model's real contacts and normals, (m, 3) each ((0, 3) if it exposes none)."""
    x = getattr(model, "contacts_m_", None)
    n = getattr(model, "normals_", None)
    if x is None or n is None:
        return np.zeros((0, 3)), np.zeros((0, 3))
    return np.asarray(x, dtype=np.float64), np.asarray(n, dtype=np.float64)


def mirror_due(model: UpdatableSurface, cfg: NextTouchConfig) -> bool:
    """Whether this call's first touch is a mirror touch: ``cfg.mirror_every`` > 0, the model
    detects symmetry, and its real contact count is a multiple of ``cfg.mirror_every``."""
    if cfg.mirror_every <= 0 or _gpis_config(model) is None:
        return False
    n = int(getattr(model, "n_contacts_", 0))
    return n % cfg.mirror_every == 0


def undecided_planes(model: UpdatableSurface) -> list[MirrorPlane]:
    """Candidate mirror planes of ``model`` that it has not accepted, best first.

    Scored with the model's own posterior (which holds the copies of accepted planes) on its
    real contacts; the order is: passing the score and outlier tests first, then by score.
    Empty when the model does not detect symmetry.
    """
    gcfg = _gpis_config(model)
    if gcfg is None:
        return []
    x, n = _real_contacts(model)
    if x.shape[0] < 2:
        return []
    gcfg = gcfg.for_extent(float(np.linalg.norm(x.max(axis=0) - x.min(axis=0))))
    accepted = np.asarray(getattr(model, "symmetry_planes_", np.zeros((0, 4))), dtype=np.float64)

    def predict(q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        pred = model.predict(q, return_var=True)
        assert pred.var is not None
        return np.asarray(pred.mean, dtype=np.float64), np.asarray(pred.var, dtype=np.float64)

    planes = candidate_planes(x, n, predict, model.in_domain, gcfg)
    out = [
        p
        for p in planes
        if not any(abs(float(p.normal @ a[:3])) >= _SAME_PLANE_COS for a in accepted)
    ]

    def passes_score(p: MirrorPlane) -> bool:
        return (
            p.score <= gcfg.symmetry_max_score and p.outlier_fraction <= gcfg.symmetry_max_outliers
        )

    out.sort(key=lambda p: (not passes_score(p), plane_accepted(p, gcfg), p.score))
    return out


def mirror_touch(
    model: UpdatableSurface, keep: NDArray[np.float64], cfg: NextTouchConfig
) -> TouchCandidate | None:
    """The touch at the most uncertain undecided mirror image of a contact (module
    docstring), or None when no candidate plane has one (outside the keep-out zones)."""
    gcfg = _gpis_config(model)
    if gcfg is None:
        return None
    x, n = _real_contacts(model)
    if x.shape[0] < 2:
        return None
    gcfg = gcfg.for_extent(float(np.linalg.norm(x.max(axis=0) - x.min(axis=0))))
    eps = gcfg.epsilon_m
    keep_tree = cKDTree(keep) if len(keep) else None
    free = np.asarray(getattr(model, "free_points_m_", np.zeros((0, 3))), dtype=np.float64)
    free_tree = cKDTree(free) if len(free) and cfg.mirror_free_radius_m > 0 else None
    for plane in undecided_planes(model):
        xr, nr = reflect_points(x, plane), reflect_vectors(n, plane)
        h = x @ plane.normal - plane.offset_m
        ok = ~confirmed_images(
            x, n, plane.normal, plane.offset_m, eps, gcfg.symmetry_confirm_radius * eps
        )
        ok &= np.abs(h) >= 2.0 * eps
        ok &= model.in_domain(xr)
        if keep_tree is not None:
            ok &= keep_tree.query(xr)[0] >= cfg.keep_out_radius_m
        if free_tree is not None:
            ok &= free_tree.query(xr)[0] >= cfg.mirror_free_radius_m
        idx = np.flatnonzero(ok)
        if not len(idx):
            continue
        rows = np.vstack([xr[idx], xr[idx] + eps * nr[idx], xr[idx] - eps * nr[idx]])
        inside = model.in_domain(rows).reshape(3, -1).all(axis=0)
        idx = idx[inside]
        if not len(idx):
            continue
        rows = np.vstack([xr[idx], xr[idx] + eps * nr[idx], xr[idx] - eps * nr[idx]])
        pred = model.predict(rows, return_var=True)
        assert pred.var is not None
        k = len(idx)
        y = np.concatenate([np.zeros(k), np.full(k, eps), np.full(k, -eps)])
        nu = np.concatenate([np.full(k, gcfg.noise_contact), np.full(2 * k, gcfg.noise_normal)])
        var = np.maximum(np.asarray(pred.var, dtype=np.float64), 0.0)
        z2 = (y - np.asarray(pred.mean, dtype=np.float64)) ** 2 / (var + nu)
        contradicted = np.max(z2.reshape(3, k), axis=0) >= gcfg.symmetry_z_cap**2
        open_ = np.flatnonzero(~contradicted)
        if not len(open_):
            continue
        j = int(open_[np.argmax(var[:k][open_])])
        i = int(idx[j])
        point, normal = xr[i].copy(), nr[i] / float(np.linalg.norm(nr[i]))
        sigma = float(np.sqrt(var[j]))
        return TouchCandidate(
            rank=0,
            point_m=point,
            normal=normal,
            approach=-normal,
            start_m=point + cfg.standoff_m * normal,
            sigma_m=sigma,
            sigma_prior_m=sigma,
            score=sigma**2,
        )
    return None
