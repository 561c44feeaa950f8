"""Shape from touch on generated furniture-like objects the catalogue does not have (issue 13).

The objects come from :mod:`heftkit.sim.shapes` (legs, rails, slats, open frames, crates,
brackets, barrels, thin plates at 2-4 cm), split into a development set (the model was
chosen on it) and a held-out set (never tuned on). Each is probed from random directions
(``heftkit.sim.probe``, several seeds) and fitted with each model variant; the zero level set
is meshed and scored: symmetric Chamfer distance as a percentage of the true bounding-box
diagonal, and σ honesty -- the fraction of true-surface points x with |μ(x)| <= 2σ(x), i.e.
inside the 2σ band of the estimated zero level set.

Targets: mean Chamfer <= 3.0 % at 15 contacts and <= 2.0 % at 40, on both parts; σ coverage
>= 90 %.

Touches-to-3 % (``--touches``): starting from 5 random contacts, touches are added one at a
time by a rule -- ``random`` (the next *hit* of a random probe: its misses are free and
unseen), ``random_probes`` (random rays drawn the same way, a miss costs a touch and adds its
ray as free space), the paper's ``max_sigma`` vertex, :func:`next_touches` (its rule; ``path_mirror``: with
``mirror_every``, one in k touches at a candidate mirror plane's image of a contact) or the
truth-using oracles -- ``oracle`` (of the next ``--oracle-choices`` random hits, the one whose
refit has the smallest true Chamfer; misses free), ``oracle_probes`` (of as many random
probes, misses paid as touches, their rays free space) and ``oracle_path`` (the same over the
path rule's ``--oracle-choices`` best touches), and ``path_refit`` (no truth: of the path
rule's REFIT_CHOICES best touches, the one whose fantasised contact leaves the least mean σ
on the current surface after a full refit) and ``path_committee`` (no truth: of the path
rule's best, the one along which the mirrored model and the paper's disagree most about where
the surface is) -- until the mesh is within 3 %
Chamfer (capped at ``--max-touches``);
the JSON keeps each run's misses and its Chamfer trace. ``--part catalogue`` scores
heftkit's own objects instead of the generated ones. A chosen
touch is executed as a probe: a ray from the candidate's start point along its approach; if
it hits the true mesh, the hit and the true normal are the contact, and its free approach
path is free space; if it misses, the whole ray is free space.

``--seed-list 0,1,2`` picks the probe seeds (else ``range(--seeds)``), ``--contacts 15`` the
contact counts; every accuracy row's ``extras`` lists the fit's accepted mirror planes and
every scored candidate with its distance from a true plane (:class:`PlaneTruth`).

Run:  .venv/bin/python benchmarks/bench_shape_hard.py [--variants paper,default] [--seeds 3]
      [--n-objects 44] [--part dev|held|both] [--touches] [--json OUT.json]
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import trimesh
from rich.console import Console
from rich.table import Table
from scipy.spatial import cKDTree

from heftkit.errors import HeftkitError, PlausibilityError
from heftkit.shape import (
    GPIS,
    THIN_MEMBERS_R_FACTOR,
    GPISConfig,
    MeshConfig,
    NextTouchConfig,
    TouchCandidate,
    chamfer_distance,
    extract_mesh,
    next_touches,
)
from heftkit.sim.objects import SimObject, get_object, object_names
from heftkit.sim.probe import ProbeConfig, ProbeResult, probe_object
from heftkit.sim.shapes import DEFAULT_SEED, dev_and_held_out, generated_objects

CONTACT_COUNTS = (15, 40)
TARGET_PCT = {15: 3.0, 40: 2.0}
COVERAGE_TARGET = 0.90
TOUCH_TARGET_PCT = 3.0
N_FREE_RAYS = 10
FREE_POINTS_PER_RAY = 4
APPROACH_FREE_POINTS = 12
N_COVERAGE_POINTS = 1000
RAY_FREE_SPACING_M = 0.03
RANDOM_APPROACH_POINTS = 12
#: The truth-using touch rules (bench-only upper bounds on selection).
ORACLE_RULES = ("oracle", "oracle_probes", "oracle_path")
ORACLE_CHOICES = 8
ORACLE_RESOLUTION = 32
ORACLE_CHAMFER_SAMPLES = 1000
PLANE_TRUTH_SAMPLES = 20000
PLANE_TRUTH_STRIDE = 10
#: Kernel range of the recommended opt-in model (``symmetry+looq+rays``): on the whole dev
#: part, probe seeds 0-2, 1.7 gave 2.96 % at 15 contacts against 3.01 at the default 1.4
#: (session 11b); GPISConfig's default stays 1.4.
RECOMMENDED_R_FACTOR = THIN_MEMBERS_R_FACTOR  # session 11b; the preset holds it


@dataclass(frozen=True)
class Variant:
    """A model choice: its GPIS settings and which free space it is given."""

    config: GPISConfig
    free: str = "none"  # "none" | "missed" (missed probes) | "all" (+ approach paths)
    note: str = ""
    rays: bool = False  # also every probe's free segment (GPIS.fit's free_rays_m)


VARIANTS: dict[str, Variant] = {
    "paper": Variant(GPISConfig(), "none", "thin-plate only, touches only (main before #13)"),
    "paper+free": Variant(GPISConfig(), "all", "thin-plate, free space of misses and approaches"),
    "evidence+free": Variant(
        GPISConfig(variance_scale="evidence"), "all", "as paper+free, σ² × the evidence scale"
    ),
    "symmetry+free": Variant(
        GPISConfig(symmetry="detect"),
        "all",
        "mirror planes detected from the touches (issue 13 round 3), free space",
    ),
    "symmetry+evidence+free": Variant(
        GPISConfig(symmetry="detect", variance_scale="evidence"),
        "all",
        "as symmetry+free, σ² × the evidence scale",
    ),
    "symmetry+loo+free": Variant(
        GPISConfig(symmetry="detect", variance_scale="loo"),
        "all",
        "as symmetry+free, σ² × the leave-one-out cross-validation scale",
    ),
    "symmetry+looq+free": Variant(
        GPISConfig(symmetry="detect", variance_scale="loo", variance_quantile=0.95),
        "all",
        "as symmetry+loo+free, σ² scaled to the 95 % quantile of the left-out touch rows",
    ),
    # The recommended model (docs/benchmarks-shape.md, session 11b): GPISConfig's
    # "thin_members" preset (kernel range 1.7, not the paper's 1.4), with the probes' rays.
    "symmetry+looq+rays": Variant(
        GPISConfig.preset("thin_members"),
        "all",
        "GPISConfig.preset('thin_members'): as symmetry+looq+free, free points on every "
        "probe's free segment, R_factor 1.7",
        rays=True,
    ),
    "thin_members+free": Variant(
        GPISConfig.preset("thin_members"),
        "all",
        "GPISConfig.preset('thin_members') with free points but no free segments: what "
        "CONTACTS.csv carries, so what heftkit shape fits by default",
    ),
    "paper+rays": Variant(
        GPISConfig(),
        "all",
        "the paper's model with the same evidence as symmetry+looq+rays (free segments)",
        rays=True,
    ),
    **{
        f"symmetry+looq+rays+R{factor:g}": Variant(
            GPISConfig(
                symmetry="detect", variance_scale="loo", variance_quantile=0.95, R_factor=factor
            ),
            "all",
            f"as symmetry+looq+rays with R_factor {factor:g} (the default 1.4: session 11)",
            rays=True,
        )
        for factor in (GPISConfig().R_factor, 2.0)
    },
    "symmetry+looq+rays+at_once": Variant(
        GPISConfig(
            symmetry="detect",
            variance_scale="loo",
            variance_quantile=0.95,
            symmetry_acceptance="at_once",
        ),
        "all",
        "as symmetry+looq+rays+R1.4, planes accepted at once on the real evidence (sessions 3-9)",
        rays=True,
    ),
    "symmetry+looq+rays+nofallback": Variant(
        GPISConfig(
            symmetry="detect",
            variance_scale="loo",
            variance_quantile=0.95,
            symmetry_fallback_score=0.0,
            symmetry_acceptance="at_once",
        ),
        "all",
        "as symmetry+looq+rays+R1.4 without the best-plane fallback (session 7's detector)",
        rays=True,
    ),
    "symmetry+loo+rays": Variant(
        GPISConfig(symmetry="detect", variance_scale="loo"),
        "all",
        "as symmetry+loo+free, and free points placed on every probe's free segment",
        rays=True,
    ),
    "local+evidence+free": Variant(
        GPISConfig(
            kernel="thin_plate_local",
            local_sigma_m=0.01,
            local_length_m=0.05,
            variance_scale="evidence",
        ),
        "all",
        "thin-plate + Wendland term (σ 1 cm, ℓ 5 cm), evidence σ², free space",
    ),
}


@dataclass
class Row:
    variant: str
    shape: str
    part: str
    seed: int
    n_contacts: int
    chamfer_pct: float
    coverage: float
    extras: dict[str, Any] = field(default_factory=dict)


def probe(obj: SimObject, n: int, seed: int) -> ProbeResult:
    return probe_object(
        obj,
        ProbeConfig(
            n_contacts=n,
            n_free_rays=N_FREE_RAYS,
            free_points_per_ray=FREE_POINTS_PER_RAY,
            approach_free_points=APPROACH_FREE_POINTS,
        ),
        seed=seed,
    )


def _free_of(p: ProbeResult, mode: str) -> np.ndarray | None:
    if mode == "none":
        return None
    if mode == "missed":
        return p.free_m[: N_FREE_RAYS * FREE_POINTS_PER_RAY]
    return p.free_m


def fit(
    variant: Variant,
    contacts: np.ndarray,
    normals: np.ndarray,
    free: Any,
    rays: np.ndarray | None = None,
) -> GPIS:
    try:
        return GPIS(variant.config).fit(contacts, normals, free_m=free, free_rays_m=rays)
    except PlausibilityError:
        # A few touches of an open tub's or crate's inner walls face the contacts' centroid
        # (their outward normals do): the input check is for flipped signs, not for these.
        cfg = replace(variant.config, max_inward_fraction=1.0)
        return GPIS(cfg).fit(contacts, normals, free_m=free, free_rays_m=rays)


def _chamfer_pct(obj: SimObject, mesh: trimesh.Trimesh, n: int, seed: int) -> float:
    cd = chamfer_distance(obj.mesh, mesh, n_samples=n, seed=seed)
    return 100.0 * cd / obj.bbox_diagonal_m


def score(gp: GPIS, obj: SimObject, resolution: int, seed: int) -> tuple[float, float]:
    """Chamfer % of the bbox diagonal and 2σ coverage of true-surface points."""
    mesh = extract_mesh(gp, None, MeshConfig(resolution=resolution, with_sigma=False))
    cd = _chamfer_pct(obj, mesh, 3000, seed)
    pts = trimesh.sample.sample_surface(obj.mesh, N_COVERAGE_POINTS, seed=seed)[0]
    inside = gp.in_domain(pts)
    pred = gp.predict(pts[inside], return_var=True)
    sig = np.sqrt(np.maximum(np.asarray(pred.var), 0.0))
    covered = np.abs(np.asarray(pred.mean)) <= 2.0 * sig
    return cd, float(np.sum(covered)) / len(pts)


class PlaneTruth:
    """How far a plane is from a true mirror plane of an object: the mean distance of the
    reflected true surface from the true surface, % of the bounding-box diagonal (< 1 % is
    a true plane, docs/benchmarks-shape.md session 8). Uses the truth: diagnostics only."""

    def __init__(self, obj: SimObject) -> None:
        pts = trimesh.sample.sample_surface(obj.mesh, PLANE_TRUTH_SAMPLES, seed=0)[0]
        self._tree = cKDTree(pts)
        self._pts = pts[::PLANE_TRUTH_STRIDE]
        self._diag = obj.bbox_diagonal_m

    def error_pct(self, normal: np.ndarray, offset_m: float) -> float:
        u = np.asarray(normal, dtype=float)
        x = self._pts
        xr = x - 2.0 * ((x @ u) - offset_m)[:, None] * u
        return float(100.0 * np.mean(self._tree.query(xr)[0]) / self._diag)


def plane_extras(gp: GPIS, truth: PlaneTruth) -> dict[str, Any]:
    """The fit's accepted planes and every scored candidate, each with its truth error."""
    acc = [
        {"u": [round(float(c), 4) for c in r[:3]], "err": round(truth.error_pct(r[:3], r[3]), 2)}
        for r in np.asarray(gp.symmetry_planes_)
    ]
    cands = [
        {
            "u": [round(float(c), 4) for c in p.normal],
            "d": round(p.offset_m, 5),
            "score": round(p.score, 3),
            "out": round(p.outlier_fraction, 3),
            "conf": p.confirmed,
            "contra": p.contradicted,
            "err": round(truth.error_pct(p.normal, p.offset_m), 2),
        }
        for p in gp.symmetry_candidates_
    ]
    return {"planes": acc, "candidates": cands}


