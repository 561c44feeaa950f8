"""Where trials run: any :class:`concurrent.futures.Executor`.

The sweep only calls ``submit`` and waits on the futures, so a local process pool
(:func:`make_executor`, the default on the machine's cores), the in-process
:class:`SerialExecutor` (``--jobs 1``: debuggable, no pickling) and a cluster's executor
(e.g. ``dask.distributed.Client(...).get_executor()``) are interchangeable.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from typing import ParamSpec, TypeVar

from heftkit.errors import ConfigError

__all__ = ["DEFAULT_JOBS", "SerialExecutor", "default_jobs", "make_executor"]

P = ParamSpec("P")
T = TypeVar("T")

#: Largest default worker count (the project's machines have 2 cores).
DEFAULT_JOBS = 2


def default_jobs() -> int:
    """Worker processes by default: the machine's cores, at most :data:`DEFAULT_JOBS`."""
    return max(1, min(DEFAULT_JOBS, os.cpu_count() or 1))


class SerialExecutor(Executor):
    """Runs each submitted call at once, in this process; the future is done on return."""

    def submit(self, fn: Callable[P, T], /, *args: P.args, **kwargs: P.kwargs) -> Future[T]:
        future: Future[T] = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as exc:  # KeyboardInterrupt and SystemExit propagate
            future.set_exception(exc)
        return future


def _limit_threads() -> None:
    """Worker initialiser: one BLAS thread per worker process (the pool uses the cores)."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)


def _ready() -> bool:
    return True


def make_executor(jobs: int) -> Executor:
    """A serial executor for ``jobs == 1``, else a pool of ``jobs`` worker processes.

    The pool's workers are started before this returns, so no process is forked later
    while other threads (a progress bar's) hold locks.

    Raises
    ------
    ConfigError
        ``jobs`` < 1.
    """
    if jobs < 1:
        raise ConfigError(f"--jobs must be >= 1, got {jobs}")
    if jobs == 1:
        return SerialExecutor()
    pool = ProcessPoolExecutor(max_workers=jobs, initializer=_limit_threads)
    pool.submit(_ready).result()
    return pool
