"""LOG.csv: the wrist F/T log format of ``heftkit estimate``.

Header row; columns ``t,fx,fy,fz,tx,ty,tz,qw,qx,qy,qz`` (any order; other columns are
ignored). ``t`` in s; ``f``, ``τ``: the wrench the payload exerts on the sensor, sensor
frame, N and N·m; ``q``: the sensor's orientation in the world, unit quaternion (w, x, y, z).
Empty cells and ``nan`` mark a dropped value (the row is skipped and counted); any other
text that is not a number is an error.
"""

from __future__ import annotations

import csv
import io
import os

import numpy as np

from heftkit.errors import DataFormatError, HeftkitError
from heftkit.estimation import WrenchSamples
from heftkit.io.atomic import atomic_write_text

__all__ = ["LOG_COLUMNS", "read_wrench_log", "write_wrench_log"]

#: Required columns of LOG.csv, in the order the writer uses.
LOG_COLUMNS: tuple[str, ...] = ("t", "fx", "fy", "fz", "tx", "ty", "tz", "qw", "qx", "qy", "qz")

_MISSING = {"", "nan", "NaN", "NAN", "na", "NA"}


def read_wrench_log(path: str | os.PathLike[str]) -> WrenchSamples:
    """Read LOG.csv into :class:`WrenchSamples`.

    Raises
    ------
    DataFormatError
        Empty file, missing columns, a non-numeric cell (row and column named), or
        quaternions that are finite but not unit norm.
    """
    with open(path, encoding="utf-8", newline="") as fh:
        text = fh.read()
    if not text.strip():
        raise DataFormatError(f"{path}: file is empty")
    reader = csv.reader(io.StringIO(text))
    header = [h.strip() for h in next(reader)]
    missing = [c for c in LOG_COLUMNS if c not in header]
    if missing:
        raise DataFormatError(
            f"{path}: missing column(s) {', '.join(missing)}; required: {','.join(LOG_COLUMNS)}"
        )
    idx = [header.index(c) for c in LOG_COLUMNS]
    rows: list[list[float]] = []
    for line_no, row in enumerate(reader, start=2):
        if not row or all(not cell.strip() for cell in row):
            continue
        values = []
        for col, j in zip(LOG_COLUMNS, idx, strict=True):
            cell = row[j].strip() if j < len(row) else ""
            if cell in _MISSING:
                values.append(float("nan"))
                continue
            try:
                values.append(float(cell))
            except ValueError:
                raise DataFormatError(
                    f"{path}: line {line_no}, column {col}: not a number: {cell[:40]!r}"
                ) from None
        rows.append(values)
    if not rows:
        raise DataFormatError(f"{path}: no data rows after the header")
    data = np.asarray(rows, dtype=float)
    try:
        return WrenchSamples(data[:, 0], data[:, 1:4], data[:, 4:7], data[:, 7:11])
    except HeftkitError as exc:
        raise DataFormatError(f"{path}: {exc}") from None


def write_wrench_log(path: str | os.PathLike[str], samples: WrenchSamples) -> None:
    """Write :class:`WrenchSamples` as LOG.csv, atomically."""
    data = np.hstack(
        [samples.t_s[:, None], samples.force_n, samples.torque_nm, samples.quat_world_sensor_wxyz]
    )
    buf = io.StringIO()
    buf.write(",".join(LOG_COLUMNS) + "\n")
    np.savetxt(buf, data, delimiter=",", fmt="%.9g")
    atomic_write_text(path, buf.getvalue())