def accuracy(
    names: list[str],
    objs: dict[str, list[SimObject]],
    seeds: list[int],
    resolution: int,
    counts: tuple[int, ...] = CONTACT_COUNTS,
) -> list[Row]:
    rows = []
    for part, group in objs.items():
        for obj in group:
            truth = PlaneTruth(obj)
            for n in counts:
                for seed in seeds:
                    p = probe(obj, n, seed)
                    for name in names:
                        v = VARIANTS[name]
                        rays = p.free_segments_m if v.rays else None
                        gp = fit(v, p.contacts_m, p.normals, _free_of(p, v.free), rays)
                        cd, cov = score(gp, obj, resolution, seed)
                        extras = plane_extras(gp, truth) if v.config.symmetry == "detect" else {}
                        rows.append(Row(name, obj.name, part, seed, n, cd, cov, extras))
    return rows


# -- touches until 3 % -----------------------------------------------------------------------
#: ``path_mirror``: every k-th touch aims at a candidate mirror plane's image of a contact
#: (``NextTouchConfig.mirror_every``; ``--touch-config`` may set another k).
DEFAULT_MIRROR_EVERY = 2
Rule = Callable[[GPIS, trimesh.Trimesh, np.random.Generator], tuple[np.ndarray, np.ndarray]]


