"""Support planning against an exhaustive oracle on the true surface, and its speed (issue 4, §4).

Usage::

    python benchmarks/bench_planning.py [--seeds 3] [--out docs/benchmarks-planning.md]
    python benchmarks/bench_planning.py --speed-only

Quality. Every bulky catalogue object is held by EE1 at its suggested grasp: EE1's origin at
the grasp point, its z axis along the inward grasp normal, turned by a random angle about
that axis; the object itself tilted by up to 15° about a random horizontal axis. It is probed
(noise-free ray-casting probe, EE1 frame) with 30 and again with 10 contacts, plus free-space
rays. The estimate is the true mass and COM **perturbed by one draw** from a small realistic
posterior (COM σ = 5 mm per axis, mass σ = 0.1 kg), reporting that posterior. A GPIS is fit
to the contacts, normals and free points and the planner runs with its defaults (10 000
particle budget, cross-entropy refinement, minimax force, unscented propagation), the probed
contacts joining the particle set as seeds.

* **oracle**: over 20 000 samples of the TRUE surface (true normals, true mass and COM), the
  smallest larger wrench norm ``max(‖w_r¹‖, ‖f₂‖)`` with the best frictionless force per point.
* **plan**: EE2 approaches the chosen point along its planned push direction, starting 5 cm
  outside, and touches the TRUE surface where that line first meets it (no hit within 5 cm
  beyond the point: the plan fails and EE1 keeps the whole load). A frictionless contact
  transmits only the part of the planned push along the TRUE normal there; the TRUE statics
  give both hands' norms. The reported distance is from the chosen point to the nearest
  TRUE surface point.
* **best contact**: the baseline — the already-probed contact with the smallest predicted
  larger norm, evaluated the same way.
* **touch ceiling** (gap to the oracle): the best any choice among the probed contacts could
  do, with the TRUE mass/COM and the best force; **≤ 1 cm / ≤ 2 cm**: the best TRUE surface
  point within that distance of a touch (the most a local search around the touches could
  gain, if it knew the surface there exactly).

All norms are divided by the true initial EE1 norm ``‖m g‖ + ‖c × m g‖``. Targets: plan minus
oracle ≤ 0.07 in every 30-contact case (0.10 with 10, where a probe decision with a next
probe is also a fair answer) and ≤ 0.03 on average; EE1 reduced by ≥ 30 %; the point within
2 cm of the true surface. The fixed particle set (no refinement) runs beside the dynamic one
at the same budget of surface evaluations.

Speed. One planning step on a fixed set of 10 000 particles with a GPIS of ≈500 training
rows: the watched-set mean and variance (cached ``L⁻¹K``), statics with the minimax force,
the three heuristics and the low-variance resampling. The gradient (normals) at the fixed
particles is either cached with the watched set or recomputed each step; both are timed.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import trimesh
from rich.console import Console
from rich.table import Table
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from heftkit.behaviour import plan_with_confirmation
from heftkit.estimation import PayloadEstimate
from heftkit.io._atomic import atomic_write_json, atomic_write_text
from heftkit.io._contacts import ContactSet, write_contacts
from heftkit.planning import (
    ForceConfig,
    PlannerConfig,
    SupportPlanner,
    UncertaintyConfig,
    Workspace,
)
from heftkit.planning._config import WRENCH_NORMS, RefinementMode
from heftkit.planning._particles import sample_particles
from heftkit.planning._statics import gravity_wrench, remainder_wrench_ee1, support_wrench
from heftkit.planning._statics import wrench_norms as norms6
from heftkit.planning._support import best_probed_contact, choose_support_forces
from heftkit.planning._uncertainty import PayloadHypotheses, payload_hypotheses
from heftkit.shape import GPIS, GPISConfig
from heftkit.sim.objects import SimObject, get_object
from heftkit.sim.probe import ProbeConfig, probe_object
from heftkit.sim.touch import MeshToucher
from heftkit.spatial import Transform
from heftkit.surface import check_prediction

OBJECTS = ("box", "chair", "pallet", "hand_truck", "stanchion", "truss", "stool", "l_bracket")
CONTACT_COUNTS = (30, 10)
GRAVITY_WORLD = np.array([0.0, 0.0, -9.80665])
COM_STD_M = 0.005
MASS_STD_KG = 0.1
MAX_TILT_DEG = 15.0
ORACLE_SAMPLES = 20_000
WORKSPACE_MARGIN_M = 0.25
TARGET_GAP = {30: 0.07, 10: 0.10}
TARGET_MEAN_GAP = 0.03
TARGET_REDUCTION = 0.30
TARGET_DISTANCE_M = 0.02
#: EE2 starts its approach this far outside the planned point and searches as far beyond, m.
APPROACH_M = 0.05
#: Radii (m) of the "best TRUE surface point this near a touch" ceilings in the tables.
NEAR_TOUCH_M = (0.01, 0.02)
#: Random extra touches given to the "best contact" baseline (the confirming loop's budget).
EXTRA_TOUCHES = 3
#: Training rows of the GPIS in the speed test (the issue's n = 500).
SPEED_TRAIN_ROWS = 500


def ee1_pose(obj: SimObject, rng: np.random.Generator) -> tuple[Transform, np.ndarray]:
    """``T_ee1_object`` (EE1 at the grasp, z inward, random roll) and gravity in EE1 (tilted)."""
    roll = Rotation.from_rotvec([0.0, 0.0, rng.uniform(0, 2 * np.pi)])
    align = Rotation.align_vectors([-obj.grasp_normal], [[0.0, 0.0, 1.0]])[0]
    T_object_ee1 = Transform(align * roll, obj.grasp_point_m)
    axis = np.r_[rng.normal(size=2), 0.0]
    angle = np.deg2rad(rng.uniform(0, MAX_TILT_DEG))
    T_world_object = Transform(Rotation.from_rotvec(axis / np.linalg.norm(axis) * angle))
    T_world_ee1 = T_world_object @ T_object_ee1
    g_ee1 = np.asarray(T_world_ee1.rotation.inv().apply(GRAVITY_WORLD), dtype=float)
    return T_object_ee1.inverse(), g_ee1


def true_statics(
    mass: float, com: np.ndarray, g: np.ndarray, x: np.ndarray, f: np.ndarray, length_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """True EE1 and EE2 norms (p,) for forces f (p, 3) at points x (p, 3), norm length L."""
    w1 = remainder_wrench_ee1(gravity_wrench(mass, com, g), support_wrench(x, f))
    return norms6(w1, length_m), np.linalg.norm(f, axis=1)


def run_case(
    name: str,
    n_contacts: int,
    seed: int,
    refinement: RefinementMode,
    base: PlannerConfig | None = None,
    seeded: bool = True,
    confirm: bool = False,
) -> dict[str, Any]:
    obj = get_object(name)
    rng = np.random.default_rng([seed, n_contacts, OBJECTS.index(name)])
    T_ee1_obj, g = ee1_pose(obj, rng)
    com_true = T_ee1_obj.apply(obj.com_m)
    probe_seed = int(rng.integers(1 << 30))
    probe = probe_object(
        obj, ProbeConfig(n_contacts=n_contacts), seed=probe_seed, T_frame_object=T_ee1_obj
    )
    cov = np.eye(3) * COM_STD_M**2
    est = PayloadEstimate(
        mass_kg=obj.mass_kg + rng.normal(0, MASS_STD_KG),
        mass_std_kg=MASS_STD_KG,
        com_m=com_true + rng.normal(0, COM_STD_M, 3),
        com_cov_m2=cov,
    )
    t0 = time.perf_counter()
    gp = GPIS(GPISConfig()).fit(probe.contacts_m, probe.normals, free_m=probe.free_m)
    ws = Workspace.around(probe.contacts_m, WORKSPACE_MARGIN_M)
    base = base or PlannerConfig()
    cfg = replace(base, refinement=replace(base.refinement, mode=refinement))
    mesh = obj.mesh.copy()
    mesh.apply_transform(T_ee1_obj.as_matrix())
    touches = confirmed = 0
    contacts = probe.contacts_m
    if confirm:
        loop = plan_with_confirmation(
            SupportPlanner(cfg), est, gp, g, ws, probe.contacts_m, probe.normals, MeshToucher(mesh)
        )
        plan, touches, confirmed = loop.plan, len(loop.touches), loop.n_confirmed
        contacts = loop.contacts_m
    else:
        seeds = (probe.contacts_m, probe.normals) if seeded else (None, None)
        plan = SupportPlanner(cfg).plan(est, gp, g, ws, seeds_m=seeds[0], seed_normals=seeds[1])
    elapsed = time.perf_counter() - t0

    pts, faces = trimesh.sample.sample_surface(mesh, ORACLE_SAMPLES, seed=seed)
    n_in = -mesh.face_normals[faces]
    exact = PayloadHypotheses(np.array([obj.mass_kg]), com_true[None], np.ones(1))
    length = cfg.force.norm_length_m
    oracle = choose_support_forces(pts, n_in, exact, g, cfg.force)
    initial = float(norms6(gravity_wrench(obj.mass_kg, com_true, g), length))
    oracle_larger = np.maximum(oracle.norm_ee1, oracle.norm_ee2) / initial
    oracle_best = float(np.min(oracle_larger))
    # Ceilings of choices tied to the touches (TRUE statics): the best probed contact with
    # the true COM/mass, and the best TRUE surface point within 1 or 2 cm of a touch.
    exact_touch = choose_support_forces(probe.contacts_m, -probe.normals, exact, g, cfg.force)
    touch_ceiling = float(np.min(np.maximum(exact_touch.norm_ee1, exact_touch.norm_ee2))) / initial
    near_touch, _ = cKDTree(probe.contacts_m).query(pts)
    within = {r: float(np.min(oracle_larger[near_touch <= r], initial=1.0)) for r in NEAR_TOUCH_M}

    def evaluate(point: np.ndarray, force: np.ndarray) -> tuple[float, float, float]:
        """EE2 approaches ``point`` along its push direction and meets the TRUE surface."""
        magnitude = float(np.linalg.norm(force))
        _, dist, _ = trimesh.proximity.closest_point(mesh, point[None])  # type: ignore[no-untyped-call]
        if magnitude == 0.0:
            return 1.0, 1.0, float(dist[0])
        u = force / magnitude
        hits, _, tri = mesh.ray.intersects_location(
            [point - APPROACH_M * u], [u], multiple_hits=False
        )
        if len(hits) == 0 or np.linalg.norm(hits[0] - point) > APPROACH_M:
            return 1.0, 1.0, float(dist[0])  # EE2 finds nothing to push on: EE1 holds alone
        n_true = -mesh.face_normals[tri[0]]
        f = magnitude * max(float(u @ n_true), 0.0) * n_true  # the frictionless part
        n1, n2 = true_statics(obj.mass_kg, com_true, g, hits[:1], f[None], length)
        return float(max(n1[0], n2[0])) / initial, float(n1[0]) / initial, float(dist[0])

    # The plan's candidate (its support when grasping; what it would push on otherwise).
    larger, ee1, dist = evaluate(plan.candidate_point_m, plan.candidate_force_n)
    contact_dist = float(np.min(np.linalg.norm(contacts - plan.candidate_point_m, axis=1)))
    hyp = payload_hypotheses(est)
    idx, baseline = best_probed_contact(probe.contacts_m, probe.normals, hyp, g, cfg.force)
    b_larger, _, _ = evaluate(probe.contacts_m[idx], baseline.forces_n[idx])
    # The same baseline given as many extra touches as the confirming loop may spend, at
    # random (the same probe seed: the first contacts are the ones above).
    more = probe_object(
        obj,
        ProbeConfig(n_contacts=n_contacts + EXTRA_TOUCHES),
        seed=probe_seed,
        T_frame_object=T_ee1_obj,
    )
    idx_more, base_more = best_probed_contact(more.contacts_m, more.normals, hyp, g, cfg.force)
    m_larger, _, _ = evaluate(more.contacts_m[idx_more], base_more.forces_n[idx_more])
    return {
        "object": name,
        "contacts": n_contacts,
        "seed": seed,
        "refinement": refinement,
        "oracle": oracle_best,
        "plan": larger,
        "gap": larger - oracle_best,
        "ee1": ee1,
        "reduction": 1.0 - ee1,
        "dist_m": dist,
        "contact_dist_m": contact_dist,
        "baseline": b_larger,
        "baseline_gap": b_larger - oracle_best,
        "baseline_more_gap": m_larger - oracle_best,
        "touch_gap": touch_ceiling - oracle_best,
        "near_gaps": {r: v - oracle_best for r, v in within.items()},
        "confidence": plan.confidence,
        "decision": plan.decision,
        "has_probe": plan.next_probe is not None,
        "seconds": elapsed,
        "touches": touches,
        "confirmed": confirmed,
    }


def speed(repeats: int = 30) -> dict[str, float]:
    """Median and best per-step times (ms) of one planning step on 10 000 fixed particles."""
    obj = get_object("box")

    def fit(n_contacts: int) -> GPIS:
        probe = probe_object(obj, ProbeConfig(n_contacts=n_contacts, n_free_rays=0), seed=3)
        return GPIS(GPISConfig()).fit(probe.contacts_m, probe.normals)

    # Choose the number of contacts that gives ≈ SPEED_TRAIN_ROWS training rows.
    trial = fit(40)
    per_contact = (trial.n_train_ - trial.config.n_boundary) / 40
    gp = fit(round((SPEED_TRAIN_ROWS - trial.config.n_boundary) / per_contact))
    est = PayloadEstimate(
        mass_kg=obj.mass_kg, mass_std_kg=0.1, com_m=obj.com_m, com_cov_m2=np.eye(3) * 2.5e-5
    )
    ws = Workspace.from_bounds(np.r_[gp.bounds_m_[0], gp.bounds_m_[1]])
    rng = np.random.default_rng(0)
    pts, _ = sample_particles(ws, 10_000, rng, gp)
    gp.watch(pts)
    grad = gp.predict(pts, return_var=False, return_grad=True).grad
    out: dict[str, float] = {"n_train": float(gp.n_train_)}
    for mode, refine in (("none", 8), ("unscented", 8), ("unscented-mean-force", 0)):
        unc = UncertaintyConfig(mode="none" if mode == "none" else "unscented")
        planner = SupportPlanner(
            PlannerConfig(uncertainty=unc, force=ForceConfig(refine_iterations=refine))
        )
        hyp = payload_hypotheses(est, planner.config.uncertainty)
        for recompute in (False, True):
            times = []
            for _ in range(repeats):
                t = time.perf_counter()
                pred = gp.watched_prediction()
                gr = gp.predict(pts, return_var=False, return_grad=True).grad if recompute else grad
                sample = check_prediction(pred.mean, pred.var, gr, len(pts))
                planner.step(pts, sample, hyp, est, GRAVITY_WORLD, rng)
                times.append(time.perf_counter() - t)
            key = f"{mode}{'+grad' if recompute else ''}"
            out[f"{key} median"] = 1e3 * float(np.median(times))
            out[f"{key} best"] = 1e3 * float(np.min(times))
    return out


def cli_time(repeats: int = 3) -> float:
    """Best wall time (s) of the whole ``heftkit plan`` command on a 30-contact chair."""
    obj = get_object("chair")
    probe = probe_object(obj, ProbeConfig(n_contacts=30), seed=5)
    T = Transform(Rotation.identity(), -obj.grasp_point_m)
    with tempfile.TemporaryDirectory() as tmp:
        est = PayloadEstimate(
            mass_kg=obj.mass_kg,
            mass_std_kg=0.1,
            com_m=T.apply(obj.com_m),
            com_cov_m2=np.eye(3) * COM_STD_M**2,
        )
        atomic_write_json(Path(tmp) / "est.json", est.to_json_dict())
        write_contacts(
            Path(tmp) / "contacts.csv",
            ContactSet(T.apply(probe.contacts_m), probe.normals, T.apply(probe.free_m)),
        )
        exe = str(Path(sys.executable).with_name("heftkit"))
        cmd = [
            exe,
            "plan",
            f"{tmp}/est.json",
            f"{tmp}/contacts.csv",
            "--gravity=0,0,-9.80665",
            "--out",
            f"{tmp}/plan.json",
        ]
        best = np.inf
        for _ in range(repeats):
            t = time.perf_counter()
            subprocess.run(cmd, check=True, env={**os.environ, "OMP_NUM_THREADS": "2"})
            best = min(best, time.perf_counter() - t)
    return float(best)


def summarise(rows: list[dict[str, Any]]) -> tuple[str, list[str]]:
    lines = [
        "| object | contacts | seed | oracle | plan | gap | best contact | gap | +3 random: gap "
        "| touch ceiling "
        "| ≤ 1 cm | ≤ 2 cm | EE1 reduced | dist (mm) | to contact (mm) | confidence | decision "
        "| touches (met) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['object']} | {r['contacts']} | {r['seed']} | {r['oracle']:.3f} | {r['plan']:.3f} "
            f"| {r['gap']:+.3f} | {r['baseline']:.3f} | {r['baseline_gap']:+.3f} "
            f"| {r['baseline_more_gap']:+.3f} "
            f"| {r['touch_gap']:+.3f} | {r['near_gaps'][0.01]:+.3f} | {r['near_gaps'][0.02]:+.3f} "
            f"| {100 * r['reduction']:.0f} % | {1e3 * r['dist_m']:.1f} "
            f"| {1e3 * r['contact_dist_m']:.1f} | {r['confidence']:.2f} "
            f"| {r['decision']} | {r['touches']} ({r['confirmed']}) |"
        )
    verdicts = []
    for n in CONTACT_COUNTS:
        sub = [r for r in rows if r["contacts"] == n]
        if not sub:
            continue
        gaps = np.array([r["gap"] for r in sub])
        fair = [
            r["gap"] <= TARGET_GAP[n] or (n == 10 and r["decision"] != "grasp" and r["has_probe"])
            for r in sub
        ]
        verdicts.append(
            f"{n} contacts: mean gap {gaps.mean():+.3f} (baseline "
            f"{np.mean([r['baseline_gap'] for r in sub]):+.3f}, with {EXTRA_TOUCHES} random "
            f"extra touches {np.mean([r['baseline_more_gap'] for r in sub]):+.3f}; touch ceiling "
            f"{np.mean([r['touch_gap'] for r in sub]):+.3f}, ≤ 1 cm "
            f"{np.mean([r['near_gaps'][0.01] for r in sub]):+.3f}, ≤ 2 cm "
            f"{np.mean([r['near_gaps'][0.02] for r in sub]):+.3f}), worst {gaps.max():+.3f}, "
            f"cases within {TARGET_GAP[n]}: {sum(g <= TARGET_GAP[n] for g in gaps)}/{len(sub)}"
            + (f" (or a probe decision: {sum(fair)}/{len(sub)})" if n == 10 else "")
            + f"; EE1 reduced ≥ 30 %: {sum(r['reduction'] >= TARGET_REDUCTION for r in sub)}/"
            f"{len(sub)}; within 2 cm: {sum(r['dist_m'] <= TARGET_DISTANCE_M for r in sub)}/"
            f"{len(sub)}; decisions grasp/probe: {sum(r['decision'] == 'grasp' for r in sub)}/"
            f"{sum(r['decision'] != 'grasp' for r in sub)}; grasp supports on a contact (≤ 3 mm): "
            f"{sum(r['contact_dist_m'] <= 0.003 for r in sub if r['decision'] == 'grasp')}/"
            f"{sum(r['decision'] == 'grasp' for r in sub)}, farthest "
            f"{1e3 * max([r['contact_dist_m'] for r in sub] or [0.0]):.0f} mm; mean plan time "
            f"{np.mean([r['seconds'] for r in sub]):.2f} s; confirming touches "
            f"{np.mean([r['touches'] for r in sub]):.2f} per case (max "
            f"{max(r['touches'] for r in sub)}), "
            f"{sum(r['confirmed'] for r in sub)}/{sum(r['touches'] for r in sub)} met the surface"
        )
    return "\n".join(lines), verdicts


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--objects", default=",".join(OBJECTS))
    parser.add_argument("--speed-only", action="store_true")
    parser.add_argument("--no-speed", action="store_true")
    parser.add_argument(
        "--quick", action="store_true", help="only the confirming loop and the single-shot plan"
    )
    parser.add_argument(
        "--wrench-norm",
        choices=WRENCH_NORMS,
        default=ForceConfig().wrench_norm,
        help="the planner's wrench norm (and the one the tables are measured in)",
    )
    parser.add_argument("--out", default=None, help="write the markdown results here")
    args = parser.parse_args()
    base = PlannerConfig(force=ForceConfig(wrench_norm=args.wrench_norm))
    console = Console()
    md: list[str] = [
        "## Support planning (issue 4)",
        "",
        "Generated by `benchmarks/bench_planning.py` (method in its docstring). Norms are "
        "divided by the true initial EE1 norm; *gap* = plan − oracle (exhaustive search over "
        "20 000 samples of the TRUE surface with TRUE mass/COM and the best frictionless force "
        "per point); *best contact* = the baseline of the already-probed contact with the "
        "smallest predicted larger norm. The estimate is the true mass/COM perturbed by one "
        "draw of a COM σ = 5 mm, mass σ = 0.1 kg posterior (reported as such). EE2 approaches "
        "the planned point along its push and meets the TRUE surface; only the TRUE normal's "
        "share of the push is transmitted (a miss leaves EE1 holding everything).",
        "",
        f"Command: `python benchmarks/bench_planning.py {' '.join(sys.argv[1:])}`",
        f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}, numpy {np.__version__} (shared with other jobs).",
        "",
    ]
    if not args.speed_only:
        variants: list[tuple[RefinementMode, bool, bool, str]] = [
            (
                "cross_entropy",
                True,
                True,
                "dynamic set, contacts as seeds, confirming touches (≤ 3) [default loop]",
            ),
            ("cross_entropy", True, False, "dynamic set (cross-entropy), contacts as seeds"),
            ("none", True, False, "fixed set, contacts as seeds"),
            ("cross_entropy", False, False, "dynamic set, particles only (no seeds)"),
            ("none", False, False, "fixed set, particles only (no seeds)"),
        ]
        if args.quick:
            variants = variants[:2]
        for refinement, seeded, confirm, title in variants:
            rows = [
                run_case(name, n, seed, refinement, base, seeded=seeded, confirm=confirm)
                for n in CONTACT_COUNTS
                for name in args.objects.split(",")
                for seed in range(args.seeds)
            ]
            table, verdicts = summarise(rows)
            md += [f"### Quality, {title}", "", table, ""] + [f"- {v}" for v in verdicts] + [""]
            rich_table = Table(title=title)
            for col in (
                "object",
                "n",
                "oracle",
                "plan",
                "gap",
                "base gap",
                "EE1 red.",
                "mm",
                "conf",
                "decision",
            ):
                rich_table.add_column(col)
            for r in rows:
                rich_table.add_row(
                    r["object"],
                    str(r["contacts"]),
                    f"{r['oracle']:.3f}",
                    f"{r['plan']:.3f}",
                    f"{r['gap']:+.3f}",
                    f"{r['baseline_gap']:+.3f}",
                    f"{100 * r['reduction']:.0f}%",
                    f"{1e3 * r['dist_m']:.1f}",
                    f"{r['confidence']:.2f}",
                    r["decision"],
                )
            console.print(rich_table)
            for v in verdicts:
                console.print(v)
    if not args.no_speed:
        sp = speed()
        cli = cli_time()
        md += ["### Speed", "", "| quantity | ms |", "|---|---|"]
        md += [f"| {k} | {v:.1f} |" for k, v in sp.items()]
        md += [
            f"| whole `heftkit plan` command (best of 3, incl. start-up) | {1e3 * cli:.0f} |",
            "",
        ]
        console.print(sp, f"cli {cli:.2f} s")
    if args.out:
        atomic_write_text(args.out, "\n".join(md) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
