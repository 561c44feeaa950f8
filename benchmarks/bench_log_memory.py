"""Memory and time of reading a long wrist log (issue 11, §1 "Memory", §3 target).

Usage::

    python benchmarks/bench_log_memory.py [--rows 1000000] [--estimate] [--out docs/benchmarks-log-memory.md]

Writes a LOG.csv of ``--rows`` rows (a simulated 12 kg payload through 21 dwell poses at
100 Hz, tiled to length), then, each in a fresh subprocess so the peak is its own:

* ``read_wrench_log`` (chunked reader) — target for 10⁶ rows: ≤ 300 MB peak RSS, ≤ 10 s;
* ``iter_wrench_log`` (streaming, nothing kept) — bounded memory whatever the length;
* with ``--estimate``: ``heftkit estimate LOG.csv --out EST.json`` end to end (the CLI
  streams the log through ``JointPayloadEstimator.fit_chunks``: bounded memory), and, with
  ``--in-memory``, ``read_wrench_log`` + ``JointPayloadEstimator.fit`` for comparison.

Peak memory is the child's maximum resident set size (``resource.getrusage``), including
the interpreter and numpy/scipy (~70 MB); time is wall-clock of the call in the child.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from _report import report

_CHILD = r"""
import json, resource, sys, time
mode, path = sys.argv[1], sys.argv[2]
import numpy as np
from heftkit.io._wrench_log import iter_wrench_log, read_wrench_log
t0 = time.perf_counter()
if mode == "read":
    n = len(read_wrench_log(path))
elif mode == "stream":
    n = sum(len(s) for s in iter_wrench_log(path))
elif mode == "estimate":  # heftkit estimate LOG.csv --out EST.json, in this process
    from heftkit.cli import main
    out = path + ".est.json"
    assert main(["estimate", path, "--out", out]) == 0
    n = json.load(open(out))["n_samples"]
else:  # the in-memory fit of the whole log, for comparison
    from heftkit.estimation import JointPayloadEstimator
    n = JointPayloadEstimator().fit(read_wrench_log(path)).estimate_.n_samples
dt = time.perf_counter() - t0
print(json.dumps({"rows": n, "s": dt, "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def write_log(path: Path, rows: int) -> None:
    from heftkit.io._wrench_log import LOG_COLUMNS
    from heftkit.sim.logs import PayloadTruth, PoseSchedule, SensorNoise, simulate_log

    base = simulate_log(
        PayloadTruth(12.0, np.array([0.1, 0.05, -0.2])),
        PoseSchedule(n_poses=21, dwell_s=30.0, move_s=10.0),
        SensorNoise(nan_rate=0.001),
        seed=0,
    ).samples
    block = np.hstack(
        [base.t_s[:, None], base.force_n, base.torque_nm, base.quat_world_sensor_wxyz]
    )
    period = float(base.t_s[-1] + 0.01)
    with open(path, "w") as fh:
        fh.write(",".join(LOG_COLUMNS) + "\n")
        written, k = 0, 0
        while written < rows:
            part = block[: rows - written].copy()
            part[:, 0] += k * period
            np.savetxt(fh, part, delimiter=",", fmt="%.9g")
            written += part.shape[0]
            k += 1


def measure(mode: str, path: Path) -> dict:
    out = subprocess.run(
        [sys.executable, "-c", _CHILD, mode, str(path)], capture_output=True, text=True, check=True
    )
    return json.loads(out.stdout)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=1_000_000)
    parser.add_argument(
        "--estimate", action="store_true", help="also time heftkit estimate end to end"
    )
    parser.add_argument(
        "--in-memory", action="store_true", help="also time read_wrench_log + fit (whole log)"
    )
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "long_log.csv"
        write_log(path, args.rows)
        size_mb = path.stat().st_size / 1e6
        modes = [("read", "read_wrench_log (chunked)"), ("stream", "iter_wrench_log (streaming)")]
        if args.estimate:
            modes.append(("estimate", "heftkit estimate (streamed, fit_chunks)"))
        if args.in_memory:
            modes.append(("memory", "read_wrench_log + JointPayloadEstimator.fit"))
        rows = []
        for mode, label in modes:
            r = measure(mode, path)
            rows.append(
                [label, f"{r['rows']:,}", f"{size_mb:.0f}", f"{r['peak_mb']:.0f}", f"{r['s']:.1f}"]
            )
    report(
        f"Reading and estimating a {args.rows:,}-row LOG.csv (target: ≤ 300 MB peak, ≤ 10 s)",
        ["what", "rows", "file MB", "peak RSS MB", "time s"],
        rows,
        args.out,
    )


if __name__ == "__main__":
    main()
