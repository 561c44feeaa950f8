"""Numeric CSV tables read in bounded memory, with one-line errors for every bad file.

The shared reader behind LOG.csv and the wrench / pose stream CSVs. A file is read in
chunks of lines, so the working memory is bounded by the chunk size however long the file
is; the result (``n`` rows × the requested columns, float64) is allocated once, after a
first pass that counts the lines.

Accepted: UTF-8 text with or without a byte-order mark, ``\\n`` or ``\\r\\n`` line ends,
gzip-compressed files (read transparently). Rejected with a
:class:`~heftkit.errors.DataFormatError` that names the file, line and column: binary
files, UTF-16 text, text that is not UTF-8 (e.g. Latin-1), a line longer than
:data:`MAX_LINE_BYTES`, a cell that is not a number, an infinite value or one whose
magnitude exceeds the column's limit.
"""

from __future__ import annotations

import csv
import gzip
import os
import warnings
import zlib
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import IO, cast

import numpy as np
from numpy.typing import NDArray

from heftkit.errors import DataFormatError

__all__ = [
    "CHUNK_BYTES",
    "MAX_LINE_BYTES",
    "MISSING_CELLS",
    "NumericTable",
    "iter_numeric_chunks",
    "read_numeric_table",
]

#: Bytes read per chunk (about 40,000 log rows): the working memory is proportional to it.
CHUNK_BYTES = 4 << 20
#: Longest line accepted, bytes (a log row is ~100 bytes; longer means not a CSV log).
MAX_LINE_BYTES = 1 << 20
#: Cells that mark a dropped value (read as NaN).
MISSING_CELLS = frozenset({"", "nan", "NaN", "NAN", "na", "NA"})

_GZIP_MAGIC = b"\x1f\x8b"
_UTF8_BOM = b"\xef\xbb\xbf"
_UTF16_BOMS = (b"\xff\xfe", b"\xfe\xff")
_SNIFF_BYTES = 8192
_COUNT_BLOCK_BYTES = 1 << 20


def _open_binary(path: str | os.PathLike[str]) -> IO[bytes]:
    """Open ``path`` for binary reading, decompressing gzip transparently."""
    fh: IO[bytes] = open(path, "rb")
    try:
        head = fh.read(len(_GZIP_MAGIC))
        fh.seek(0)
    except BaseException:
        fh.close()
        raise
    if head == _GZIP_MAGIC:
        fh.close()
        return cast(IO[bytes], gzip.open(path, "rb"))
    return fh


def _sniff(path: str | os.PathLike[str]) -> None:
    """Reject binary and UTF-16 files before reading them line by line."""
    with _open_binary(path) as fh:
        try:
            head = fh.read(_SNIFF_BYTES)
        except (OSError, EOFError, zlib.error) as exc:
            raise DataFormatError(f"{path}: not a readable gzip file ({exc})") from None
    if head.startswith(_UTF16_BOMS):
        raise DataFormatError(f"{path}: UTF-16 text; save the file as UTF-8")
    if b"\x00" in head:
        raise DataFormatError(f"{path}: binary file (NUL bytes), expected CSV text")


def _count_lines(path: str | os.PathLike[str]) -> int:
    """Upper bound on the number of lines (newlines + 1), read in bounded blocks."""
    n = 1
    with _open_binary(path) as fh:
        try:
            while block := fh.read(_COUNT_BLOCK_BYTES):
                n += block.count(b"\n")
        except (OSError, EOFError, zlib.error) as exc:
            raise DataFormatError(f"{path}: truncated or corrupt gzip file ({exc})") from None
    return n


