"""``dtrmm`` and ``dgemv`` without the GIL, so query chunks can run on two Python threads.

scipy's ``scipy.linalg.blas.dtrmm`` (f2py) holds the GIL for the whole product, which would
serialise the chunks of :mod:`.query`. The same routines are exported, GIL-free, by
``scipy.linalg.cython_blas`` (scipy's public Cython BLAS API). :func:`trmm_left_lower` calls
``dtrmm`` through a ctypes ``CFUNCTYPE``, which releases the GIL for the call;
:func:`blas_pointers` hands both routines, as ctypes function objects with ``void *``
arguments, to compiled loops, which call them with no Python in between (numba passes a
ctypes function argument by address, so the loops still cache to disk).
"""

from __future__ import annotations

import ctypes
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

__all__ = ["BlasPointers", "blas_pointers", "trmm_left_lower", "trmm_lower_rows"]

_c_int_p = ctypes.POINTER(ctypes.c_int)
_c_dbl_p = ctypes.POINTER(ctypes.c_double)
_c_char_p = ctypes.c_char_p
_PROTO = ctypes.CFUNCTYPE(
    None,
    _c_char_p,  # side
    _c_char_p,  # uplo
    _c_char_p,  # transa
    _c_char_p,  # diag
    _c_int_p,  # m
    _c_int_p,  # n
    _c_dbl_p,  # alpha
    ctypes.c_void_p,  # a
    _c_int_p,  # lda
    ctypes.c_void_p,  # b
    _c_int_p,  # ldb
)
_dtrmm: Any = None
#: Eleven ``void *`` arguments: how :func:`blas_pointers` types ``dtrmm`` and ``dgemv``.
_VOID_PROTO = ctypes.CFUNCTYPE(None, *([ctypes.c_void_p] * 11))
_pointers: BlasPointers | None = None


class BlasPointers(NamedTuple):
    """scipy's ``dtrmm`` and ``dgemv`` (Fortran BLAS: every argument by address) as ctypes
    function objects taking eleven ``void *``, for compiled code to call without the GIL."""

    dtrmm: Any
    """``dtrmm(side, uplo, transa, diag, m, n, alpha, a, lda, b, ldb)``."""
    dgemv: Any
    """``dgemv(trans, m, n, alpha, a, lda, x, incx, beta, y, incy)``."""


def blas_pointers() -> BlasPointers:
    """scipy's ``dtrmm`` and ``dgemv`` for compiled loops (looked up once per process)."""
    global _pointers
    if _pointers is None:
        from numba.extending import get_cython_function_address

        def fn(name: str) -> Any:
            return _VOID_PROTO(get_cython_function_address("scipy.linalg.cython_blas", name))

        _pointers = BlasPointers(fn("dtrmm"), fn("dgemv"))
    return _pointers


def _load() -> Any:
    global _dtrmm
    if _dtrmm is None:
        from numba.extending import get_cython_function_address

        _dtrmm = _PROTO(get_cython_function_address("scipy.linalg.cython_blas", "dtrmm"))
    return _dtrmm


def trmm_left_lower(A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.float64]:
    """``B ← A B`` in place for lower-triangular A, without holding the GIL.

    Parameters
    ----------
    A : ndarray, shape (m, m)
        Lower triangular (the upper triangle is not read), float64, Fortran order.
    B : ndarray, shape (m, c)
        float64, Fortran order; overwritten.

    Returns
    -------
    ndarray, shape (m, c)
        ``B`` itself.
    """
    m, c = B.shape
    if not (A.flags.f_contiguous and B.flags.f_contiguous):
        raise ValueError("trmm_left_lower needs Fortran-ordered arrays")
    if A.dtype != np.float64 or B.dtype != np.float64 or A.shape != (m, m):
        raise ValueError(f"trmm_left_lower: bad operands {A.shape} {A.dtype}, {B.shape} {B.dtype}")
    if m == 0 or c == 0:
        return B
    mm, cc, ld = ctypes.c_int(m), ctypes.c_int(c), ctypes.c_int(m)
    one = ctypes.c_double(1.0)
    _load()(b"L", b"L", b"N", b"N", mm, cc, one, A.ctypes.data, ld, B.ctypes.data, ld)
    return B


def trmm_lower_rows(Li: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.float64]:
    """``B ← Li B`` in place for lower-triangular ``Li`` stored by rows, without the GIL.

    To Fortran BLAS a row-major ``Li`` (contiguous rows, any row stride, e.g. a view into
    the factor's buffer) is the upper-triangular ``Liᵀ`` with ``lda`` = the row stride, so
    this is ``dtrmm('L', 'U', 'T', 'N')`` on it: no copy of ``Li``, and the same results to
    the bit as :func:`trmm_left_lower` on a Fortran copy (tests/shape/test_gpis_query.py).

    Parameters
    ----------
    Li : ndarray, shape (m, m)
        Lower triangular (the upper triangle is not read), float64, unit column stride.
    B : ndarray, shape (m, c)
        float64, Fortran order; overwritten.

    Returns
    -------
    ndarray, shape (m, c)
        ``B`` itself.
    """
    m, c = B.shape
    if Li.dtype != np.float64 or Li.shape != (m, m) or Li.strides[1] != Li.itemsize:
        raise ValueError(f"trmm_lower_rows: L⁻¹ needs contiguous float64 rows, got {Li.strides}")
    if B.dtype != np.float64 or not B.flags.f_contiguous:
        raise ValueError(f"trmm_lower_rows: B must be Fortran-ordered float64, got {B.dtype}")
    if m == 0 or c == 0:
        return B
    mm, cc = ctypes.c_int(m), ctypes.c_int(c)
    lda = ctypes.c_int(Li.strides[0] // Li.itemsize)
    one = ctypes.c_double(1.0)
    _load()(b"L", b"U", b"T", b"N", mm, cc, one, Li.ctypes.data, lda, B.ctypes.data, mm)
    return B