def _execute(
    obj: SimObject, start: np.ndarray, direction: np.ndarray
) -> tuple[np.ndarray | None, np.ndarray | None, np.ndarray]:
    """Cast one probe; return (contact, normal, free points) — contact None on a miss."""
    direction = direction / np.linalg.norm(direction)
    loc, _, tri = obj.mesh.ray.intersects_location([start], [direction], multiple_hits=False)
    lo, hi = obj.mesh.bounds
    reach = 2.0 * float(np.linalg.norm(hi - lo))
    if len(loc):
        hit = np.asarray(loc[0], dtype=float)
        t_end = float(np.linalg.norm(hit - start)) - 0.02
        t = np.arange(0.0, max(t_end, 0.0), RAY_FREE_SPACING_M)
        normal = np.asarray(obj.mesh.face_normals[tri[0]], dtype=float)
        return hit, normal, start + t[:, None] * direction
    t = np.arange(0.0, reach, RAY_FREE_SPACING_M)
    return None, None, start + t[:, None] * direction


def touches_to_target(
    obj: SimObject,
    rule: str,
    seed: int,
    resolution: int,
    max_touches: int,
    variant: Variant,
    standoff_m: float = 0.05,
    touch_config: dict[str, Any] | None = None,
    trace: list[tuple[float, bool]] | None = None,
    oracle_choices: int = ORACLE_CHOICES,
    picks: list[dict[str, Any]] | None = None,
) -> int:
    """Touches (random start included) until the mesh is within TOUCH_TARGET_PCT Chamfer.

    ``trace``, when given, receives (Chamfer %, whether the touch before it hit) per fit."""
    rng = np.random.default_rng(seed + 1000)
    pool = max_touches * (oracle_choices if rule == "oracle" else 1)
    judge = TrueChamfer(obj, seed) if rule in ORACLE_RULES else None
    p = probe_object(
        obj,
        ProbeConfig(n_contacts=pool, n_free_rays=0, approach_free_points=RANDOM_APPROACH_POINTS),
        seed=seed,
    )
    n0 = 5
    contacts = list(p.contacts_m[:n0])
    normals = list(p.normals[:n0])
    # Every rule gets the free approach paths of its touches (the 5 random ones included).
    free: list[np.ndarray] = [
        p.free_m[i * RANDOM_APPROACH_POINTS : (i + 1) * RANDOM_APPROACH_POINTS] for i in range(n0)
    ]
    random_next = n0
    order = list(range(len(p.contacts_m)))  # pool order; the oracle swaps its pick forward
    n_touch = n0
    last_hit = True
    while True:
        fr = np.concatenate(free) if (free and variant.free != "none") else None
        gp = fit(variant, np.array(contacts), np.array(normals), fr)
        mesh = extract_mesh(gp, None, MeshConfig(resolution=resolution, with_sigma=False))
        cd = _chamfer_pct(obj, mesh, 2000, seed)
        if trace is not None:
            trace.append((round(cd, 3), last_hit))
        if cd <= TOUCH_TARGET_PCT or n_touch >= max_touches:
            return n_touch
        if rule == "oracle":
            unused = order[random_next:][:oracle_choices]
            cands = [(p.contacts_m[k], p.normals[k], _approach_free(p, k)) for k in unused]
            j = _oracle_pick(judge, variant, contacts, normals, free, cands, gp, picks)
            order[random_next], order[random_next + j] = order[random_next + j], order[random_next]
        if rule in ("random", "oracle"):
            k = order[random_next]
            contacts.append(p.contacts_m[k])
            normals.append(p.normals[k])
            free.append(_approach_free(p, k))
            random_next += 1
            n_touch += 1
            continue
        if rule in ("oracle_probes", "oracle_path"):
            # best of oracle_choices probes by the true Chamfer of the refit; a miss costs a
            # touch and adds its ray as free space, like random_probes. oracle_probes draws
            # them at random; oracle_path takes the path rule's oracle_choices best touches
            # (next_touches(count=...), each ranked after fantasising the ones before)
            if rule == "oracle_probes":
                rays = [_random_ray(obj, rng) for _ in range(oracle_choices)]
            else:
                rays = [
                    (_probe_start(c), c.approach)
                    for c in _path_candidates(gp, mesh, rng, standoff_m, oracle_choices)
                ]
            shots = [_execute(obj, a, d) for a, d in rays]
            j = _oracle_pick(judge, variant, contacts, normals, free, shots, gp, picks)
            hit, normal, fpts = shots[j]
            n_touch += 1
            last_hit = hit is not None
            free.append(fpts)
            if hit is not None and normal is not None:
                contacts.append(hit)
                normals.append(normal)
            continue
        if rule == "random_probes":
            start, approach = _random_ray(obj, rng)
            cand = _Cand(start, approach)
        elif rule == "path_committee":
            cand = _committee_pick(variant, contacts, normals, free, gp, mesh, rng, standoff_m)
            start = cand.start_m
        elif rule == "path_refit":
            cand = _refit_pick(variant, contacts, normals, free, gp, mesh, rng, standoff_m)
            start = cand.start_m
        elif rule == "max_sigma":
            cand = _max_sigma(gp, mesh, standoff_m)
            start = cand.start_m
        else:
            opts = dict(touch_config or {})
            if rule == "path_mirror":
                # the path rule with one in k touches at a candidate plane's mirror image
                opts.setdefault("mirror_every", DEFAULT_MIRROR_EVERY)
            cfg = NextTouchConfig(
                count=1,
                seed=int(rng.integers(1 << 30)),
                standoff_m=standoff_m,
                rule="path_information" if rule == "path_mirror" else rule,
                **opts,
            )
            best = next_touches(gp, mesh, cfg)[0]
            start = _probe_start(best)
            cand = _Cand(start, best.approach)
        hit, normal, fpts = _execute(obj, start, cand.approach)
        n_touch += 1
        last_hit = hit is not None
        free.append(fpts)
        if hit is not None:
            contacts.append(hit)
            normals.append(normal)


