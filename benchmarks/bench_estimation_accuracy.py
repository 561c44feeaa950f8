"""Accuracy and calibration of the payload estimators on simulated logs (issue 2, §5).

Usage::

    python benchmarks/bench_estimation_accuracy.py [--logs 60] [--seed 2026] [--out docs/benchmarks-estimation-accuracy.md]

Each log: mass 3–30 kg, COM uniform in a 0.5 m ball, 4–8 dwell poses tilted 25–45°, force
noise 0.3 N and torque noise 0.02 N·m, bias up to ±3 N and ±0.3 N·m, 0.2 % garbage spikes
and 0.2 % NaN rows; every other log has 1–3 kicks of 20–60 N for 0.2 s (plus the wobble that
follows). Three estimators see the same log:

* ``joint`` — the default JointPayloadEstimator (bias, robust, sandwich covariance);
* ``paper`` — the paper's heteroscedastic COM + Normal-Gamma weight, no bias, fed the same
  samples the joint model kept (so the difference is the model, not the sample selection);
* ``lstsq`` — plain least squares of the same linear model on every finite row.

Calibration: share of logs whose true COM lies inside the reported 3σ ellipsoid
(Mahalanobis distance ≤ 3; a correct Gaussian posterior gives 97.1 %).
The Cramér–Rao bound of each log uses the truly static samples and the true noise.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from _report import report
from heftkit.estimation import (
    JointPayloadEstimator,
    LeastSquaresPayloadEstimator,
    PaperPayloadEstimator,
    cramer_rao_bound,
)
from heftkit.sim.logs import KickConfig, PoseSchedule, SensorNoise, random_payload, simulate_log

MAHALANOBIS_3SIGMA = 3.0


def run(n_logs: int, seed: int) -> list[dict[str, object]]:
    rng = np.random.default_rng(seed)
    rows = []
    for i in range(n_logs):
        truth = random_payload(rng)
        kicked = i % 2 == 1
        schedule = PoseSchedule(
            n_poses=int(rng.integers(4, 9)), tilt_deg=float(rng.uniform(25, 45))
        )
        noise = SensorNoise(spike_rate=0.002, nan_rate=0.002)
        kicks = KickConfig(n_kicks=int(rng.integers(1, 4)) if kicked else 0)
        log = simulate_log(truth, schedule, noise, kicks, seed=rng)
        joint = JointPayloadEstimator().fit(log.samples)
        used = log.samples.subset(joint.used_mask_)
        ests = {
            "joint": joint.estimate_,
            "paper": PaperPayloadEstimator().fit(used).estimate_,
            "lstsq": LeastSquaresPayloadEstimator().fit(log.samples).estimate_,
        }
        st = log.truth.static_mask
        g_s = log.truth.gravity_mps2 * log.samples.gravity_unit_sensor()[st]
        crb_mass, crb_com = cramer_rao_bound(g_s, truth.mass_kg, truth.com_m, 0.3, 0.02)
        row: dict[str, object] = {
            "kicked": kicked,
            "crb_mass_pct": 100 * crb_mass / truth.mass_kg,
            "crb_com_mm": 1000 * float(np.sqrt(np.trace(crb_com))),
        }
        for name, est in ests.items():
            e = est.com_m - truth.com_m
            try:
                d = float(np.sqrt(e @ np.linalg.solve(est.com_cov_m2, e)))
            except np.linalg.LinAlgError:
                d = float("inf")
            row[name] = {
                "mass_pct": 100 * abs(est.mass_kg - truth.mass_kg) / truth.mass_kg,
                "com_mm": 1000 * float(np.linalg.norm(e)),
                "inside_3sigma": d <= MAHALANOBIS_3SIGMA,
            }
        rows.append(row)
    return rows


def summarise(rows: list[dict[str, object]]) -> list[list[str]]:
    table = []
    for subset, sel in (("clean", False), ("kicked", True)):
        part = [r for r in rows if r["kicked"] == sel]
        crb_m = np.median([r["crb_mass_pct"] for r in part])
        crb_c = np.median([r["crb_com_mm"] for r in part])
        for name in ("joint", "paper", "lstsq"):
            m = np.array([r[name]["mass_pct"] for r in part])  # type: ignore[index]
            c = np.array([r[name]["com_mm"] for r in part])  # type: ignore[index]
            cal = np.mean([r[name]["inside_3sigma"] for r in part])  # type: ignore[index]
            table.append(
                [
                    subset,
                    name,
                    str(len(part)),
                    f"{np.median(m):.4f}",
                    f"{m.max():.4f}",
                    f"{np.median(c):.3f}",
                    f"{c.max():.3f}",
                    f"{100 * cal:.0f} %",
                    f"{crb_m:.4f}",
                    f"{crb_c:.3f}",
                ]
            )
    return table


HEADER = [
    "logs",
    "estimator",
    "n",
    "mass err median %",
    "mass err worst %",
    "COM err median mm",
    "COM err worst mm",
    "inside 3σ",
    "CRB mass % (median)",
    "CRB COM mm (median)",
]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--logs", type=int, default=60)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--out", type=Path, default=None, help="write a markdown report here")
    args = ap.parse_args()
    rows = run(args.logs, args.seed)
    table = summarise(rows)
    report(f"Payload estimation on {args.logs} simulated logs", HEADER, table, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
