"""Shape-from-touch accuracy and meshing speed (issue 3 targets).

Accuracy: every catalogue object is probed from random directions (several seeds) with 15 and
40 contacts, each with and without free-space evidence (the same contacts; "free" adds the
points of missed probes). The GPIS zero level set is meshed and compared with the true mesh:
symmetric Chamfer distance as a percentage of the true bounding-box diagonal, volumetric IoU
(exact primitive membership for the truth, the GPIS sign for the estimate) and normal
consistency. Targets: mean Chamfer <= 2 % with 40 contacts, <= 3.5 % with 15, and free space
lowers both means.

Speed: a 64³ zero-level-set extraction (mean only) of a GPIS with n ≈ 500 training rows
(and, for scale, one fitted to 500 contacts), median of repeated runs, banded grid (the
default) and dense grid side by side. Target <= 150 ms at n = 500.

Run:  .venv/bin/python benchmarks/bench_shape_accuracy.py [--seeds 3] [--json OUT.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from rich.console import Console
from rich.table import Table

from heftkit.shape import GPIS, GPISConfig, MeshConfig, extract_mesh, implicit_inside, score_shape
from heftkit.sim.objects import SimObject, get_object, object_names
from heftkit.sim.probe import ProbeConfig, probe_object

CONTACT_COUNTS = (15, 40)
TARGET_PCT = {15: 3.5, 40: 2.0}
N_FREE_RAYS = 10
FREE_POINTS_PER_RAY = 4
SPEED_TARGET_MS = 150.0
SPEED_CONTACTS = 500
SPEED_ROWS = 500


@dataclass
class Row:
    shape: str
    seed: int
    n_contacts: int
    free: bool
    chamfer_pct: float
    iou: float
    normal_consistency: float
    n_train: int


def evaluate(obj: SimObject, n_contacts: int, seed: int, resolution: int) -> list[Row]:
    """Fit without and with free space on one probe set; score both meshes."""
    probe = probe_object(
        obj,
        ProbeConfig(
            n_contacts=n_contacts, n_free_rays=N_FREE_RAYS, free_points_per_ray=FREE_POINTS_PER_RAY
        ),
        seed=seed,
    )
    rows = []
    for free in (False, True):
        gp = GPIS(GPISConfig()).fit(
            probe.contacts_m, probe.normals, free_m=probe.free_m if free else None
        )
        mesh = extract_mesh(gp, None, MeshConfig(resolution=resolution, with_sigma=False))
        s = score_shape(
            obj.mesh,
            mesh,
            truth_inside=obj.contains,
            estimate_inside=implicit_inside(gp),
            n_samples=5000,
            n_volume_samples=40_000,
            seed=seed,
        )
        rows.append(
            Row(
                obj.name,
                seed,
                n_contacts,
                free,
                100 * s.chamfer_frac,
                s.iou,
                s.normal_consistency,
                int(gp.n_train_),
            )
        )
    return rows


def _time_mesh(gp: GPIS, step: int, repeats: int) -> tuple[list[float], Any]:
    cfg = MeshConfig(resolution=64, coarse_step=step, with_sigma=False, max_grow=0)
    mesh = extract_mesh(gp, gp.bounds_m_, cfg)  # warm-up (and the mesh to compare)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        extract_mesh(gp, gp.bounds_m_, cfg)
        times.append(time.perf_counter() - t0)
    return times, mesh


def _fit_with_rows(obj: SimObject, n_train: int) -> GPIS:
    """Fit to the fewest probe contacts whose training set has at least ``n_train`` rows."""
    probe = probe_object(obj, ProbeConfig(n_contacts=SPEED_CONTACTS, n_free_rays=0), seed=0)
    lo, hi = 4, SPEED_CONTACTS
    while lo < hi:  # bisection on the contact count (n_train grows with it)
        mid = (lo + hi) // 2
        gp = GPIS(GPISConfig()).fit(probe.contacts_m[:mid], probe.normals[:mid])
        lo, hi = (mid + 1, hi) if gp.n_train_ < n_train else (lo, mid)
    return GPIS(GPISConfig()).fit(probe.contacts_m[:lo], probe.normals[:lo])


def mesh_speed(repeats: int) -> list[dict[str, Any]]:
    """Median 64³ mean-only extraction time, banded vs dense, at two model sizes.

    The issue's n = 500 counts training points (rows of the GP), as in its scikit-learn
    comparison; it is also run at 500 *contacts* (several rows each) for scale.
    """
    obj = get_object("chair")
    out = []
    for label, gp in (
        ("n_train≈500", _fit_with_rows(obj, SPEED_ROWS)),
        (
            f"{SPEED_CONTACTS} contacts",
            GPIS(GPISConfig()).fit(
                *(lambda p: (p.contacts_m, p.normals))(
                    probe_object(obj, ProbeConfig(n_contacts=SPEED_CONTACTS, n_free_rays=0), seed=0)
                )
            ),
        ),
    ):
        band_times, band = _time_mesh(gp, 3, repeats)
        dense_times, dense = _time_mesh(gp, 1, max(1, repeats // 2))
        axes = [np.linspace(gp.bounds_m_[0, a], gp.bounds_m_[1, a], 64) for a in range(3)]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        t0 = time.perf_counter()
        gp.predict(grid, return_var=False)
        predict_ms = 1e3 * (time.perf_counter() - t0)
        out.append(
            {
                "case": label,
                "n_contacts": int(gp.n_contacts_),
                "n_train": int(gp.n_train_),
                "banded_median_ms": 1e3 * statistics.median(band_times),
                "banded_best_ms": 1e3 * min(band_times),
                "dense_median_ms": 1e3 * statistics.median(dense_times),
                "predict_full_grid_ms": predict_ms,
                "banded_equals_dense": bool(
                    np.array_equal(band.faces, dense.faces)
                    and np.allclose(band.vertices, dense.vertices, atol=1e-12)
                ),
            }
        )
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=5, help="probe seeds per shape (5)")
    parser.add_argument("--resolution", type=int, default=64, help="grid nodes per axis (64)")
    parser.add_argument("--repeats", type=int, default=5, help="timing repeats (5)")
    parser.add_argument("--shapes", default=",".join(object_names()), help="comma list")
    parser.add_argument("--json", help="write all rows and summaries here")
    args = parser.parse_args()
    console = Console(width=140)
    t_start = time.perf_counter()

    rows: list[Row] = []
    for name in args.shapes.split(","):
        obj = get_object(name)
        for n in CONTACT_COUNTS:
            for seed in range(args.seeds):
                rows.extend(evaluate(obj, n, seed, args.resolution))

    def mean(values: list[float]) -> float:
        return float(np.mean(values))

    table = Table(title=f"GPIS shape accuracy ({args.seeds} seeds, {args.resolution}³ mesh)")
    table.add_column("shape")
    for n in CONTACT_COUNTS:
        table.add_column(f"CD% {n}", justify="right")
        table.add_column(f"CD% {n}+free", justify="right")
    table.add_column("IoU 40 / +free", justify="right")
    table.add_column("NC 40 / +free", justify="right")
    shapes = list(dict.fromkeys(r.shape for r in rows))

    def pick(shape: str | None, n: int, free: bool) -> list[Row]:
        return [
            r
            for r in rows
            if (shape is None or r.shape == shape) and r.n_contacts == n and r.free == free
        ]

    for shape in [*shapes, None]:
        cells = []
        for n in CONTACT_COUNTS:
            for free in (False, True):
                cells.append(f"{mean([r.chamfer_pct for r in pick(shape, n, free)]):.2f}")
        iou = [mean([r.iou for r in pick(shape, 40, f)]) for f in (False, True)]
        nc = [mean([r.normal_consistency for r in pick(shape, 40, f)]) for f in (False, True)]
        label = shape if shape is not None else "[bold]mean[/bold]"
        table.add_row(label, *cells, f"{iou[0]:.3f} / {iou[1]:.3f}", f"{nc[0]:.3f} / {nc[1]:.3f}")
    console.print(table)

    summary: dict[str, Any] = {}
    for n in CONTACT_COUNTS:
        plain = mean([r.chamfer_pct for r in pick(None, n, False)])
        free = mean([r.chamfer_pct for r in pick(None, n, True)])
        seeds = sorted({r.seed for r in rows})
        spread = [
            float(
                np.std(
                    [mean([r.chamfer_pct for r in pick(None, n, f) if r.seed == s]) for s in seeds]
                )
            )
            for f in (False, True)
        ]
        summary[str(n)] = {
            "chamfer_pct": plain,
            "chamfer_pct_free": free,
            "seed_std_pct": spread[0],
            "seed_std_pct_free": spread[1],
            "target_pct": TARGET_PCT[n],
            "met": bool(plain <= TARGET_PCT[n]),
            "met_free": bool(free <= TARGET_PCT[n]),
            "free_improves": bool(free < plain),
            "iou": mean([r.iou for r in pick(None, n, False)]),
            "iou_free": mean([r.iou for r in pick(None, n, True)]),
            "normal_consistency": mean([r.normal_consistency for r in pick(None, n, False)]),
            "normal_consistency_free": mean([r.normal_consistency for r in pick(None, n, True)]),
        }

        def verdict(ok: bool) -> str:
            return "met" if ok else "MISSED"

        console.print(
            f"{n} contacts (target ≤ {TARGET_PCT[n]} %): mean Chamfer without free space "
            f"{plain:.2f} % (seed-to-seed std {spread[0]:.2f}) {verdict(plain <= TARGET_PCT[n])}; "
            f"with free space {free:.2f} % (std {spread[1]:.2f}) {verdict(free <= TARGET_PCT[n])}; "
            f"free space {'improves' if free < plain else 'does NOT improve'} it"
        )

    speed = mesh_speed(args.repeats)
    timing = Table(title="64³ zero-level-set extraction, mean only (chair)")
    for col in (
        "case",
        "contacts",
        "rows n",
        "banded median ms",
        "banded best ms",
        "dense median ms",
        "GPIS μ on all 64³ ms",
        "banded = dense",
    ):
        timing.add_column(col, justify="right")
    for sp in speed:
        timing.add_row(
            sp["case"],
            str(sp["n_contacts"]),
            str(sp["n_train"]),
            f"{sp['banded_median_ms']:.0f}",
            f"{sp['banded_best_ms']:.0f}",
            f"{sp['dense_median_ms']:.0f}",
            f"{sp['predict_full_grid_ms']:.0f}",
            "yes" if sp["banded_equals_dense"] else "NO",
        )
    console.print(timing)
    target = speed[0]["banded_median_ms"]
    console.print(
        f"64³ mesh at n_train ≈ 500: median {target:.0f} ms, target ≤ "
        f"{SPEED_TARGET_MS:.0f} ms: {'met' if target <= SPEED_TARGET_MS else 'MISSED'}"
    )
    elapsed = time.perf_counter() - t_start
    console.print(
        f"total {elapsed:.0f} s on {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} CPUs"
    )
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(
                {
                    "rows": [r.__dict__ for r in rows],
                    "summary": summary,
                    "speed": speed,
                    "seconds": elapsed,
                },
                fh,
                indent=2,
            )


if __name__ == "__main__":
    main()