def _probe_start(c: TouchCandidate) -> np.ndarray:
    """Where a probe of candidate ``c`` starts: the far start of its scored ray when the rule
    gives one (the whole path is evidence), else its standoff start."""
    return c.start_m if c.path_start_m is None else c.path_start_m


def _path_candidates(
    gp: GPIS, mesh: trimesh.Trimesh, rng: np.random.Generator, standoff_m: float, count: int
) -> list[TouchCandidate]:
    """The path rule's ``count`` best touches (each ranked after fantasising the ones
    before), seeded from ``rng``."""
    cfg = NextTouchConfig(count=count, seed=int(rng.integers(1 << 30)), standoff_m=standoff_m)
    return next_touches(gp, mesh, cfg)


#: ``path_refit``: candidates (the path rule's best touches) refitted per step, and the
#: surface points their refit's σ is averaged over.
REFIT_CHOICES = 12
REFIT_EVAL_POINTS = 800


def _refit_pick(
    variant: Variant,
    contacts: list[np.ndarray],
    normals: list[np.ndarray],
    free: list[np.ndarray],
    gp: GPIS,
    mesh: trimesh.Trimesh,
    rng: np.random.Generator,
    standoff_m: float,
) -> _Cand:
    """Of the path rule's REFIT_CHOICES best touches, the one whose fantasised contact (its
    predicted point and normal, its free path) leaves the smallest mean σ over the current
    surface after a full refit -- mirror planes included, which a rank-one fantasy misses."""
    cands = _path_candidates(gp, mesh, rng, standoff_m, REFIT_CHOICES)
    verts = np.asarray(mesh.vertices, dtype=float)
    ev = verts[rng.choice(len(verts), size=min(REFIT_EVAL_POINTS, len(verts)), replace=False)]
    best, best_val = cands[0], np.inf
    for c in cands:
        start = _probe_start(c)
        t_end = float(np.linalg.norm(c.point_m - start)) - 0.02
        t = np.arange(0.0, max(t_end, 0.0), RAY_FREE_SPACING_M)
        fpts = start + t[:, None] * c.approach
        try:
            g = fit(
                variant,
                np.array([*contacts, c.point_m]),
                np.array([*normals, c.normal]),
                np.concatenate([*free, fpts]),
            )
            inside = g.in_domain(ev)
            val = float(np.mean(np.sqrt(np.maximum(g.predict(ev[inside], return_var=True).var, 0))))
        except HeftkitError:
            continue
        if val < best_val:
            best, best_val = c, val
    return _Cand(_probe_start(best), best.approach)


