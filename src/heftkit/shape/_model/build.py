"""The posterior of one set of evidence, and of that evidence with its mirror copies.

:func:`build_posterior` turns contacts, normals, free and cloud points into a fitted
:class:`~heftkit.shape._model.posterior.Posterior` (the training rows of paper Sec. IV: the
boundary sphere S, each contact's three rows, cloud points, free-space sites);
:func:`mirrored_posterior` does the same for the evidence and all its copies under a set of
accepted mirror planes (:mod:`.symmetry`), and :func:`scored_candidates` scores every
candidate plane with a posterior. :class:`~heftkit.shape.GPIS` fits through these, and so does
the greedy plane acceptance (:mod:`.symmetry_greedy`), which refits with the planes kept so
far before it tests the next.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from heftkit.shape._config import GPISConfig
from heftkit.shape._model.domain import make_domain, thin_contacts, voxel_subsample
from heftkit.shape._model.factor import check_capacity, max_rows
from heftkit.shape._model.kernel import kernel_for
from heftkit.shape._model.posterior import Contact, Posterior
from heftkit.shape._model.prior import PriorMean, fibonacci_sphere, fit_sphere
from heftkit.shape._model.symmetry import MirrorPlane, candidate_planes, mirror_copies
from heftkit.shape._model.training import RowBlock, RowKind, contact_rows, uniform_rows

__all__ = ["build_posterior", "mirrored_posterior", "scored_candidates"]


def build_posterior(
    contacts: NDArray[np.float64],
    nrm: NDArray[np.float64],
    free: NDArray[np.float64],
    cloud: NDArray[np.float64],
    cfg: GPISConfig,
    noise_scale: NDArray[np.float64] | None = None,
) -> Posterior:
    """The posterior of contacts (m, 3), unit normals (m, 3), free and cloud points (input
    frame, m) under ``cfg`` (already scaled to the object's extent); ``noise_scale`` (m,)
    multiplies the noise variances of each contact's rows (mirror copies)."""
    if cloud.shape[0]:
        cloud = voxel_subsample(cloud, cfg.cloud_voxel_m, cfg.cloud_max_points)
    domain = make_domain(np.vstack([contacts, cloud]), cfg)
    kernel = kernel_for(domain.R, cfg)
    contacts_c, cloud_c = contacts - domain.center, cloud - domain.center
    if cfg.prior_mean == "sphere":
        prior = PriorMean.sphere(*fit_sphere(contacts_c, nrm, domain.s_radius))
    else:
        prior = PriorMean.zero()

    S = fibonacci_sphere(cfg.n_boundary, domain.s_radius)
    if cfg.boundary_value is not None:
        y_s = np.full(len(S), float(cfg.boundary_value))
    elif cfg.prior_mean == "sphere":
        y_s = prior(S)  # S pins the far field without bending the surface
    else:
        y_s = np.full(len(S), domain.s_radius)
    touched = contact_rows(contacts_c, nrm, 0, cfg)
    if noise_scale is not None:
        per_contact = touched.n // contacts.shape[0]
        touched = replace(touched, noise=touched.noise * np.repeat(noise_scale, per_contact))
    blocks = [uniform_rows(S, y_s, cfg.noise_boundary, RowKind.BOUNDARY), touched]
    if cloud_c.shape[0]:
        blocks.append(uniform_rows(cloud_c, np.zeros(len(cloud_c)), cfg.noise_cloud, RowKind.CLOUD))
    seed = [Contact(p, n) for p, n in zip(contacts_c, nrm, strict=True)]
    rows = RowBlock.concat(blocks)
    check_capacity(rows.n + cfg.free_max_sites, max_rows(cfg.max_factor_bytes))
    post = Posterior(cfg, domain, kernel, prior, rows, seed)
    if free.shape[0]:
        post.add_free(free - domain.center)
    return post


def mirrored_posterior(
    contacts: NDArray[np.float64],
    nrm: NDArray[np.float64],
    free: NDArray[np.float64],
    cloud: NDArray[np.float64],
    planes: list[MirrorPlane],
    cfg: GPISConfig,
) -> tuple[NDArray[np.float64], NDArray[np.float64], Posterior]:
    """The posterior of contacts (m, 3), their normals and free points (k, 3) with all their
    2^k copies under ``planes`` (orthogonal, input frame), and of the cloud points.

    The contacts are first thinned to leave room for the copies (``cfg.max_contacts`` in
    all); a copy's rows have ``cfg.symmetry_noise_scale`` times the touch's noise variances.

    Returns
    -------
    contacts, normals : ndarray, shape (m', 3)
        The kept real contacts and their normals (the model's first m' contacts).
    Posterior
        Its contacts are the kept ones, then copy j of contact i at ``j m' + i``.
    """
    copies = 2 ** len(planes)
    keep = thin_contacts(contacts, max(cfg.min_contacts, cfg.max_contacts // copies))
    contacts, nrm = contacts[keep], nrm[keep]
    all_c, all_n = mirror_copies(contacts, planes, nrm)
    assert all_n is not None
    all_f = mirror_copies(free, planes, None)[0]
    scale = np.full(all_c.shape[0], cfg.symmetry_noise_scale)
    scale[: contacts.shape[0]] = 1.0
    return contacts, nrm, build_posterior(all_c, all_n, all_f, cloud, cfg, scale)


def scored_candidates(
    post: Posterior, contacts: NDArray[np.float64], nrm: NDArray[np.float64]
) -> list[MirrorPlane]:
    """Every candidate mirror plane of the contacts (m, 3) and normals (m, 3), input frame,
    scored by the posterior ``post`` (:func:`~heftkit.shape._model.symmetry.candidate_planes`),
    in ``post``'s centred frame (input frame minus ``post.domain.center``)."""

    def predict(q_c: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        at = post.at(np.ascontiguousarray(q_c), True, False)
        assert at.var is not None
        return at.mean, at.var

    center = post.domain.center
    return candidate_planes(contacts - center, nrm, predict, post.domain.contains, post.config)
