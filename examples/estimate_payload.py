"""Estimate a payload from a wrist log, then ask where to tilt the wrist next.

Run from the repository root: ``python examples/estimate_payload.py``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from heftkit.estimation import JointPayloadEstimator, propose_from_estimate
from heftkit.io._wrench_log import read_wrench_log
from heftkit.sim.logs import PayloadTruth, PoseSchedule, SensorNoise, simulate_log

HERE = Path(__file__).resolve().parent


def main() -> None:
    # 1. A logged probe: the example log shipped with the repository.
    samples = read_wrench_log(HERE / "data" / "example_log.csv")
    est = JointPayloadEstimator().fit(samples).estimate_
    sd = np.sqrt(np.diag(est.com_cov_m2)) * 1000
    print(f"mass {est.mass_kg:.3f} ± {est.mass_std_kg:.3f} kg")
    print(f"COM  {np.round(est.com_m, 4)} m  (± {np.round(sd, 3)} mm)")
    d = est.diagnostics
    assert d is not None  # a batch fit always reports what it did with the samples
    print(
        f"used {est.n_used} of {est.n_samples} samples; rejected {d.n_invalid} invalid, "
        f"{d.n_moving} moving, {d.n_outliers} outliers"
    )

    # 2. After lifting in one pose only, the COM along gravity is unknown ...
    one_pose = simulate_log(
        PayloadTruth(mass_kg=12.0, com_m=np.array([0.1, 0.05, -0.2])),
        PoseSchedule(n_poses=1),
        SensorNoise(),
        seed=0,
    )
    first = JointPayloadEstimator().fit(one_pose.samples).estimate_
    for w in first.warnings:
        print("warning:", w)
    # ... so ask which tilt teaches the most.
    best = propose_from_estimate(first)[0]
    axis = np.round(best.tilt_axis_world, 2)
    print(
        f"next pose: tilt {best.tilt_deg:.0f} deg about world axis {axis}, "
        f"expected gain {best.expected_info_gain_nats:.2f} nats, "
        f"COM std after {np.round(best.com_std_after_m * 1000, 2)} mm"
    )


if __name__ == "__main__":
    main()
