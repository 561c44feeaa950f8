"""One BLAS thread for the small, latency-bound products of the incremental updates.

A rank-k update is a handful of (k × n)·(n × n) products; on two shared cores OpenBLAS's
worker threads cost more in wake-up and spin-wait than they save (measured: 60 ms instead of
2 ms for one contact when the other core is busy). threadpoolctl (the well-kept library for
this) caps the pool for the duration of the update only; the large cold queries keep all
threads.
"""

from __future__ import annotations

from contextlib import AbstractContextManager
from typing import Any

__all__ = ["single_blas_thread"]

_controller: Any = None


def single_blas_thread() -> AbstractContextManager[Any]:
    """Context manager limiting BLAS to one thread (about 10 µs to enter and leave)."""
    global _controller
    if _controller is None:
        from threadpoolctl import ThreadpoolController

        _controller = ThreadpoolController()
    cm: AbstractContextManager[Any] = _controller.limit(limits=1, user_api="blas")
    return cm
