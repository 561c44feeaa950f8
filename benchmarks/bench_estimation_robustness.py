"""Calibration of the default payload estimator under real sensors' errors (issue 11, §3).

Usage::

    python benchmarks/bench_estimation_robustness.py [--logs 100] [--seed-base 90000] [--out FILE.md]

Each scenario simulates ``--logs`` logs (mass 3–30 kg, COM in a 0.5 m ball, 4–8 dwell poses
tilted 25–45°, noise 0.3 N / 0.02 N·m, bias ±3 N / ±0.3 N·m; log i uses seed
``seed_base + i``, the same payload and poses in every scenario) with one effect:

* ``clean``; ``orientation 0.2°``: a random orientation error per dwell (each axis 0.2° std);
* ``Fz noise 4×`` / ``6×``; ``drift 1 N``: the force bias drifts 1 N over the log (and
  0.1 N·m on torque);
* ``saturation``: the force range sits 0.5 N inside the largest |Fz|, so the most loaded
  dwell clips; ``swap``: the payload is swapped for another after a random dwell (the truth
  is the last payload); ``swap mid-dwell``: swapped while the wrist holds still, 30–70 %
  into a random dwell (the log of the first payload up to then, of the second after, same
  poses and bias); ``tool 1.5 kg``: a hand between sensor and payload (the truth is
  hand + payload).

Reported: share of logs whose true mass lies within ±3σ and whose true COM lies inside the
3σ ellipsoid (a correct Gaussian gives 99.7 % and 97.1 %), fits that raised, quasi-static
samples rejected as outliers (median share, and logs where a whole clean dwell was lost),
swaps detected within one dwell, payload_change events on logs without a swap (false
alarms), and the median COM error over the Cramér–Rao bound.
``implausible``: a reaction-sign log, millinewtons, N·mm torques, world-in-sensor and
(x, y, z, w) quaternions, an empty gripper — share refused with ImplausibleEstimateError.
Runs against whichever ``heftkit.estimation`` is importable (the "before" column used the
pre-issue-11 estimation package with this simulator).
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from _report import report
from heftkit.errors import HeftkitError
from heftkit.estimation import JointPayloadEstimator, WrenchSamples, cramer_rao_bound
from heftkit.sim.logs import (
    PayloadSwap,
    PayloadTruth,
    PoseSchedule,
    SensorErrors,
    SensorNoise,
    SimulatedLog,
    random_payload,
    simulate_log,
)

SCENARIOS = (
    "clean",
    "orientation 0.2°",
    "Fz noise 4×",
    "Fz noise 6×",
    "drift 1 N",
    "saturation",
    "swap",
    "swap mid-dwell",
    "tool 1.5 kg",
)
IMPLAUSIBLE = ("reaction sign", "mN", "N·mm", "world-in-sensor", "xyzw", "empty")


def make_log(scenario: str, seed: int) -> tuple[Any, PayloadTruth]:
    rng = np.random.default_rng(seed)
    truth = random_payload(rng)
    schedule = PoseSchedule(n_poses=int(rng.integers(4, 9)), tilt_deg=float(rng.uniform(25, 45)))
    other = random_payload(rng)
    after = int(rng.integers(0, schedule.n_poses - 1))
    hand = PayloadTruth(mass_kg=1.5, com_m=rng.uniform(-0.05, 0.05, size=3))
    noise, errors, swap = SensorNoise(), SensorErrors(), None
    if scenario == "orientation 0.2°":
        errors = SensorErrors(orientation_error_std_deg=0.2)
    elif scenario.startswith("Fz noise"):
        noise = SensorNoise(force_axis_scale=(1.0, 1.0, float(scenario.split()[2][:-1])))
    elif scenario == "drift 1 N":
        errors = SensorErrors(force_bias_drift_n=1.0, torque_bias_drift_nm=0.1)
    elif scenario == "saturation":
        clean = simulate_log(truth, schedule, noise, seed=seed)
        limit = float(np.abs(clean.samples.force_n[clean.truth.static_mask, 2]).max()) - 0.5
        errors = SensorErrors(force_range_n=limit)
    elif scenario == "swap":
        swap = PayloadSwap(other, after_dwell=after)
    elif scenario == "tool 1.5 kg":
        errors = SensorErrors(tool=hand)
    elif scenario == "swap mid-dwell":
        return mid_dwell_swap(truth, other, schedule, seed, rng)
    log = simulate_log(truth, schedule, noise, seed=seed, errors=errors, swap=swap)
    target = log.truth.payload_after_swap if swap is not None else log.truth.estimand
    assert target is not None
    return log, target


def mid_dwell_swap(
    truth: PayloadTruth,
    other: PayloadTruth,
    schedule: PoseSchedule,
    seed: int,
    rng: np.random.Generator,
) -> tuple[Any, PayloadTruth]:
    """A log whose payload is swapped for ``other`` inside a random dwell (wrist still)."""
    other = dataclasses.replace(
        other, force_bias_n=truth.force_bias_n, torque_bias_nm=truth.torque_bias_nm
    )
    first = simulate_log(truth, schedule, seed=seed)
    second = simulate_log(other, schedule, seed=seed + 1)
    lo, hi = first.truth.dwell_intervals_s[int(rng.integers(0, schedule.n_poses))]
    t_swap = lo + float(rng.uniform(0.3, 0.7)) * (hi - lo)
    after = (first.samples.t_s >= t_swap)[:, None]
    a, b = first.samples, second.samples
    samples = WrenchSamples(
        a.t_s,
        np.where(after, b.force_n, a.force_n),
        np.where(after, b.torque_nm, a.torque_nm),
        a.quat_world_sensor_wxyz,
    )
    log_truth = dataclasses.replace(first.truth, swap_time_s=t_swap, payload_after_swap=other)
    return SimulatedLog(samples, log_truth), other


def lost_dwell(log: Any, used: np.ndarray) -> bool:
    """Whether a clean (kick-free, unclipped) dwell lost more than half its samples."""
    st = log.truth.static_mask
    sat = log.truth.saturated_mask
    t = log.samples.t_s
    for lo, hi in log.truth.dwell_intervals_s:
        sel = st & (t >= lo) & (t <= hi)
        if sat is not None and np.any(sat & sel):
            continue
        if log.truth.swap_time_s is not None and lo < log.truth.swap_time_s:
            continue  # (partly) another payload's dwell, left out by design
        if np.sum(used & sel) < 0.5 * np.sum(sel):
            return True
    return False


def run_scenario(scenario: str, n_logs: int, seed_base: int) -> list[str]:
    mass_in = com_in = failed = lost = swaps = false_alarms = 0
    outlier_share, crb_ratio = [], []
    for i in range(n_logs):
        log, target = make_log(scenario, seed_base + i)
        est_obj = JointPayloadEstimator()
        try:
            est = est_obj.fit(log.samples).estimate_
        except HeftkitError:
            failed += 1
            continue
        d = est.com_m - target.com_m
        mass_in += abs(est.mass_kg - target.mass_kg) <= 3 * est.mass_std_kg
        com_in += float(d @ np.linalg.solve(est.com_cov_m2, d)) <= 9.0
        diag = est.diagnostics
        st = log.truth.static_mask
        outlier_share.append(diag.n_outliers / max(int(st.sum()), 1))
        lost += lost_dwell(log, est_obj.used_mask_)
        if scenario.startswith("swap"):
            events = [e for e in getattr(est, "events", ()) if e.kind == "payload_change"]
            swaps += len(events) == 1 and abs(events[0].t_s - log.truth.swap_time_s) < 3.0
        elif any(e.kind == "payload_change" for e in getattr(est, "events", ())):
            false_alarms += 1
        if scenario == "clean":
            g_s = log.truth.gravity_mps2 * log.samples.gravity_unit_sensor()[st]
            _, crb = cramer_rao_bound(g_s, target.mass_kg, target.com_m, 0.3, 0.02)
            crb_ratio.append(float(np.linalg.norm(d)) / float(np.sqrt(np.trace(crb))))
    n_ok = max(n_logs - failed, 1)
    return [
        scenario,
        str(n_logs),
        f"{100 * mass_in / n_logs:.0f} %",
        f"{100 * com_in / n_logs:.0f} %",
        str(failed),
        f"{100 * np.median(outlier_share):.1f} %" if outlier_share else "—",
        f"{lost} / {n_ok}",
        f"{100 * swaps / n_logs:.0f} %" if scenario.startswith("swap") else "—",
        "—" if scenario.startswith("swap") else str(false_alarms),
        f"{np.median(crb_ratio):.2f}" if crb_ratio else "—",
    ]


def implausible_samples(kind: str, seed: int) -> WrenchSamples:
    rng = np.random.default_rng(seed)
    truth = random_payload(rng)
    if kind == "empty":
        truth = PayloadTruth(mass_kg=1e-9, com_m=np.zeros(3), force_bias_n=truth.force_bias_n)
    s = simulate_log(truth, PoseSchedule(n_poses=int(rng.integers(4, 9))), seed=rng).samples
    f, t, q = s.force_n, s.torque_nm, s.quat_world_sensor_wxyz
    f, t, q = {
        "reaction sign": (-f, -t, q),
        "mN": (1e3 * f, 1e3 * t, q),
        "N·mm": (f, 1e3 * t, q),
        "world-in-sensor": (f, t, q * np.array([1.0, -1.0, -1.0, -1.0])),
        "xyzw": (f, t, np.roll(q, -1, axis=1)),
        "empty": (f, t, q),
    }[kind]
    return WrenchSamples(s.t_s, f, t, q)


def run_implausible(n_logs: int, seed_base: int) -> list[str]:
    flagged = 0
    total = 0
    for kind in IMPLAUSIBLE:
        for i in range(n_logs):
            total += 1
            try:
                JointPayloadEstimator().fit(implausible_samples(kind, seed_base + i))
            except HeftkitError as exc:
                flagged += type(exc).__name__ == "ImplausibleEstimateError"
    dashes = ["—"] * 6
    return ["implausible (6 kinds)", str(total), *dashes, "—", f"refused {flagged} / {total}"]


HEADER = [
    "scenario",
    "logs",
    "mass inside 3σ",
    "COM inside 3σ",
    "fit raised",
    "outliers (median share)",
    "clean dwell lost",
    "swap found within a dwell",
    "payload_change false alarms",
    "COM err / CRB (median)",
]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--logs", type=int, default=100)
    ap.add_argument("--seed-base", type=int, default=90000)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    rows = [run_scenario(s, args.logs, args.seed_base) for s in SCENARIOS]
    rows.append(run_implausible(max(args.logs // 10, 2), args.seed_base))
    report(
        f"Estimator under real sensors' errors, seeds {args.seed_base}+",
        HEADER,
        rows,
        args.out,
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
