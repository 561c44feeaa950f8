"""Adding contacts in one compiled call: input checks, the contacts' training rows, their
kernel rows, the factor append and its pivot checks (numba, single-threaded, GIL-free, cached
to disk).

:meth:`heftkit.shape.GPIS.add_contacts` spent more time in Python around the compiled factor
append than in the append itself (the shape checks, the row build, the covariance rows and the
bookkeeping, each a few numpy calls on 1×3 inputs, docs/benchmarks-gpis.md). This loop does
all of it in one call and changes no number: it calls the very compiled functions the general
path calls (:func:`.contacts.contact_points`, :func:`.fills.kernel_new_rows`,
:func:`.factor_loops.append_rows`), and its checks and the normalisation are written as
numpy evaluates them (``sqrt((x0² + x1²) + x2²)``, no fast-math flags in this module).

It refuses rather than decides: any input it would reject (non-finite, a normal off unit
length, a contact outside the domain, a lost pivot) returns a nonzero status before anything
is committed, and the caller then runs the general path, which raises the named error with its
usual message (or, at a rounding tie, accepts the input as before).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from heftkit.shape._engine.contacts import contact_points
from heftkit.shape._engine.factor_loops import append_rows, new_rows_solve
from heftkit.shape._engine.fills import kernel_new_rows

__all__ = ["ADD_BAD_INPUT", "ADD_BAD_PIVOT", "ADD_OK", "append_contacts"]

#: :func:`append_contacts` wrote the rows (the caller commits them).
ADD_OK = 0
#: An input the general path must judge (non-finite, off unit length, outside the domain).
ADD_BAD_INPUT = 1
#: The factor lost positive definiteness or accuracy (the general path raises).
ADD_BAD_PIVOT = 2


@njit(cache=True, nogil=True)
def _checked_inputs(  # pragma: no cover - compiled
    x: NDArray[np.float64],
    nrm: NDArray[np.float64],
    center: NDArray[np.float64],
    radius_max: float,
    unit_tol: float,
    xc_out: NDArray[np.float64],
    nrm_out: NDArray[np.float64],
) -> bool:
    """Finite points and normals, normals of length 1 ± ``unit_tol``, every point within
    ``radius_max`` of ``center``; writes the centred points and the unit normals (k, 3).
    The arithmetic is numpy's (``as_unit_vectors``, ``Domain.check``), term by term."""
    for i in range(x.shape[0]):
        for d in range(3):
            if not (np.isfinite(x[i, d]) and np.isfinite(nrm[i, d])):
                return False
        n0, n1, n2 = nrm[i, 0], nrm[i, 1], nrm[i, 2]
        length = np.sqrt((n0 * n0 + n1 * n1) + n2 * n2)
        if not abs(length - 1.0) <= unit_tol:
            return False
        c0, c1, c2 = x[i, 0] - center[0], x[i, 1] - center[1], x[i, 2] - center[2]
        if np.sqrt((c0 * c0 + c1 * c1) + c2 * c2) > radius_max:
            return False
        xc_out[i, 0], xc_out[i, 1], xc_out[i, 2] = c0, c1, c2
        nrm_out[i, 0], nrm_out[i, 1], nrm_out[i, 2] = n0 / length, n1 / length, n2 / length
    return True


@njit(cache=True, nogil=True)
def append_contacts(  # pragma: no cover - compiled
    x: NDArray[np.float64],
    nrm: NDArray[np.float64],
    center: NDArray[np.float64],
    radius_max: float,
    unit_tol: float,
    shape: tuple[float, float, bool],
    params: tuple[float, ...],
    rows: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int8]],
    pivots: tuple[float, float, float],
    store: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.int8]],
    contact_buf: NDArray[np.intp],
    n: int,
    first_contact: int,
    L: NDArray[np.float64],
    Li: NDArray[np.float64],
    z: NDArray[np.float64],
    xc_out: NDArray[np.float64],
    nrm_out: NDArray[np.float64],
    z_out: NDArray[np.float64],
) -> int:
    """Append the training rows of k contacts to the store and to the factor.

    Parameters
    ----------
    x, nrm : ndarray, shape (k, 3)
        Contact points (input frame, m) and their outward normals (length 1 ± ``unit_tol``).
    center : ndarray, shape (3,)
        Centre of the domain ball (the centred frame's origin), m.
    radius_max : float
        Domain radius with its slack, m.
    unit_tol : float
        Tolerance on the normals' length.
    shape : tuple
        ``(ε, ε_t, tangent_points)``: normal offset, tangent offset (m), tangent rows or not.
    params : tuple
        The kernel's parameters (``ThinPlateKernel.params``).
    rows : tuple
        Per-contact templates of the r rows: targets (r,), noise variances (r,), kinds (r,).
    pivots : tuple
        ``(jitter, pivot_tolerance, rounding_floor)`` of the model and its factor.
    store : tuple
        The training buffers ``(X (cap, 3), y (cap,), noise (cap,), kind (cap,))``, with room
        for ``n + k r`` rows; ``contact_buf`` (cap,) the contact index per row.
    n : int
        Rows in the model (and in the factor).
    first_contact : int
        Index of the first new contact.
    L, Li : ndarray, shape (cap, cap)
        The factor's buffers (C order) with room for ``n + k r`` rows.
    z : ndarray, shape (n,)
        ``L⁻¹ (y − m(X))`` of the current rows.
    xc_out, nrm_out : ndarray, shape (k, 3)
        Receive the centred points and the unit normals.
    z_out : ndarray, shape (k r,) or (0,)
        Receives the new entries of z for the zero prior mean (targets as they are,
        :func:`.factor_loops.new_rows_solve`); pass an empty array for another prior (the
        caller subtracts it and solves).

    Returns
    -------
    int
        :data:`ADD_OK` (rows written past n; the caller commits them), or
        :data:`ADD_BAD_INPUT` / :data:`ADD_BAD_PIVOT` (nothing to commit).
    """
    if not _checked_inputs(x, nrm, center, radius_max, unit_tol, xc_out, nrm_out):
        return ADD_BAD_INPUT
    eps, et, tangent = shape
    y_t, noise_t, kind_t = rows
    jitter, pivot_tol, floor0 = pivots
    Xbuf, ybuf, noise_buf, kind_buf = store
    k = x.shape[0]
    r = y_t.shape[0]
    m = k * r
    X_new = contact_points(xc_out, nrm_out, eps, et, tangent)
    diag = np.empty(m)
    for i in range(k):
        for j in range(r):
            diag[i * r + j] = noise_t[j] + jitter
    K12, K22 = kernel_new_rows(Xbuf[:n], X_new, params, diag)
    if append_rows(L, Li, n, K12, K22) >= 0:
        return ADD_BAD_PIVOT
    for a in range(m):
        p = L[n + a, n + a]
        if not p * p >= max(pivot_tol * diag[a], floor0):  # also NaN
            return ADD_BAD_PIVOT
    for i in range(k):
        for j in range(r):
            a = n + i * r + j
            Xbuf[a, 0], Xbuf[a, 1], Xbuf[a, 2] = (
                X_new[i * r + j, 0],
                X_new[i * r + j, 1],
                X_new[i * r + j, 2],
            )
            ybuf[a] = y_t[j]
            noise_buf[a] = noise_t[j]
            kind_buf[a] = kind_t[j]
            contact_buf[a] = first_contact + i
    if z_out.shape[0]:
        z_out[:] = new_rows_solve(L, Li, n, z, ybuf[n : n + m])
    return ADD_OK
