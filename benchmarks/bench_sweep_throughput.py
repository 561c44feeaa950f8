"""Sweep throughput (issue 12): trials per minute in one process, on the local process pool
and on a 2-worker Dask LocalCluster, and the sweep's own overhead per trial.

Real trials: the statics simulator's behaviour trials (``--objects``, ``--grasps``, policy
heftkit). Overhead: a trial that does nothing but return its row, so what is measured is
the sweep itself — shipping the call to a worker and back, the event log (opened, fsync-ed
per line, closed), and ``trials.csv`` rewritten atomically after every trial.

    python benchmarks/bench_sweep_throughput.py [--objects chair,pallet,stanchion]
        [--grasps 2] [--noop 40] [--out docs/bench_sweep.md]
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

import numpy as np

from _report import report
from heftkit.behaviour.events import EventLog
from heftkit.behaviour.result import TrialResult
from heftkit.sweep.executor import SerialExecutor, make_dask_executor, make_executor
from heftkit.sweep.runner import run_sweep
from heftkit.sweep.spec import ObjectSource, TrialSpec, plan_trials
from heftkit.sweep.statics import STATICS
from heftkit.sweep.trace import TrialOutput, TrialTrace


def noop_trial(spec: TrialSpec, events: EventLog) -> TrialOutput:
    """A trial that only logs one event and returns a row: the sweep's overhead alone."""
    events.emit("state", 0.0, "lift")
    nan = math.nan
    result = TrialResult(
        object=spec.object, grasp=spec.grasp, seed=spec.seed, policy=spec.policy,
        outcome="success", failure_reason=None, failure_detail="", ee1_reduction_pct=50.0,
        ee2_increase_pct=50.0, ee2_ee1_ratio=1.0, touches=0, wrist_turns=0,
        slip_injected=False, slip_detected_s=nan, duration_s=0.0,
    )  # fmt: skip
    e, p = np.zeros(0), np.zeros((0, 3))
    return TrialOutput(result, TrialTrace(e, e, e, nan, p, p, p))


def _time(plan: list[TrialSpec], fn, make) -> tuple[float, int]:
    ex = make()
    workers = getattr(ex, "n_workers", getattr(ex, "_max_workers", 1))
    try:
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            run = run_sweep(plan, d, fn, ex, max_in_flight=2 * workers)
            dt = time.perf_counter() - t0
            assert len(run.ran) == len(plan)
    finally:
        ex.shutdown()
    return dt, workers


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--objects", default="chair,pallet,stanchion")
    ap.add_argument("--grasps", type=int, default=2)
    ap.add_argument("--noop", type=int, default=40, help="no-op trials for the overhead")
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    objects = [STATICS.builtin_object(n) for n in args.objects.split(",")]
    real = plan_trials(objects, seed=0, policies=("heftkit",), max_grasps=args.grasps)
    noop = plan_trials([ObjectSource("noop", args.noop)], seed=0, policies=("heftkit",))
    # The pool forks its workers: start it before this process runs any trial (and so any
    # BLAS/numba thread), as `heftkit reproduce` does; the in-process run comes last.
    executors = {
        "local pool, 2 processes": lambda: make_executor(2),
        "Dask LocalCluster, 2 workers": lambda: make_dask_executor(None, 2),
        "one process (SerialExecutor)": lambda: SerialExecutor(),
    }
    rows = []
    for name, make in executors.items():
        dt, workers = _time(real, STATICS.run_trial, make)
        print(f"{name}: {len(real)} trials in {dt:.1f} s", flush=True)
        dt0, _ = _time(noop, noop_trial, make)
        print(f"{name}: {len(noop)} no-op trials in {dt0:.2f} s", flush=True)
        rows.append([
            name, str(workers), f"{len(real)}", f"{dt:.1f}", f"{60 * len(real) / dt:.1f}",
            f"{1000 * dt0 / len(noop):.1f}",
        ])  # fmt: skip
    report(
        "Sweep throughput",
        ["executor", "workers", "trials", "wall s", "trials / min", "overhead ms / trial"],
        rows,
        args.out,
    )


if __name__ == "__main__":
    main()
