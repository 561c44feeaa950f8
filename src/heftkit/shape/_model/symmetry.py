"""Mirror symmetry of a touched object, detected from its touches (issue 13 §1).

Furniture-like objects are mostly mirror-symmetric, and a few touches of one side say much
about the other. A candidate plane ``u·x = d`` is **accepted** when the mirror images of the
contacts -- each contact x ↦ x − 2(u·x − d)u with its normal reflected, and its two normal
points x ± εn -- are predicted well by the GP fitted to the real evidence alone (contacts,
normals and free space): with μ, σ² the posterior there (the model's σ², not the evidence-
scaled one, which is larger and let false planes through on the dev set) and ν the row's
noise, the standardised residuals
``z = (y − μ) / √(σ² + ν)`` must have a small mean of ``min(z², c²)`` and few ``|z| > c``.
Mirror images that land in free space, inside the solid, or off the touched faces, fail;
images in unobserved places have large σ and neither help nor hurt a plane.

The score alone is permissive on sparse touches: images in untouched places have large σ and
dilute it, so a chair's front-back and top-bottom planes passed at 30 touches. A plane must
also be **supported** (``GPISConfig.symmetry_max_contradicted``): count the contacts whose
image the model contradicts (a row with |z| > c) and those whose image another touch
*confirms* (:func:`confirmed_images`: a touch near the image, on its tangent plane, facing
the same way); a plane with at least ``symmetry_min_contradicted`` contradicted images and
more than r × (confirmed + 1) of them is refused. Unsupported planes are those whose images
land where the touches say otherwise and never where a touch saw the same face.

On 15 touches of thin members the true plane often fails these tests by a little (its
images land on untouched members, where the model's σ is too small) while still scoring
best of the candidates. When **no** candidate passes, the best-scoring one is accepted if its
score is at most ``GPISConfig.symmetry_fallback_score`` (6 by default; 0 turns the fallback
off) and at most ``symmetry_fallback_max_outliers`` (half) of its images are contradicted:
most furniture has a mirror plane (docs/benchmarks-shape.md, session 8).

Candidate normals u are the eigenvectors of ``Σ n nᵀ`` over the contact normals (the
object's principal face directions, e.g. the three axes of a box-like piece of furniture);
the offset d is searched on a grid about the middle of the contacts' extent along u. An
accepted set of (mutually orthogonal) planes generates 2^k copies of every contact and every
free point; the GPIS is then fitted to all of them.

:func:`choose_planes` accepts every passing candidate at once (``GPISConfig.
symmetry_acceptance="at_once"``); by default the GPIS keeps only its first plane and tests
the others again with that plane's copies in the model, one at a time
(:mod:`.symmetry_greedy`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from heftkit.shape._config import GPISConfig
from heftkit.shape._model.domain import evenly_spaced

__all__ = [
    "MAX_NORMAL_COS",
    "MirrorPlane",
    "candidate_planes",
    "choose_planes",
    "detect_planes",
    "mirror_copies",
    "orthogonalised",
    "plane_accepted",
    "reflect_points",
    "reflect_vectors",
    "support_counts",
]

#: (μ, σ²) of the GP at points (q, 3), one frame with the contacts.
Predictor = Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]]


@dataclass(frozen=True)
class MirrorPlane:
    """The plane ``normal · x = offset_m`` (a frame's coordinates)."""

    normal: NDArray[np.float64]
    """Unit normal u (3,)."""
    offset_m: float
    """Offset d, m."""
    score: float
    """Mean of ``min(z², c²)`` over the mirrored contact rows (lower is better)."""
    outlier_fraction: float
    """Share of mirrored rows with ``|z| > c``."""
    confirmed: int = 0
    """Contacts whose mirror image another touch confirms (:func:`support_counts`)."""
    contradicted: int = 0
    """Contacts whose mirror image has a row with ``|z| > c``."""

    def shifted(self, delta: NDArray[np.float64]) -> MirrorPlane:
        """The same plane in a frame whose origin sits at ``delta`` (3,) of this one."""
        return replace(self, offset_m=self.offset_m - float(self.normal @ delta))


def reflect_points(x: NDArray[np.float64], plane: MirrorPlane) -> NDArray[np.float64]:
    """Mirror images (k, 3) of points x (k, 3), m."""
    u = plane.normal
    out: NDArray[np.float64] = x - 2.0 * ((x @ u) - plane.offset_m)[:, None] * u
    return out


def reflect_vectors(v: NDArray[np.float64], plane: MirrorPlane) -> NDArray[np.float64]:
    """Mirror images (k, 3) of direction vectors v (k, 3)."""
    u = plane.normal
    out: NDArray[np.float64] = v - 2.0 * (v @ u)[:, None] * u
    return out


def mirror_copies(
    points: NDArray[np.float64], planes: list[MirrorPlane], normals: NDArray[np.float64] | None
) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """All 2^k mirror copies of ``points`` (m, 3) (and their ``normals``), originals first.

    Returns (2^k m, 3) points and normals; copy j of point i is row ``j m + i``.
    """
    pts, nrm = [points], None if normals is None else [normals]
    for plane in planes:
        pts = pts + [reflect_points(p, plane) for p in pts]
        if nrm is not None:
            nrm = nrm + [reflect_vectors(v, plane) for v in nrm]
    return np.vstack(pts), (None if nrm is None else np.vstack(nrm))


def _candidate_normals(
    contacts: NDArray[np.float64], normals: NDArray[np.float64], with_extent: bool
) -> NDArray[np.float64]:
    """Candidate plane normals (k, 3) as rows: the eigenvectors of Σ n nᵀ, strongest first,
    and with ``with_extent`` the eigenvectors of the contacts' covariance that differ from
    all of those (|cos| < :data:`_SAME_NORMAL_COS`)."""
    _, vecs = np.linalg.eigh(normals.T @ normals)
    out = [v for v in vecs[:, ::-1].T]
    if with_extent and contacts.shape[0] > 1:
        _, ext = np.linalg.eigh(np.cov(contacts.T))
        for v in ext[:, ::-1].T:
            if all(abs(float(v @ u)) < _SAME_NORMAL_COS for u in out[:3]):
                out.append(v)
    return np.ascontiguousarray(np.array(out))


def _mirror_rows(
    x: NDArray[np.float64], n: NDArray[np.float64], u: NDArray[np.float64], d: float, eps: float
) -> NDArray[np.float64]:
    """Mirror images of the contacts and of their points x ± εn, (3m, 3)."""
    xr, nr = _reflect(x, n, u, d)
    return np.vstack([xr, xr + eps * nr, xr - eps * nr])


def _reflect(
    x: NDArray[np.float64], n: NDArray[np.float64], u: NDArray[np.float64], d: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Mirror images (m, 3) of points x and of their normals n in the plane u·x = d."""
    xr = x - 2.0 * ((x @ u) - d)[:, None] * u
    nr = n - 2.0 * (n @ u)[:, None] * u
    return xr, nr


def confirmed_images(
    x: NDArray[np.float64],
    n: NDArray[np.float64],
    u: NDArray[np.float64],
    d: float,
    eps: float,
    radius_m: float,
) -> NDArray[np.bool_]:
    """Which contacts' mirror images another touch confirms, (m,).

    The image x' of contact i (normal n') is confirmed by contact j ≠ i when it lies within
    ``radius_m`` of x_j, within ``eps`` of x_j's tangent plane, and n' is within
    :data:`_CONFIRM_COS` of n_j: touch j saw the same face where the plane says i's mirror
    image is. Contacts within 2ε of the plane (their image is almost themselves) are never
    confirmed.
    """
    h = x @ u - d
    xr, nr = _reflect(x, n, u, d)
    gap = xr[:, None, :] - x[None, :, :]  # (m, m, 3): image i - contact j
    near = np.einsum("ijk,ijk->ij", gap, gap) < radius_m**2
    on_face = np.abs(np.einsum("ijk,jk->ij", gap, n)) < eps
    same_way = nr @ n.T > _CONFIRM_COS
    ok = near & on_face & same_way
    np.fill_diagonal(ok, False)
    out: NDArray[np.bool_] = np.any(ok, axis=1) & (np.abs(h) >= 2.0 * eps)
    return out


def support_counts(
    x: NDArray[np.float64],
    n: NDArray[np.float64],
    plane: MirrorPlane,
    z2: NDArray[np.float64],
    cfg: GPISConfig,
) -> tuple[int, int]:
    """(confirmed, contradicted) contacts of a plane: images another touch confirms
    (:func:`confirmed_images`) and images with a row whose capped z² reaches c² (``z2``:
    (3m,) rows as :func:`_mirror_rows` orders them)."""
    eps = cfg.epsilon_m
    conf = confirmed_images(
        x, n, plane.normal, plane.offset_m, eps, cfg.symmetry_confirm_radius * eps
    )
    m = x.shape[0]
    contra = np.max(z2.reshape(3, m), axis=0) >= cfg.symmetry_z_cap**2
    return int(np.sum(conf)), int(np.sum(contra))


def plane_accepted(plane: MirrorPlane, cfg: GPISConfig) -> bool:
    """Whether a scored candidate plane passes the score, outlier and support tests."""
    supported = (
        cfg.symmetry_max_contradicted <= 0.0
        or plane.contradicted < cfg.symmetry_min_contradicted
        or plane.contradicted <= cfg.symmetry_max_contradicted * (plane.confirmed + 1)
    )
    return (
        plane.score <= cfg.symmetry_max_score
        and plane.outlier_fraction <= cfg.symmetry_max_outliers
        and supported
    )


def candidate_planes(
    contacts: NDArray[np.float64],
    normals: NDArray[np.float64],
    predict: Predictor,
    in_domain: Callable[[NDArray[np.float64]], NDArray[np.bool_]],
    cfg: GPISConfig,
) -> list[MirrorPlane]:
    """Every candidate plane, scored and counted, accepted or not (:func:`plane_accepted`).

    One plane per candidate normal (:func:`_candidate_normals`), in that order, at its best
    offset and (with ``cfg.symmetry_refine_deg``) refined; arguments as :func:`detect_planes`.
    A next-touch rule reads the undecided ones from here (:mod:`heftkit.shape._touch_mirror`).

    Returns
    -------
    list of MirrorPlane
        One per candidate normal, with its score, outlier fraction and support counts; not
        orthogonalised.
    """
    all_contacts, all_normals = contacts, normals  # the candidate normals use every contact
    scored = evenly_spaced(contacts.shape[0], cfg.symmetry_score_max_contacts)
    contacts, normals = contacts[scored], normals[scored]
    m = contacts.shape[0]
    eps = cfg.epsilon_m
    y = np.concatenate([np.zeros(m), np.full(m, eps), np.full(m, -eps)])
    nu = np.concatenate([np.full(m, cfg.noise_contact), np.full(2 * m, cfg.noise_normal)])
    cap2 = cfg.symmetry_z_cap**2
    steps = np.linspace(-1.0, 1.0, 2 * cfg.symmetry_offset_steps + 1)

    def best_plane(u: NDArray[np.float64]) -> MirrorPlane:
        """The best offset for normal u, by the score over the offset grid."""
        t = contacts @ u
        mid, half = 0.5 * (t.max() + t.min()), 0.5 * (t.max() - t.min())
        offsets = mid + cfg.symmetry_offset_range * half * steps
        rows = np.vstack([_mirror_rows(contacts, normals, u, float(d), eps) for d in offsets])
        ok = in_domain(rows)
        flat = np.full(rows.shape[0], cap2)  # a mirror image outside the domain counts as wrong
        if np.any(ok):
            mu, var = predict(rows[ok])
            yy, vv = np.tile(y, offsets.size)[ok], np.tile(nu, offsets.size)[ok]
            flat[ok] = np.minimum((yy - mu) ** 2 / (np.maximum(var, 0.0) + vv), cap2)
        z2 = flat.reshape(offsets.size, 3 * m)
        scores = z2.mean(axis=1)
        # The score is flat in d where few mirrored rows constrain it: take the middle of the
        # offsets whose score is within symmetry_offset_tolerance of the best.
        near = np.flatnonzero(scores <= scores.min() * (1.0 + cfg.symmetry_offset_tolerance))
        best = int(near[near.size // 2])
        plane = MirrorPlane(
            normal=u.copy(),
            offset_m=float(offsets[best]),
            score=float(scores[best]),
            outlier_fraction=float(np.mean(z2[best] >= cap2)),
        )
        conf, contra = support_counts(contacts, normals, plane, z2[best], cfg)
        return replace(plane, confirmed=conf, contradicted=contra)

    out: list[MirrorPlane] = []
    extent = cfg.symmetry_candidates == "normals+extent"
    for u in _candidate_normals(all_contacts, all_normals, extent):
        plane = best_plane(u)
        if cfg.symmetry_refine_deg > 0.0 and plane.score <= 2.0 * cfg.symmetry_max_score:
            plane = _refine(plane, best_plane, np.deg2rad(cfg.symmetry_refine_deg))
        out.append(plane)
    return out


def detect_planes(
    contacts: NDArray[np.float64],
    normals: NDArray[np.float64],
    predict: Predictor,
    in_domain: Callable[[NDArray[np.float64]], NDArray[np.bool_]],
    cfg: GPISConfig,
) -> list[MirrorPlane]:
    """The mirror planes the evidence supports, best first (at most ``cfg.symmetry_max_planes``).

    Parameters
    ----------
    contacts, normals : ndarray, shape (m, 3)
        Contacts (m) and outward unit normals, in the predictor's frame.
    predict : callable
        ``Q (q, 3) -> (μ (q,), σ² (q,))`` of the GP fitted to the real evidence.
    in_domain : callable
        ``Q (q, 3) -> mask (q,)``: where ``predict`` may be called.
    cfg : GPISConfig
        ε, the noise variances and the ``symmetry_*`` settings.

    Returns
    -------
    list of MirrorPlane
        Accepted planes; mutually orthogonal (they are eigenvectors of one matrix). When
        none passes :func:`plane_accepted`, the best-scoring candidate alone if its score is
        at most ``cfg.symmetry_fallback_score`` (> 0) and its outlier fraction at most
        ``cfg.symmetry_fallback_max_outliers``.
    """
    return choose_planes(candidate_planes(contacts, normals, predict, in_domain, cfg), cfg)


def choose_planes(candidates: list[MirrorPlane], cfg: GPISConfig) -> list[MirrorPlane]:
    """The planes :func:`detect_planes` accepts of already scored candidates.

    Parameters
    ----------
    candidates : list of MirrorPlane
        Scored and counted candidates, one per candidate normal (:func:`candidate_planes`),
        all in one frame.
    cfg : GPISConfig
        The ``symmetry_*`` settings (tests, fallback, most planes).

    Returns
    -------
    list of MirrorPlane
        Those passing :func:`plane_accepted` (or the fallback plane alone when none does),
        best score first, at most ``cfg.symmetry_max_planes``, orthogonalised; in the
        candidates' frame.
    """
    accepted = [p for p in candidates if plane_accepted(p, cfg)]
    if not accepted and candidates and cfg.symmetry_fallback_score > 0.0:
        best = min(candidates, key=lambda p: p.score)
        if (
            best.score <= cfg.symmetry_fallback_score
            and best.outlier_fraction <= cfg.symmetry_fallback_max_outliers
        ):
            accepted = [best]
    accepted.sort(key=lambda p: p.score)
    return orthogonalised(accepted[: cfg.symmetry_max_planes])


#: Halvings of the refinement step (e.g. 8°, 4°, 2°).
_REFINE_LEVELS = 3


def _refine(
    plane: MirrorPlane, best_plane: Callable[[NDArray[np.float64]], MirrorPlane], step: float
) -> MirrorPlane:
    """Tilt the plane's normal by ±step about two axes across it while the score falls,
    halving the step :data:`_REFINE_LEVELS` times (a coordinate descent on the sphere)."""
    for _ in range(_REFINE_LEVELS):
        improved = True
        while improved:
            improved = False
            u = plane.normal
            a = np.linalg.svd(u[None, :])[2][1:]  # two unit axes across u
            for axis in a:
                for sign in (1.0, -1.0):
                    v = np.cos(step) * u + sign * np.sin(step) * axis
                    trial = best_plane(v / np.linalg.norm(v))
                    if trial.score < plane.score:
                        plane, improved = trial, True
        step *= 0.5
    return plane


def orthogonalised(planes: list[MirrorPlane]) -> list[MirrorPlane]:
    """The planes in order, each kept only if its normal is within a few degrees of
    orthogonal to the kept ones (|cos| < :data:`MAX_NORMAL_COS`), then made exactly
    orthogonal (Gram-Schmidt), so that their reflections commute and generate 2^k copies."""
    out: list[MirrorPlane] = []
    for p in planes:
        u = p.normal.copy()
        if any(abs(float(u @ q.normal)) >= MAX_NORMAL_COS for q in out):
            continue
        for q in out:
            u -= (u @ q.normal) * q.normal
        u /= float(np.linalg.norm(u))
        # keep the plane through the same point of the original plane nearest the origin
        point = p.offset_m * p.normal
        out.append(replace(p, normal=u, offset_m=float(u @ point)))
    return out


#: Planes whose normals have |cos| at or above this (more than ~6° off orthogonal) do not
#: both generate copies: the worse-scoring one is dropped.
MAX_NORMAL_COS = 0.1
#: A mirror image confirms a touch only if their normals are within 30°.
_CONFIRM_COS = float(np.cos(np.deg2rad(30.0)))
#: An extent eigenvector within ~10° of a normal-tensor eigenvector is the same candidate.
_SAME_NORMAL_COS = 0.985