#: ``path_committee``: the path rule's best touches the committee rule chooses from, and the
#: spacing of the samples along each, m.
COMMITTEE_CHOICES = 32
COMMITTEE_STEP_M = 0.01


def _first_crossing(g: GPIS, start: np.ndarray, u: np.ndarray, length: float) -> float:
    """Distance along the ray to the model's first μ <= 0 sample (``length`` if none)."""
    t = np.arange(0.0, length, COMMITTEE_STEP_M)
    pts = start + t[:, None] * u
    inside = g.in_domain(pts)
    mu = np.full(len(t), np.inf)
    if inside.any():
        mu[inside] = np.asarray(g.predict(pts[inside], return_var=False).mean, dtype=float)
    below = np.flatnonzero(mu <= 0.0)
    return float(t[below[0]]) if len(below) else length


def _committee_pick(
    variant: Variant,
    contacts: list[np.ndarray],
    normals: list[np.ndarray],
    free: list[np.ndarray],
    gp: GPIS,
    mesh: trimesh.Trimesh,
    rng: np.random.Generator,
    standoff_m: float,
) -> _Cand:
    """Of the path rule's COMMITTEE_CHOICES best touches, the one along which the mirrored
    model and the paper's model (no planes) disagree most about where the surface is: the
    touch that tests the mirror planes hardest (query by committee); the path rule's first
    on a tie."""
    cands = _path_candidates(gp, mesh, rng, standoff_m, COMMITTEE_CHOICES)
    plain = fit(
        Variant(replace(variant.config, symmetry="none"), variant.free),
        np.array(contacts),
        np.array(normals),
        np.concatenate(free),
    )
    best, best_gap = cands[0], 0.0
    for c in cands:
        start = _probe_start(c)
        length = float(np.linalg.norm(c.point_m - start)) + 0.5 * float(
            np.linalg.norm(mesh.extents)
        )
        gap = abs(
            _first_crossing(gp, start, c.approach, length)
            - _first_crossing(plain, start, c.approach, length)
        )
        if gap > best_gap:
            best, best_gap = c, gap
    return _Cand(_probe_start(best), best.approach)


