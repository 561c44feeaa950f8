"""Where trials run: any :class:`concurrent.futures.Executor`.

The sweep only calls ``submit`` and waits on the futures, so a local process pool
(:func:`make_executor`, the default on the machine's cores), the in-process
:class:`SerialExecutor` (``--workers 1``: debuggable, no pickling) and a Dask cluster's
executor (:func:`make_dask_executor`: ``dask.distributed.Client(...).get_executor()``, the
optional ``[cluster]`` extra) are interchangeable. No scheduling is done here: Dask places
the trials, reruns those of a lost worker elsewhere, and the runner writes each row as its
future finishes.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import threading
from collections.abc import Callable
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from typing import Any, ParamSpec, TypeVar

from heftkit.errors import ConfigError

__all__ = [
    "CLUSTER_EXTRA_HINT",
    "DEFAULT_JOBS",
    "EXECUTORS",
    "SCHEDULER_TIMEOUT_S",
    "DaskExecutor",
    "SerialExecutor",
    "default_jobs",
    "make_dask_executor",
    "make_executor",
]

P = ParamSpec("P")
T = TypeVar("T")

#: Largest default worker count (the project's machines have 2 cores).
DEFAULT_JOBS = 2
#: ``--executor`` choices: a local process pool, or a Dask cluster.
EXECUTORS: tuple[str, ...] = ("local", "dask")
#: How to get Dask, named in the error when it is missing.
CLUSTER_EXTRA_HINT = 'pip install "heftkit[cluster]"'
#: Seconds to wait for a Dask scheduler to answer before giving up.
SCHEDULER_TIMEOUT_S = 20.0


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
    while other threads (a progress bar's) hold locks; when other threads already run in
    this process, the workers start from a fork server (trial functions must then be
    importable by module name, as the backends' are).

    Raises
    ------
    ConfigError
        ``jobs`` < 1.
    """
    if jobs < 1:
        raise ConfigError(f"--jobs must be >= 1, got {jobs}")
    if jobs == 1:
        return SerialExecutor()
    # Fork is fast and carries the caller's modules, but a fork while other threads run
    # (a Dask client's event loop, a view server, a progress bar) can copy a held lock into
    # the child and hang it: then the workers come from a fork server instead.
    method = "fork" if threading.active_count() == 1 else "forkserver"
    pool = ProcessPoolExecutor(
        max_workers=jobs, initializer=_limit_threads, mp_context=mp.get_context(method)
    )
    pool.submit(_ready).result()
    return pool


class DaskExecutor(Executor):
    """Trials on a Dask cluster, through ``client.get_executor(pure=False)``.

    ``pure=False``: a trial writes files, so Dask must not merge two submissions of it.
    A worker lost mid-trial has its trials rerun on the others by the scheduler (up to
    its ``allowed-failures``); :func:`~heftkit.sweep.runner.execute_trial` replaces the
    half-written event log, so the rerun leaves exactly one.

    Parameters
    ----------
    client
        A connected ``distributed.Client``; closed by :meth:`shutdown`.
    cluster
        A cluster this executor started (a ``LocalCluster``), closed by :meth:`shutdown`;
        None for a cluster someone else runs (``--scheduler``).
    """

    def __init__(self, client: Any, cluster: Any | None = None) -> None:
        self.client = client
        self._cluster = cluster
        self._inner = client.get_executor(pure=False)

    @property
    def n_workers(self) -> int:
        """Workers the scheduler knows now (at least 1)."""
        info = self.client.scheduler_info()
        return max(1, len(info.get("workers", {})))

    def submit(self, fn: Callable[P, T], /, *args: P.args, **kwargs: P.kwargs) -> Future[T]:
        future: Future[T] = self._inner.submit(fn, *args, **kwargs)
        return future

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        """Wait for (or cancel) the submitted trials, then close the client and own cluster."""
        self._inner.shutdown(wait=wait and not cancel_futures)
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None


def make_dask_executor(
    scheduler: str | None = None,
    workers: int | None = None,
    *,
    timeout_s: float = SCHEDULER_TIMEOUT_S,
) -> DaskExecutor:
    """An executor on the Dask scheduler at ``scheduler``, or on a new local cluster.

    Parameters
    ----------
    scheduler
        Address of a running scheduler (``tcp://HOST:PORT``; e.g. one ``dask-jobqueue``
        started on SLURM/PBS). The sweep's output folder must be on a file system the
        workers share (each trial writes its event log there). None starts a
        ``LocalCluster`` of ``workers`` processes, one thread each.
    workers
        Worker processes of the local cluster (default :func:`default_jobs`); must be
        None with ``scheduler`` (the cluster has its own).
    timeout_s
        Seconds to wait for the scheduler at ``scheduler`` (default
        :data:`SCHEDULER_TIMEOUT_S`).

    Raises
    ------
    ConfigError
        Dask is not installed (the message says how to get it), ``workers`` < 1, both
        ``scheduler`` and ``workers`` given, or no scheduler answers at the address.
    """
    import importlib

    try:  # imported by name: Dask is an optional extra, and untyped
        distributed: Any = importlib.import_module("distributed")
    except ImportError:
        raise ConfigError(f"--executor dask needs Dask: {CLUSTER_EXTRA_HINT}") from None
    if workers is not None and workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}")
    if scheduler is not None:
        if workers is not None:
            raise ConfigError(
                f"--workers {workers} is for a local pool or cluster; a scheduler at "
                f"{scheduler} has its own workers"
            )
        try:
            client = distributed.Client(scheduler, timeout=timeout_s)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ConfigError(
                f"--scheduler {scheduler}: no Dask scheduler answered ({exc})"
            ) from None
        executor = DaskExecutor(client)
    else:
        n = default_jobs() if workers is None else workers
        cluster = distributed.LocalCluster(
            n_workers=n, processes=True, threads_per_worker=1, dashboard_address=":0"
        )
        executor = DaskExecutor(distributed.Client(cluster), cluster)
    executor.client.run(_limit_threads)
    return executor
