"""Greedy acceptance of mirror planes: each plane tested with the copies of those kept.

The detector of :mod:`.symmetry` scores every candidate plane with the posterior of the real
evidence alone and accepts all that pass at once. On 15 touches of thin members that model
is a poor judge of the second and third plane: their mirror images land on untouched members
where its σ is too small (true planes refused: a sign's two true planes behind a false
fallback plane) or too large (nothing said). Once one plane is kept, its copies fill in the
other half of the object, and the next plane's images are judged against that fuller model.

:func:`greedy_planes` (``GPISConfig.symmetry_acceptance = "greedy"``) keeps the first plane
the at-once detector accepts (its best-scoring one, or its fallback plane), then repeatedly
refits with the copies of the kept planes (:func:`~.build.mirrored_posterior`), re-scores
every candidate normal (offset searched again) and keeps the best-scoring one that passes
:func:`~.symmetry.plane_accepted` and is orthogonal to the kept ones, until none passes or
``symmetry_max_planes`` are kept. Each kept plane beyond the first costs one mirrored fit and
one scoring pass (docs/benchmarks-shape.md, session 11).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from heftkit.shape._config import GPISConfig
from heftkit.shape._model.build import mirrored_posterior, scored_candidates
from heftkit.shape._model.symmetry import (
    MAX_NORMAL_COS,
    MirrorPlane,
    orthogonalised,
    plane_accepted,
)

__all__ = ["greedy_planes"]


def greedy_planes(
    first: MirrorPlane,
    contacts: NDArray[np.float64],
    nrm: NDArray[np.float64],
    free: NDArray[np.float64],
    cloud: NDArray[np.float64],
    cfg: GPISConfig,
) -> list[MirrorPlane]:
    """The planes kept by greedy acceptance, starting from ``first``.

    Parameters
    ----------
    first : MirrorPlane
        The first kept plane (the at-once detector's best), input frame.
    contacts, nrm : ndarray, shape (m, 3)
        Real contacts (input frame, m) and outward unit normals.
    free, cloud : ndarray, shape (k, 3) and (p, 3)
        Free points (those placed on free segments included) and cloud points, m.
    cfg : GPISConfig
        Settings scaled to the object's extent; the ``symmetry_*`` tests.

    Returns
    -------
    list of MirrorPlane
        1 to ``cfg.symmetry_max_planes`` planes, in the order kept, orthogonalised, input
        frame.
    """
    kept = [first]
    while len(kept) < cfg.symmetry_max_planes:
        _, _, post = mirrored_posterior(contacts, nrm, free, cloud, kept, cfg)
        center = post.domain.center
        fresh = [
            p.shifted(-center)
            for p in scored_candidates(post, contacts, nrm)
            # a normal within ~6° of a kept one is that plane again (MAX_NORMAL_COS)
            if all(abs(float(p.normal @ q.normal)) < MAX_NORMAL_COS for q in kept)
            and plane_accepted(p, cfg)
        ]  # input frame
        if not fresh:
            break
        kept.append(min(fresh, key=lambda p: p.score))
    return orthogonalised(kept)
