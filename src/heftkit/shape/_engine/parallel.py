"""The one threading layer of the GPIS hot paths: BLAS capped at one thread, plus blocks of
work shared between the calling thread and a pool of idle-waiting helper threads.

On a few shared cores, OpenBLAS's (or any OpenMP) worker threads cost more in wake-up and
spin-wait than they save when another process holds the other core (the measurements are in
docs/benchmarks-gpis.md). The hot paths therefore run BLAS on one thread (threadpoolctl caps
the pool for the duration of a call only) and split the work themselves: :func:`run_blocks`
hands consecutive blocks to the caller and the helpers, which take the next block from a
shared counter. A helper that is not scheduled (the other core busy) simply takes fewer
blocks and the caller does the rest, so a loaded machine costs about the single-thread time,
never a spin-wait stall; the helpers block on a queue between calls (no CPU while idle).

How many threads is the caller's choice, passed in (``GPISConfig.n_threads``, resolved by
:func:`thread_count`); with one thread everything runs inline.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from contextlib import AbstractContextManager
from typing import Any

__all__ = ["run_blocks", "single_blas_thread", "thread_count", "usable_cores"]

_controller: Any = None
_pool: ThreadPoolExecutor | None = None
_pool_size = 0
_pool_lock = threading.Lock()


def single_blas_thread() -> AbstractContextManager[Any]:
    """Context manager limiting BLAS to one thread (about 10 µs to enter and leave)."""
    global _controller
    if _controller is None:
        from threadpoolctl import ThreadpoolController

        _controller = ThreadpoolController()
    cm: AbstractContextManager[Any] = _controller.limit(limits=1, user_api="blas")
    return cm


def usable_cores() -> int:
    """CPU cores this process may run on (its affinity mask where the OS has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - macOS / Windows
        return max(1, os.cpu_count() or 1)


def thread_count(n_threads: int | None) -> int:
    """Threads a hot path runs on: ``n_threads``, or :func:`usable_cores` when None."""
    return usable_cores() if n_threads is None else max(1, int(n_threads))


def _helpers(n_threads: int) -> ThreadPoolExecutor:
    global _pool, _pool_size
    with _pool_lock:
        if _pool is None or _pool_size < n_threads:
            _pool = ThreadPoolExecutor(max_workers=n_threads, thread_name_prefix="heftkit")
            _pool_size = n_threads
        return _pool


def run_blocks(fn: Callable[[int, int], None], n_items: int, n_blocks: int, n_threads: int) -> None:
    """Call ``fn(start, stop)`` on ``n_blocks`` consecutive blocks covering ``range(n_items)``.

    The blocks run on the calling thread and on up to ``n_threads − 1`` helper threads;
    ``fn`` must release the GIL for this to gain anything (numba ``nogil`` kernels, BLAS) and
    must write disjoint outputs per block. BLAS is capped at one thread for the duration by
    the caller's :func:`single_blas_thread` (the cap is process-wide). Exceptions from any
    block are re-raised after every block has finished.

    Parameters
    ----------
    fn : callable
        ``fn(start, stop)`` for one block of items.
    n_items : int
        Number of items (query rows or columns) to cover.
    n_blocks : int
        Number of blocks; more blocks than threads let an unscheduled helper take fewer.
    n_threads : int
        Threads in all, the caller's included (>= 1; at most ``n_blocks`` are used).
    """
    n_blocks = max(1, min(n_blocks, n_items))
    edges = [n_items * b // n_blocks for b in range(n_blocks + 1)]
    n_threads = max(1, min(n_threads, n_blocks))
    if n_threads == 1:
        for b in range(n_blocks):
            fn(edges[b], edges[b + 1])
        return
    lock = threading.Lock()
    nxt = [0]

    def worker() -> None:
        while True:
            with lock:
                b = nxt[0]
                nxt[0] = b + 1
            if b >= n_blocks:
                return
            fn(edges[b], edges[b + 1])

    pool = _helpers(n_threads - 1)
    futures: list[Future[None]] = [pool.submit(worker) for _ in range(n_threads - 1)]
    try:
        worker()
    except BaseException:
        with lock:
            nxt[0] = n_blocks  # the helpers stop after their current block
        raise
    finally:
        for f in futures:
            f.result()