def _blocks(path: str | os.PathLike[str], fh: IO[bytes], block_bytes: int) -> Iterator[bytes]:
    """The file in blocks of whole lines (each ≥ ``block_bytes`` unless it is the last),
    without the final line end; a UTF-8 byte-order mark at the start is dropped."""
    pending = b""
    first = True
    while True:
        try:
            data = fh.read(block_bytes)
        except (OSError, EOFError, zlib.error) as exc:
            raise DataFormatError(f"{path}: truncated or corrupt gzip file ({exc})") from None
        if first:
            data = data.removeprefix(_UTF8_BOM)
            first = False
        if not data:
            if pending:
                yield pending
            return
        pending += data
        cut = pending.rfind(b"\n")
        if cut < 0:
            if len(pending) > MAX_LINE_BYTES:
                raise DataFormatError(
                    f"{path}: a line is longer than {MAX_LINE_BYTES} bytes; not a CSV log"
                )
            continue
        yield pending[:cut]
        pending = pending[cut + 1 :]


def _decode_block(path: str | os.PathLike[str], blob: bytes, first_line: int) -> list[str]:
    """Decode a block of lines; on a NUL or a byte that is not UTF-8, name its line."""
    nul = blob.find(b"\x00")
    if nul >= 0:
        line_no = first_line + blob.count(b"\n", 0, nul)
        raise DataFormatError(f"{path}: line {line_no}: binary data (NUL bytes), expected text")
    try:
        return blob.replace(b"\r\n", b"\n").decode("utf-8").split("\n")
    except UnicodeDecodeError as exc:
        line_start = blob.rfind(b"\n", 0, exc.start) + 1
        line_no = first_line + blob.count(b"\n", 0, exc.start)
        byte = blob[exc.start : exc.start + 1].hex()
        raise DataFormatError(
            f"{path}: line {line_no}: not UTF-8 text (byte 0x{byte} at column "
            f"{exc.start - line_start + 1}); save the file as UTF-8"
        ) from None


@dataclass(frozen=True)
class NumericTable:
    """Rows of a numeric CSV, the requested columns in the requested order."""

    data: NDArray[np.float64]
    """Values (n, k); NaN where a cell marked a dropped value."""
    header: tuple[str, ...]
    """Every column name of the file, in file order."""


def _parse_header(
    path: str | os.PathLike[str], text: str, columns: Sequence[str]
) -> tuple[tuple[str, ...], list[int]]:
    try:
        header = tuple(h.strip() for h in next(csv.reader([text])))
    except csv.Error as exc:
        raise DataFormatError(
            f"{path}: header line: {exc} (carriage returns as line ends?)"
        ) from None
    missing = [c for c in columns if c not in header]
    if missing:
        raise DataFormatError(
            f"{path}: missing column(s) {', '.join(missing)}; required: {','.join(columns)};"
            f" found: {','.join(header)[:200]}"
        )
    return header, [header.index(c) for c in columns]


def _check_block(
    path: str | os.PathLike[str],
    block: NDArray[np.float64],
    line_nos: Sequence[int],
    columns: Sequence[str],
    limits: NDArray[np.float64],
) -> None:
    """Reject infinite values and values beyond the column limits, naming line and column."""
    with np.errstate(invalid="ignore"):
        bad = np.abs(block) > limits
    if np.any(bad):
        i, j = (int(v) for v in np.argwhere(bad)[0])
        value = block[i, j]
        what = "is infinite" if np.isinf(value) else f"exceeds the limit ±{limits[j]:g}"
        raise DataFormatError(
            f"{path}: line {line_nos[i]}, column {columns[j]}: value {float(value):g} {what}"
        )


def _parse_slow(
    path: str | os.PathLike[str],
    lines: list[str],
    first_line: int,
    idx: Sequence[int],
    columns: Sequence[str],
) -> tuple[NDArray[np.float64], list[int]]:
    """Cell by cell, naming the line and column of the first bad cell."""
    rows: list[list[float]] = []
    line_nos: list[int] = []
    reader = csv.reader(lines)
    for offset in range(len(lines)):
        try:
            row = next(reader)
        except csv.Error as exc:
            raise DataFormatError(f"{path}: line {first_line + offset}: {exc}") from None
        except StopIteration:
            break
        if not row or all(not cell.strip() for cell in row):
            continue
        line_no = first_line + offset
        values = []
        for col, j in zip(columns, idx, strict=True):
            cell = row[j].strip() if j < len(row) else ""
            if cell in MISSING_CELLS:
                values.append(float("nan"))
                continue
            try:
                if "_" in cell:  # Python's float accepts 1_000; a log writer never does
                    raise ValueError(cell)
                values.append(float(cell))
            except ValueError:
                raise DataFormatError(
                    f"{path}: line {line_no}, column {col}: not a number: {cell[:40]!r}"
                ) from None
        rows.append(values)
        line_nos.append(line_no)
    data = np.asarray(rows, dtype=np.float64).reshape(-1, len(columns))
    return data, line_nos


