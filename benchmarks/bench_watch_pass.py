"""The pass over V of a watched-set update, relative to a plain read of V (issue 3).

At n = 500 cached rows, k = 6 new rows and 10,000 query points, times in one interleaved
loop whose order rotates every round (so no variant always follows the same one):

* ``read``: a two-thread sum over ``V[:n]`` (40 MB), split by rows over
  :func:`~heftkit.shape._engine.parallel.run_blocks` -- the memory floor of the pass,
  measured with the same threading as the pass;
* ``pass``: :func:`~heftkit.shape._engine.watch.watch_extend` over column blocks on the same
  two threads, blocked as :meth:`~heftkit.shape._model.cache.QueryCache.extend` does (the
  kernel alone);
* ``pass, 512 tiles``: the same kernel blocked as before 16 Dec (blocks of whole 512-column
  tiles), for an A/B in the same loop;
* ``extend``: the whole :meth:`~heftkit.shape._model.cache.QueryCache.extend` (kernel plus the
  k × k inverse, the argument copies and the thread hand-off);
* ``pass after prange``: the pass timed right after a numba ``prange`` read of V. numba's
  OpenMP workers spin for a while after a parallel region and take a core from the pass's
  helper thread, so a ``prange`` reference makes the pass look slower than it is (this is
  shown, not used as the reference).

Also, single-threaded: the kernel on a 256-column V that stays in L2 (compute alone, scaled to
the work of 10,000 columns) and on the full V (compute plus memory).

The host is shared and noisy; compare the ratios, which are taken within one loop, and run it
two or three times. Tests never time anything; this script only prints.

Run:  .venv/bin/python benchmarks/bench_watch_pass.py [--rounds 60]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np
from numba import njit, prange
from numpy.typing import NDArray

from heftkit.shape import ThinPlateKernel, _engine
from heftkit.shape._engine import WATCH_ALIGN, WATCH_TILE
from heftkit.shape._model.cache import BLOCKS_PER_THREAD, QueryCache

N_ROWS = 500
N_NEW = 6
N_QUERY = 10_000
HOT_QUERY = 256  # columns of the in-L2 compute-only run (500 × 256 × 8 B = 1 MB)
RANGE_M = 0.6
CAPACITY = 1024
OLD_TILE = 512  # the tile width before 16 Dec


@njit(fastmath=True, nogil=True, cache=True)
def _row_sum(V: NDArray[np.float64], i0: int, i1: int) -> float:  # pragma: no cover
    s = 0.0
    for i in range(i0, i1):
        t = 0.0
        for j in range(V.shape[1]):
            t += V[i, j]
        s += t
    return s


@njit(fastmath=True, parallel=True, cache=True)
def _prange_sum(V: NDArray[np.float64], n: int) -> float:  # pragma: no cover
    s = 0.0
    for i in prange(n):
        t = 0.0
        for j in range(V.shape[1]):
            t += V[i, j]
        s += t
    return s


class Problem:
    """Random V, new rows and factor rows of the benchmark size (seeded)."""

    def __init__(self, q: int, seed: int = 0) -> None:
        rng = np.random.default_rng(seed)
        self.q = q
        self.V = np.zeros((CAPACITY, q))
        self.V[:N_ROWS] = rng.standard_normal((N_ROWS, q))
        self.Q = rng.uniform(-0.2, 0.2, (q, 3))
        self.Qt = np.ascontiguousarray(self.Q.T)
        self.X = rng.uniform(-0.2, 0.2, (N_NEW, 3))
        self.L21 = rng.standard_normal((N_NEW, N_ROWS)) * 0.01
        self.L22 = np.tril(rng.standard_normal((N_NEW, N_NEW))) * 0.1 + 3.0 * np.eye(N_NEW)
        self.z = rng.standard_normal(N_NEW)
        self.mean = np.zeros(q)
        self.sumsq = np.zeros(q)

    def kernel(self, j0: int, j1: int, tile: int = WATCH_TILE) -> None:
        """The fused pass over columns ``j0:j1`` in tiles of at most ``tile`` columns."""
        _engine.watch_extend(
            self.Qt, self.X, (RANGE_M,), self.L21, self.L22, self.z, self.V, N_ROWS,
            self.mean, self.sumsq, j0, j1, tile,
        )  # fmt: skip


def _timed(fn: Callable[[], object]) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=60, help="interleaved rounds (60)")
    args = ap.parse_args()

    p = Problem(N_QUERY)
    n_threads = _engine.usable_cores()
    n_blocks = BLOCKS_PER_THREAD * n_threads

    def read() -> None:
        _engine.run_blocks(lambda a, b: _row_sum(p.V, a, b), N_ROWS, n_blocks, n_threads)

    def pass_() -> None:
        def block(u0: int, u1: int) -> None:
            p.kernel(u0 * WATCH_ALIGN, min(u1 * WATCH_ALIGN, N_QUERY))

        _engine.run_blocks(block, -(-N_QUERY // WATCH_ALIGN), n_blocks, n_threads)

    def pass_512() -> None:
        def block(t0: int, t1: int) -> None:
            p.kernel(t0 * OLD_TILE, min(t1 * OLD_TILE, N_QUERY), OLD_TILE)

        _engine.run_blocks(block, -(-N_QUERY // OLD_TILE), n_blocks, n_threads)

    cache = QueryCache(p.Q, p.V[:N_ROWS], np.zeros(N_QUERY), 1.0)
    cache._V = p.V  # the same buffer as the other variants (no cache-residency difference)
    kern = ThinPlateKernel(R=RANGE_M)

    def extend() -> None:
        cache.extend(kern, p.X, p.L21, p.L22, p.z, n_threads)
        cache.n = N_ROWS  # the same n every round (rows n:n+k are overwritten)

    def after_prange() -> float:
        _prange_sum(p.V, N_ROWS)
        return _timed(pass_)

    variants: dict[str, Callable[[], float]] = {
        "read": lambda: _timed(read),
        "pass": lambda: _timed(pass_),
        "pass, 512 tiles": lambda: _timed(pass_512),
        "extend": lambda: _timed(extend),
        "pass after prange": after_prange,
    }
    for v in variants.values():  # compile / warm
        v()
    times: dict[str, list[float]] = {k: [] for k in variants}
    names = list(variants)
    for r in range(args.rounds):
        for name in names[r % len(names) :] + names[: r % len(names)]:
            times[name].append(variants[name]())

    hot = Problem(HOT_QUERY)
    reps = N_QUERY // HOT_QUERY
    single: dict[str, list[float]] = {"compute only (in L2)": [], "compute + memory": []}
    for _ in range(max(5, args.rounds // 4)):
        single["compute only (in L2)"].append(
            _timed(lambda: [hot.kernel(0, HOT_QUERY) for _ in range(reps)]) * N_QUERY / (reps * HOT_QUERY)
        )  # fmt: skip
        single["compute + memory"].append(_timed(lambda: p.kernel(0, N_QUERY)))

    ref_med = float(np.median(times["read"]))
    ref_best = min(times["read"])
    print(f"n = {N_ROWS}, k = {N_NEW}, q = {N_QUERY}, tile <= {WATCH_TILE}, {n_blocks} blocks on "
          f"{n_threads} cores, {args.rounds} rotated rounds")  # fmt: skip
    print(f"{'':22s} {'median ms':>10s} {'best ms':>8s} {'/read med':>10s} {'/read best':>11s}")
    for name, ts in times.items():
        med, best = float(np.median(ts)), min(ts)
        print(f"{name:22s} {1e3 * med:10.2f} {1e3 * best:8.2f} {med / ref_med:10.2f} "
              f"{best / ref_best:11.2f}")  # fmt: skip
    print("single thread, kernel over all 10,000 columns:")
    for name, ts in single.items():
        print(f"  {name:20s} {1e3 * float(np.median(ts)):10.2f} {1e3 * min(ts):8.2f}")


if __name__ == "__main__":
    main()
