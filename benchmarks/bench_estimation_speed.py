"""Speed of the payload estimators (issue 2, §5): batch fit and online update.

Usage::

    python benchmarks/bench_estimation_speed.py [--repeats 30] [--out docs/benchmarks-estimation-speed.md]

* batch: the full JointPayloadEstimator.fit pipeline on a 2,000-sample log (4 dwell poses,
  noise, 0.2 % spikes and NaN rows, one kick) — target ≤ 50 ms;
* online: one JointPayloadEstimator.update (Student-t weight, information update, solve)
  — target ≤ 50 µs;
* the library equivalent of the robust fit: ``scipy.optimize.least_squares`` with
  ``loss="soft_l1"`` on the same quasi-static samples and the same linear model, started
  from zero — the hand-written EM must beat it in time at equal or better accuracy.

Times are medians over repeats (time.perf_counter); one BLAS thread pool (numpy's).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from _report import report
from heftkit.estimation import JointPayloadEstimator, QuasiStaticConfig
from heftkit.estimation._linear_model import design_matrices
from heftkit.estimation._robust import quasi_static_mask
from heftkit.sim.logs import KickConfig, PayloadTruth, PoseSchedule, SensorNoise, simulate_log


def median_time(fn, repeats: int) -> float:
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=30)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()

    truth = PayloadTruth(
        mass_kg=15.0,
        com_m=np.array([0.2, -0.1, -0.3]),
        force_bias_n=np.array([2.0, -1.0, 0.5]),
        torque_bias_nm=np.array([0.1, 0.2, -0.1]),
    )
    # 4 poses: 4 × 3 s dwell + 3 × 2.67 s moves at 100 Hz = 2,000 samples.
    schedule = PoseSchedule(n_poses=4, dwell_s=3.0, move_s=8.0 / 3.0)
    log = simulate_log(
        truth,
        schedule,
        SensorNoise(spike_rate=0.002, nan_rate=0.002),
        KickConfig(n_kicks=1),
        seed=1,
    )
    n = len(log.samples)

    est = JointPayloadEstimator()
    t_batch = median_time(lambda: est.fit(log.samples), args.repeats)
    batch_err = 1000 * float(np.linalg.norm(est.estimate_.com_m - truth.com_m))

    s = log.samples.subset(est.used_mask_)
    online = JointPayloadEstimator()
    k = len(s)

    def feed() -> None:
        for i in range(k):
            online.update(s.force_n[i], s.torque_nm[i], s.quat_world_sensor_wxyz[i])

    t_online = median_time(feed, max(args.repeats // 10, 3)) / k

    # Library equivalent: robust least squares on the quasi-static (not kick-filtered) rows.
    valid = log.samples.subset(log.samples.valid_mask)
    st = quasi_static_mask(valid.t_s, valid.quat_world_sensor_wxyz, QuasiStaticConfig())
    v = valid.subset(st)
    A = design_matrices(9.80665 * v.gravity_unit_sensor(), True)
    scale = np.array([0.3] * 3 + [0.02] * 3)
    A_w = (A / scale[None, :, None]).reshape(-1, 10)
    y_w = (np.hstack([v.force_n, v.torque_nm]) / scale).ravel()
    res = {}

    def lib() -> None:
        res["x"] = least_squares(
            lambda th: A_w @ th - y_w, np.zeros(10), jac=lambda th: A_w, loss="soft_l1", f_scale=3.0
        ).x

    t_lib = median_time(lib, max(args.repeats // 3, 3))
    lib_err = 1000 * float(np.linalg.norm(res["x"][1:4] / res["x"][0] - truth.com_m))

    rows = [
        [
            "batch fit (full pipeline)",
            f"{n}",
            f"{1000 * t_batch:.1f} ms",
            "≤ 50 ms",
            f"{batch_err:.3f}",
        ],
        [
            "scipy least_squares soft_l1 (same model)",
            f"{len(v)}",
            f"{1000 * t_lib:.1f} ms",
            "—",
            f"{lib_err:.3f}",
        ],
        ["online update (per sample)", "1", f"{1e6 * t_online:.1f} µs", "≤ 50 µs", "—"],
    ]
    header = ("what", "samples", "median time", "target", "COM error mm")
    report("Payload estimator speed", header, rows, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