def _random_ray(obj: SimObject, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """One random probe as ``heftkit.sim.probe`` draws them (start on a sphere round the true
    bounding box grown by the probe's aim margin, aimed at a uniform point of that box);
    unlike the "random" rule it may miss, and a miss costs a touch."""
    cfg = ProbeConfig()
    lo, hi = (np.asarray(b, dtype=float) for b in obj.mesh.bounds)
    margin = cfg.aim_margin * float(np.linalg.norm(hi - lo))
    lo, hi = lo - margin, hi + margin
    radius = cfg.origin_radius_factor * 0.5 * float(np.linalg.norm(hi - lo))
    out = rng.normal(size=3)
    start = 0.5 * (lo + hi) + radius * out / np.linalg.norm(out)
    direction = rng.uniform(lo, hi) - start
    return start, direction / np.linalg.norm(direction)


def _approach_free(p: ProbeResult, k: int) -> np.ndarray:
    return p.free_m[k * RANDOM_APPROACH_POINTS : (k + 1) * RANDOM_APPROACH_POINTS]


class TrueChamfer:
    """The bench's Chamfer % against one object's true mesh, with the truth's samples and
    nearest-point index built once (the oracles score hundreds of refits per object)."""

    def __init__(self, obj: SimObject, seed: int, n: int = ORACLE_CHAMFER_SAMPLES) -> None:
        self._pa = trimesh.sample.sample_surface(obj.mesh, n, seed=seed)[0]
        self._qa = cKDTree(trimesh.sample.sample_surface(obj.mesh, 4 * n, seed=seed + 2)[0])
        self._n, self._seed, self._diag = n, seed, obj.bbox_diagonal_m

    def __call__(self, mesh: trimesh.Trimesh) -> float:
        pb = trimesh.sample.sample_surface(mesh, self._n, seed=self._seed + 1)[0]
        qb = cKDTree(trimesh.sample.sample_surface(mesh, 4 * self._n, seed=self._seed + 3)[0])
        cd = 0.5 * float(np.mean(qb.query(self._pa)[0]) + np.mean(self._qa.query(pb)[0]))
        return 100.0 * cd / self._diag


Shot = tuple[np.ndarray | None, np.ndarray | None, np.ndarray]


def _oracle_pick(
    judge: TrueChamfer | None,
    variant: Variant,
    contacts: list[np.ndarray],
    normals: list[np.ndarray],
    free: list[np.ndarray],
    shots: list[Shot],
    gp: GPIS,
    picks: list[dict[str, Any]] | None = None,
) -> int:
    """Upper bound on selection (uses the truth): of the candidate ``shots`` (contact or
    None for a miss, its normal, its free points), the index of the one whose refit has
    the smallest true Chamfer. ``picks`` receives what the pick and the pool looked like
    under the current model ``gp`` (hit, |μ|/σ and σ at the contact, distance to the
    nearest touch, Chamfer after)."""
    assert judge is not None
    cds = []
    for hit, normal, fpts in shots:
        c = contacts if hit is None else [*contacts, hit]
        n = normals if normal is None else [*normals, normal]
        g = fit(variant, np.array(c), np.array(n), np.concatenate([*free, fpts]))
        mesh = extract_mesh(g, None, MeshConfig(resolution=ORACLE_RESOLUTION, with_sigma=False))
        cds.append(judge(mesh))
    best = int(np.argmin(cds))
    if picks is not None:
        picks.append(_pick_stats(gp, contacts, shots, cds, best))
    return best


def _pick_stats(
    gp: GPIS, contacts: list[np.ndarray], shots: list[Shot], cds: list[float], best: int
) -> dict[str, Any]:
    """The oracle's pick beside its candidate pool, under the model before the touch."""
    hits = [i for i, s in enumerate(shots) if s[0] is not None]
    x = np.array([shots[i][0] for i in hits]).reshape(-1, 3)
    stats: dict[str, Any] = {"best": best, "hit": shots[best][0] is not None}
    stats["cd_best"] = round(cds[best], 3)
    stats["cd_median"] = round(float(np.median(cds)), 3)
    stats["hit_share"] = round(len(hits) / len(shots), 3)
    if hits:
        inside = gp.in_domain(x)
        pred = gp.predict(np.where(inside[:, None], x, gp.center_m_), return_var=True)
        sig = np.sqrt(np.maximum(np.asarray(pred.var), 1e-30))
        z = np.abs(np.asarray(pred.mean)) / sig
        dist = np.min(np.linalg.norm(x[:, None, :] - np.array(contacts)[None], axis=2), axis=1)
        rank = {i: r for r, i in enumerate(hits)}
        stats["pool"] = {
            "z": [round(float(v), 2) for v in z],
            "sigma_m": [round(float(v), 4) for v in sig],
            "dist_m": [round(float(v), 3) for v in dist],
            "cd": [round(cds[i], 3) for i in hits],
        }
        stats["pick_index_in_hits"] = rank.get(best)
    return stats


@dataclass(frozen=True)
class _Cand:
    start_m: np.ndarray
    approach: np.ndarray


def _max_sigma(gp: GPIS, mesh: trimesh.Trimesh, standoff_m: float = 0.05) -> _Cand:
    """The paper's rule: the mesh vertex of largest σ, approached along −∇μ."""
    verts = np.asarray(mesh.vertices)
    pred = gp.predict(verts, return_var=True, return_grad=True)
    i = int(np.argmax(np.asarray(pred.var)))
    g = np.asarray(pred.grad)[i]
    n = g / max(float(np.linalg.norm(g)), 1e-12)
    return _Cand(verts[i] + standoff_m * n, -n)


def _mean(rows: list[Row], name: str, part: str, n: int, seed: int | None, attr: str) -> float:
    """Mean of ``attr`` over the rows of one variant, part and contact count (and seed)."""
    vals = [
        getattr(r, attr)
        for r in rows
        if r.variant == name
        and r.part == part
        and r.n_contacts == n
        and (seed is None or r.seed == seed)
    ]
    return float(np.mean(vals)) if vals else float("nan")


def summary_table(
    rows: list[Row],
    names: list[str],
    objs: dict[str, list[SimObject]],
    seeds: list[int],
    counts: tuple[int, ...],
    resolution: int,
) -> Table:
    """Mean Chamfer % and 2σ coverage per variant and part, over all seeds and per seed."""
    table = Table(title=f"generated set, probe seeds {seeds}, {resolution}³ mesh")
    for col in ("variant", "part", "seed", "objects"):
        table.add_column(col, justify="right")
    for n in counts:
        table.add_column(f"CD% {n}", justify="right")
    for n in counts:
        table.add_column(f"2σ cover {n}", justify="right")
    for name in names:
        for part in objs:
            for seed in [None, *seeds] if len(seeds) > 1 else [None]:
                cd = [_mean(rows, name, part, n, seed, "chamfer_pct") for n in counts]
                cov = [_mean(rows, name, part, n, seed, "coverage") for n in counts]
                table.add_row(
                    name,
                    part,
                    "all" if seed is None else str(seed),
                    str(len(objs[part])),
                    *[f"{c:.2f}" for c in cd],
                    *[f"{100 * c:.1f} %" for c in cov],
                )
    return table


def family_table(rows: list[Row], names: list[str], counts: tuple[int, ...]) -> Table:
    """Mean Chamfer % per object family (all parts and seeds)."""
    table = Table(title="per family, CD% " + " / ".join(str(n) for n in counts) + " (all parts)")
    table.add_column("family")
    for name in names:
        table.add_column(name, justify="right")
    for fam in sorted({r.shape.rsplit("-", 1)[0] for r in rows}):
        cells = []
        for name in names:
            vals = [
                np.mean(
                    [
                        r.chamfer_pct
                        for r in rows
                        if r.variant == name
                        and r.n_contacts == n
                        and r.shape.rsplit("-", 1)[0] == fam
                    ]
                )
                for n in counts
            ]
            cells.append(" / ".join(f"{v:.2f}" for v in vals))
        table.add_row(fam, *cells)
    return table


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--variants", default="paper,paper+free", help="comma list")
    parser.add_argument("--seeds", type=int, default=3, help="probe seeds per shape (3)")
    parser.add_argument(
        "--seed-list", default="", help="comma list of probe seeds (overrides --seeds)"
    )
    parser.add_argument("--contacts", default="15,40", help="comma list of contact counts (15,40)")
    parser.add_argument("--n-objects", type=int, default=44, help="generated objects (44)")
    parser.add_argument("--set-seed", type=int, default=DEFAULT_SEED)
    parser.add_argument(
        "--part", default="both", choices=("dev", "held", "both", "catalogue", "all")
    )
    parser.add_argument("--every", type=int, default=1, help="use every k-th object (1)")
    parser.add_argument("--resolution", type=int, default=48, help="mesh grid nodes (48)")
    parser.add_argument("--touches", action="store_true", help="run touches-to-3 %%")
    parser.add_argument("--touch-variant", default="paper+free")
    parser.add_argument("--touch-rules", default="random,max_sigma,path_information")
    parser.add_argument("--max-touches", type=int, default=60)
    parser.add_argument(
        "--oracle-choices",
        type=int,
        default=ORACLE_CHOICES,
        help=f"candidates per step of the oracles ({ORACLE_CHOICES})",
    )
    parser.add_argument(
        "--touch-config", default="{}", help="JSON of NextTouchConfig fields for the rules"
    )
    parser.add_argument(
        "--symmetry-config",
        default="{}",
        help="JSON of GPISConfig fields replaced in every symmetry='detect' variant",
    )
    parser.add_argument("--no-accuracy", action="store_true")
    parser.add_argument("--json", help="write every row and summary here")
    args = parser.parse_args()
    override = json.loads(args.symmetry_config)
    if override:
        for key, v in list(VARIANTS.items()):
            if v.config.symmetry == "detect":
                VARIANTS[key] = replace(v, config=replace(v.config, **override))
    console = Console(width=150)
    t0 = time.perf_counter()
    dev, held = dev_and_held_out(generated_objects(args.n_objects, args.set_seed))
    dev, held = dev[:: args.every], held[:: args.every]
    objs = {"dev": dev, "held": held}
    if args.part in ("catalogue", "all"):
        # heftkit's own objects (not generated, never tuned on here): a check that the model
        # choices made on the generated dev part do not hurt the catalogue
        objs["catalogue"] = [get_object(name) for name in object_names()][:: args.every]
    if args.part not in ("both", "all"):
        objs = {args.part: objs[args.part]}
    names = args.variants.split(",")
    out: dict[str, Any] = {"args": vars(args)}
    if not args.no_accuracy:
        seeds = (
            [int(x) for x in args.seed_list.split(",")]
            if args.seed_list
            else list(range(args.seeds))
        )
        counts = tuple(int(x) for x in args.contacts.split(","))
        rows = accuracy(names, objs, seeds, args.resolution, counts)
        console.print(summary_table(rows, names, objs, seeds, counts, args.resolution))
        console.print(family_table(rows, names, counts))
        summary = [
            {
                "variant": name,
                "part": part,
                "seed": seed,
                "chamfer_pct": {n: _mean(rows, name, part, n, seed, "chamfer_pct") for n in counts},
                "coverage": {n: _mean(rows, name, part, n, seed, "coverage") for n in counts},
            }
            for name in names
            for part in objs
            for seed in [None, *seeds]
        ]
        out["rows"] = [r.__dict__ for r in rows]
        out["summary"] = summary
    if args.touches:
        variant = VARIANTS[args.touch_variant]
        rules = args.touch_rules.split(",")
        touch_rows = []
        for part, group in objs.items():
            for obj in group:
                for seed in range(args.seeds):
                    for rule in rules:
                        trace: list[tuple[float, bool]] = []
                        picks: list[dict[str, Any]] = []
                        k = touches_to_target(
                            obj,
                            rule,
                            seed,
                            args.resolution,
                            args.max_touches,
                            variant,
                            touch_config=json.loads(args.touch_config),
                            trace=trace,
                            oracle_choices=args.oracle_choices,
                            picks=picks,
                        )
                        touch_rows.append(
                            {
                                "shape": obj.name,
                                "part": part,
                                "seed": seed,
                                "rule": rule,
                                "touches": k,
                                "misses": sum(not h for _, h in trace),
                                "trace": [c for c, _ in trace],
                                "picks": picks,
                            }
                        )
                        if args.json:  # so far, in case a long oracle run is stopped
                            _write_json(args.json, {**out, "touches": touch_rows})
        table = Table(
            title=f"touches until ≤ {TOUCH_TARGET_PCT} % Chamfer (cap {args.max_touches})"
        )
        table.add_column("part")
        for rule in rules:
            table.add_column(rule, justify="right")
        for part in objs:
            cells = [
                f"{np.mean([t['touches'] for t in touch_rows if t['rule'] == rule and t['part'] == part]):.1f}"
                for rule in rules
            ]
            table.add_row(part, *cells)
        console.print(table)
        out["touches"] = touch_rows
    console.print(f"total {time.perf_counter() - t0:.0f} s")
    if args.json:
        _write_json(args.json, out)


def _write_json(path: str, out: dict[str, Any]) -> None:
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(out, fh, indent=2)


if __name__ == "__main__":
    main()
