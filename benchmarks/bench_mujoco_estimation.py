"""heftkit's JointPayloadEstimator on MuJoCo logs (``heftkit simulate-log --sim mujoco``).

Per (object, grasp): the MuJoCo robot grips, lifts and dwells 3 s at the start pose and four
20 deg wrist turns tilting gravity (the default schedule, default sensor model: bias, drift,
0.15 N / 0.01 N·m noise); the estimator fits the log. Reported: mass error (%), COM error
(mm) against the truth at the first dwell and against the mean of the per-dwell truths, the
largest per-axis error in reported standard deviations, and the object's in-hand motion over
the log (truth), which the estimator cannot see.

Run: ``.venv/bin/python benchmarks/bench_mujoco_estimation.py [object:grasp ...]``.
"""

from __future__ import annotations

import sys

import numpy as np

from heftkit.errors import HeftkitError
from heftkit.estimation import JointPayloadEstimator
from heftkit.sim.mujoco import GraspSlipError
from heftkit.sim.mujoco.logs import simulate_mujoco_log

DEFAULT = ("stanchion:0", "stanchion:1", "pallet:0", "pallet:1", "hand_truck:0", "chair:1")


def main() -> None:
    cases = sys.argv[1:] or list(DEFAULT)
    print(
        "| object:grasp | mass err % | COM err mm (first / mean truth) | max |err|/σ "
        "(mean truth) | in-hand motion mm | warnings |"
    )
    print("|---|---|---|---|---|---|")
    for case in cases:
        name, grasp = case.split(":")
        try:
            log = simulate_mujoco_log(name, int(grasp), seed=0)
        except (HeftkitError, GraspSlipError) as exc:
            print(f"| {case} | – | – | – | – | {type(exc).__name__}: {str(exc)[:80]} |")
            continue
        try:
            est = JointPayloadEstimator().fit(log.samples).estimate_
        except HeftkitError as exc:  # the estimator refuses the log (e.g. implausible)
            d = 1000 * log.com_displacement_m
            print(f"| {case} | – | – | – | {d:.2f} | {type(exc).__name__}: {str(exc)[:80]} |")
            continue
        m_err = 100 * (est.mass_kg - log.mass_kg) / log.mass_kg
        mean_truth = log.com_per_dwell_ee1_m.mean(axis=0)
        e_first = 1000 * np.linalg.norm(est.com_m - log.com_ee1_m)
        e_mean = 1000 * np.linalg.norm(est.com_m - mean_truth)
        z = np.max(np.abs(est.com_m - mean_truth) / np.sqrt(np.diag(est.com_cov_m2)))
        warn = len(est.warnings)
        print(
            f"| {case} | {m_err:+.3f} | {e_first:.2f} / {e_mean:.2f} | {z:.1f} | "
            f"{1000 * log.com_displacement_m:.2f} | {warn} |"
        )


if __name__ == "__main__":
    main()
