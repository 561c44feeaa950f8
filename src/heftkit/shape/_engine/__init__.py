"""The engine room of the GPIS: the compiled loops, BLAS without the GIL and the threads.

Everything here exists for speed; the model (:mod:`heftkit.shape._model`) says *what* is
computed, in numpy terms, and calls these functions for the hot paths. Nothing in this package
changes a result beyond rounding; the tests compare each path with a plain numpy reference.

* :mod:`.thin_plate` -- the kernel formula, compiled once and inlined into every loop;
* :mod:`.fills` -- kernel blocks, new rows' covariances, mean and gradient loops;
* :mod:`.contacts` -- the training inputs of contacts (normal and tangent points);
* :mod:`.add_contacts` -- adding contacts in one call (checks, rows, factor append);
* :mod:`.factor_loops` -- the Cholesky row append and its forward substitution;
* :mod:`.watch` -- the watched-set update, one fused pass over V;
* :mod:`.query` -- cold queries in chunks (fill, GIL-free ``trmm``, sums of squares);
* :mod:`.blas` -- ``dtrmm`` through ctypes, so chunks can run on two threads;
* :mod:`.parallel` -- the one threading layer (BLAS capped at one thread, ``run_blocks``).

The package loads lazily (PEP 562): ``from heftkit.shape import _engine`` costs nothing, and
the first use of a name (``_engine.watch_extend(...)``) imports the submodule that holds it
(numba, on first use only), so ``import heftkit.shape`` never loads numba. This is the only
way the rest of :mod:`heftkit.shape` reaches the engine.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from heftkit.shape._engine.add_contacts import ADD_OK, append_contacts
    from heftkit.shape._engine.blas import trmm_left_lower, trmm_lower_rows
    from heftkit.shape._engine.contacts import contact_points
    from heftkit.shape._engine.factor_loops import append_rows, lower_inverse, new_rows_solve
    from heftkit.shape._engine.fills import (
        kernel_fill,
        kernel_mean,
        kernel_mean_grad,
        kernel_new_rows,
        row_sumsq,
    )
    from heftkit.shape._engine.parallel import (
        run_blocks,
        single_blas_thread,
        thread_count,
        usable_cores,
    )
    from heftkit.shape._engine.query import ChunkPlan, mean_grad, mean_var, solve_columns
    from heftkit.shape._engine.watch import WATCH_ALIGN, WATCH_GROUP, WATCH_TILE, watch_extend

_HOMES = {
    "ADD_OK": "add_contacts",
    "append_contacts": "add_contacts",
    "trmm_left_lower": "blas",
    "trmm_lower_rows": "blas",
    "contact_points": "contacts",
    "append_rows": "factor_loops",
    "lower_inverse": "factor_loops",
    "new_rows_solve": "factor_loops",
    "kernel_fill": "fills",
    "kernel_mean": "fills",
    "kernel_mean_grad": "fills",
    "kernel_new_rows": "fills",
    "row_sumsq": "fills",
    "run_blocks": "parallel",
    "single_blas_thread": "parallel",
    "thread_count": "parallel",
    "usable_cores": "parallel",
    "ChunkPlan": "query",
    "mean_grad": "query",
    "mean_var": "query",
    "solve_columns": "query",
    "WATCH_ALIGN": "watch",
    "WATCH_GROUP": "watch",
    "WATCH_TILE": "watch",
    "watch_extend": "watch",
}

__all__ = [
    "ADD_OK",
    "WATCH_ALIGN",
    "WATCH_GROUP",
    "WATCH_TILE",
    "ChunkPlan",
    "append_contacts",
    "append_rows",
    "contact_points",
    "kernel_fill",
    "kernel_mean",
    "kernel_mean_grad",
    "kernel_new_rows",
    "lower_inverse",
    "mean_grad",
    "mean_var",
    "new_rows_solve",
    "row_sumsq",
    "run_blocks",
    "single_blas_thread",
    "solve_columns",
    "thread_count",
    "trmm_left_lower",
    "trmm_lower_rows",
    "usable_cores",
    "watch_extend",
]


def __getattr__(name: str) -> Any:
    """Import the submodule holding ``name`` on first use and keep the name here."""
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{home}"), name)
    globals()[name] = value  # later look-ups are plain module attributes
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOMES))
