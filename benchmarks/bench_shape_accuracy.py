"""Shape-from-touch accuracy and meshing speed (issue 3 targets).

Accuracy: every catalogue object is probed from random directions (several seeds) with 15 and
40 contacts, each with and without free-space evidence (the same contacts; "free" adds the
points of missed probes). The GPIS zero level set is meshed and compared with the true mesh:
symmetric Chamfer distance as a percentage of the true bounding-box diagonal, volumetric IoU
(exact primitive membership for the truth, the GPIS sign for the estimate) and normal
consistency. Targets: mean Chamfer <= 2 % with 40 contacts, <= 3.5 % with 15, and free space
lowers both means.

Speed: a 64³ zero-level-set extraction (mean only) of a GPIS fitted to n = 500 contacts,
median of repeated runs, banded grid (the default) and dense grid side by side. Target
<= 150 ms.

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

from heftkit.shape import GPIS, GPISConfig
from heftkit.shape.mesh import MeshConfig, extract_mesh
from heftkit.shape.metrics import implicit_inside, score_shape
from heftkit.sim.objects import SimObject, get_object, object_names
from heftkit.sim.probe import ProbeConfig, probe_object

CONTACT_COUNTS = (15, 40)
TARGET_PCT = {15: 3.5, 40: 2.0}
N_FREE_RAYS = 10
FREE_POINTS_PER_RAY = 4
SPEED_TARGET_MS = 150.0
SPEED_CONTACTS = 500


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


def mesh_speed(repeats: int) -> dict[str, Any]:
    """Median 64³ mean-only extraction time at n = 500 contacts, banded vs dense."""
    obj = get_object("chair")
    probe = probe_object(obj, ProbeConfig(n_contacts=SPEED_CONTACTS, n_free_rays=0), seed=0)
    gp = GPIS(GPISConfig()).fit(probe.contacts_m, probe.normals)
    out: dict[str, Any] = {"n_contacts": SPEED_CONTACTS, "n_train": int(gp.n_train_)}
    meshes = {}
    for label, step in (("banded", 3), ("dense", 1)):
        cfg = MeshConfig(resolution=64, coarse_step=step, with_sigma=False, max_grow=0)
        meshes[label] = extract_mesh(gp, gp.bounds_m_, cfg)  # warm-up
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            extract_mesh(gp, gp.bounds_m_, cfg)
            times.append(time.perf_counter() - t0)
        out[f"{label}_median_ms"] = 1e3 * statistics.median(times)
        out[f"{label}_best_ms"] = 1e3 * min(times)
    out["banded_equals_dense"] = bool(
        np.array_equal(meshes["banded"].faces, meshes["dense"].faces)
        and np.allclose(meshes["banded"].vertices, meshes["dense"].vertices, atol=1e-12)
    )
    # The GPIS mean alone on the full grid, to separate model time from meshing overhead.
    axes = [np.linspace(gp.bounds_m_[0, a], gp.bounds_m_[1, a], 64) for a in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    times = []
    for _ in range(max(1, repeats // 2)):
        t0 = time.perf_counter()
        gp.predict(grid, return_var=False)
        times.append(time.perf_counter() - t0)
    out["predict_full_grid_median_ms"] = 1e3 * statistics.median(times)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=3, help="probe seeds per shape (3)")
    parser.add_argument("--resolution", type=int, default=64, help="grid nodes per axis (64)")
    parser.add_argument("--repeats", type=int, default=7, help="timing repeats (7)")
    parser.add_argument("--shapes", default=",".join(object_names()), help="comma list")
    parser.add_argument("--json", help="write all rows and summaries here")
    args = parser.parse_args()
    console = Console()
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
        summary[str(n)] = {
            "chamfer_pct": plain,
            "chamfer_pct_free": free,
            "target_pct": TARGET_PCT[n],
            "met": bool(plain <= TARGET_PCT[n] and free <= TARGET_PCT[n]),
            "free_improves": bool(free < plain),
            "iou": mean([r.iou for r in pick(None, n, False)]),
            "iou_free": mean([r.iou for r in pick(None, n, True)]),
            "normal_consistency": mean([r.normal_consistency for r in pick(None, n, False)]),
            "normal_consistency_free": mean([r.normal_consistency for r in pick(None, n, True)]),
        }
        console.print(
            f"{n} contacts: mean Chamfer {plain:.2f} % → {free:.2f} % with free space "
            f"(target ≤ {TARGET_PCT[n]} %): {'met' if summary[str(n)]['met'] else 'MISSED'}; "
            f"free space {'improves' if free < plain else 'does NOT improve'} it"
        )

    speed = mesh_speed(args.repeats)
    console.print(
        f"64³ mesh, mean only, n = {speed['n_contacts']} contacts ({speed['n_train']} training "
        f"rows): banded median {speed['banded_median_ms']:.0f} ms (best "
        f"{speed['banded_best_ms']:.0f}), dense median {speed['dense_median_ms']:.0f} ms; GPIS "
        f"mean on all 64³ nodes {speed['predict_full_grid_median_ms']:.0f} ms; banded mesh "
        f"{'equals' if speed['banded_equals_dense'] else 'DIFFERS from'} dense; target ≤ "
        f"{SPEED_TARGET_MS:.0f} ms: {'met' if speed['banded_median_ms'] <= SPEED_TARGET_MS else 'MISSED'}"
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