def _parse_chunk(
    path: str | os.PathLike[str],
    lines: list[str],
    first_line: int,
    idx: Sequence[int],
    columns: Sequence[str],
    limits: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Fast path (numpy's C parser) for clean chunks; cell by cell for any other."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "input contained no data" for blank chunks
            fast = np.loadtxt(
                lines, delimiter=",", usecols=idx, ndmin=2, comments=None, dtype=np.float64
            )
        with np.errstate(invalid="ignore"):
            if fast.shape[1] == len(columns) and not np.any(np.abs(fast) > limits):
                return fast
    except ValueError:
        pass
    data, line_nos = _parse_slow(path, lines, first_line, idx, columns)
    _check_block(path, data, line_nos, columns, limits)
    return data


def iter_numeric_chunks(
    path: str | os.PathLike[str],
    columns: Sequence[str],
    limits: Sequence[float],
    *,
    chunk_bytes: int = CHUNK_BYTES,
) -> Iterator[tuple[tuple[str, ...], NDArray[np.float64]]]:
    """Yield ``(header, block)`` per chunk of about ``chunk_bytes`` of whole lines.

    ``block`` is (k, len(columns)) float64 in the order of ``columns``; blank lines are
    skipped; missing cells (:data:`MISSING_CELLS`, or a row too short) are NaN.

    Parameters
    ----------
    path
        CSV file (UTF-8, optionally gzip-compressed) with a header row.
    columns
        Required column names, in the order wanted.
    limits
        Largest magnitude accepted per column (len(columns),); larger or infinite values
        raise :class:`DataFormatError` naming the line and column.
    chunk_bytes
        Bytes read per chunk (the working memory is a small multiple of it).
    """
    limit_arr = np.asarray(limits, dtype=np.float64)
    _sniff(path)
    header: tuple[str, ...] | None = None
    idx: list[int] = []
    next_line = 1
    with _open_binary(path) as fh:
        for blob in _blocks(path, fh, chunk_bytes):
            lines = _decode_block(path, blob, next_line)
            first = next_line
            next_line += len(lines)
            if header is None:
                k = next((i for i, line in enumerate(lines) if line.strip()), None)
                if k is None:
                    continue
                header, idx = _parse_header(path, lines[k], columns)
                lines = lines[k + 1 :]
                first += k + 1
            if lines:
                yield header, _parse_chunk(path, lines, first, idx, columns, limit_arr)
    if header is None:
        raise DataFormatError(f"{path}: file is empty")


def read_numeric_table(
    path: str | os.PathLike[str],
    columns: Sequence[str],
    limits: Sequence[float],
    *,
    chunk_bytes: int = CHUNK_BYTES,
) -> NumericTable:
    """Read the requested columns of a whole CSV into one array, in bounded working memory.

    The output is allocated once (from a line count), so the peak is the output plus one
    chunk. Parameters as :func:`iter_numeric_chunks`.

    Raises
    ------
    DataFormatError
        Empty file, no data rows, missing columns, or any problem
        :func:`iter_numeric_chunks` names.
    """
    _sniff(path)
    capacity = _count_lines(path)
    out = np.empty((capacity, len(columns)), dtype=np.float64)
    n = 0
    header: tuple[str, ...] = ()
    for chunk_header, block in iter_numeric_chunks(path, columns, limits, chunk_bytes=chunk_bytes):
        header = chunk_header
        out[n : n + block.shape[0]] = block
        n += block.shape[0]
    if n == 0:  # (an empty file already raised in the iterator)
        raise DataFormatError(f"{path}: no data rows after the header")
    return NumericTable(out[:n], header)
