"""LOG.csv: the wrist F/T log format of ``heftkit estimate``.

Header row; columns ``t,fx,fy,fz,tx,ty,tz,qw,qx,qy,qz`` (any order; other columns are
ignored). ``t`` in s; ``f``, ``τ``: the wrench the payload exerts on the sensor, sensor
frame, N and N·m; ``q``: the sensor's orientation in the world, unit quaternion (w, x, y, z).
Empty cells and ``nan`` mark a dropped value (the row is skipped and counted); any other
text that is not a number, an infinite value, or a value beyond :data:`LOG_LIMITS` is an
error. UTF-8 (with or without a byte-order mark), optionally gzip-compressed.

The file is read in chunks (:func:`iter_wrench_log`), so memory stays bounded however long
the log is; :func:`read_wrench_log` holds only the output (88 bytes a row) and one chunk.
"""

from __future__ import annotations

import io
import os
from collections.abc import Iterator

import numpy as np
from numpy.typing import NDArray

from heftkit.errors import DataFormatError, HeftkitError
from heftkit.estimation import WrenchSamples
from heftkit.io._atomic import atomic_write_text
from heftkit.io._text import CHUNK_BYTES, iter_numeric_chunks, read_numeric_table
from heftkit.spatial import QUATERNION_NORM_TOLERANCE

__all__ = [
    "LOG_COLUMNS",
    "LOG_LIMITS",
    "MAX_ABS_TIME_S",
    "MAX_ABS_WRENCH",
    "iter_wrench_log",
    "read_wrench_log",
    "write_wrench_log",
]

#: Required columns of LOG.csv, in the order the writer uses.
LOG_COLUMNS: tuple[str, ...] = ("t", "fx", "fy", "fz", "tx", "ty", "tz", "qw", "qx", "qy", "qz")
#: Largest |t| accepted, s (about 30,000 years: Unix seconds pass, nanoseconds do not).
MAX_ABS_TIME_S = 1e12
#: Largest |force| (N) or |torque| (N·m) component accepted: far beyond any F/T sensor, and
#: small enough that sums of squares over any log stay finite.
MAX_ABS_WRENCH = 1e9
#: Largest |quaternion component| accepted before the unit-norm check (which is stricter).
_MAX_ABS_QUAT = 2.0
#: Per-column magnitude limits, in the order of :data:`LOG_COLUMNS`.
LOG_LIMITS: tuple[float, ...] = (MAX_ABS_TIME_S,) + (MAX_ABS_WRENCH,) * 6 + (_MAX_ABS_QUAT,) * 4


def _to_samples(path: str | os.PathLike[str], data: NDArray[np.float64]) -> WrenchSamples:
    try:
        return WrenchSamples(data[:, 0], data[:, 1:4], data[:, 4:7], data[:, 7:11])
    except HeftkitError as exc:
        raise DataFormatError(f"{path}: {exc}") from None


def _check_quaternions(path: str | os.PathLike[str], data: NDArray[np.float64], row0: int) -> None:
    q = data[:, 7:11]
    norms = np.sqrt(np.einsum("ij,ij->i", q, q))
    with np.errstate(invalid="ignore"):
        bad = np.abs(norms - 1.0) > QUATERNION_NORM_TOLERANCE
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise DataFormatError(
            f"{path}: data row {row0 + i + 1}: quaternion (qw, qx, qy, qz) has norm "
            f"{norms[i]:.6g}, expected 1 ± {QUATERNION_NORM_TOLERANCE} "
            f"({int(bad.sum())} such rows in this part of the file)"
        )


def read_wrench_log(path: str | os.PathLike[str]) -> WrenchSamples:
    """Read LOG.csv into :class:`WrenchSamples`, in bounded working memory.

    Raises
    ------
    DataFormatError
        Empty, binary, non-UTF-8 or corrupt gzip file; missing columns; a non-numeric,
        infinite or out-of-range cell (line and column named); quaternions that are finite
        but not unit norm.
    """
    table = read_numeric_table(path, LOG_COLUMNS, LOG_LIMITS)
    _check_quaternions(path, table.data, 0)
    return _to_samples(path, table.data)


def iter_wrench_log(
    path: str | os.PathLike[str], *, chunk_bytes: int = CHUNK_BYTES
) -> Iterator[WrenchSamples]:
    """Yield LOG.csv as consecutive :class:`WrenchSamples`, one per ``chunk_bytes`` of file.

    For streaming consumers (e.g. ``JointPayloadEstimator.update`` sample by sample): memory
    is bounded by the chunk size whatever the log's length. Errors as
    :func:`read_wrench_log`, raised when the chunk holding the problem is reached.
    """
    row0 = 0
    for _, block in iter_numeric_chunks(path, LOG_COLUMNS, LOG_LIMITS, chunk_bytes=chunk_bytes):
        if block.shape[0] == 0:
            continue
        _check_quaternions(path, block, row0)
        row0 += block.shape[0]
        yield _to_samples(path, block)


def write_wrench_log(path: str | os.PathLike[str], samples: WrenchSamples) -> None:
    """Write :class:`WrenchSamples` as LOG.csv, atomically."""
    data = np.hstack(
        [samples.t_s[:, None], samples.force_n, samples.torque_nm, samples.quat_world_sensor_wxyz]
    )
    buf = io.StringIO()
    buf.write(",".join(LOG_COLUMNS) + "\n")
    np.savetxt(buf, data, delimiter=",", fmt="%.9g")
    atomic_write_text(path, buf.getvalue())
