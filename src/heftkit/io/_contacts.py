"""CONTACTS.csv: touches on an object's surface and points known to be outside it.

The contract (``docs/formats-contacts.md``; external tools depend on it):

* a header row naming the columns; ``x,y,z,nx,ny,nz,kind`` are required, others ignored;
* ``kind`` is ``contact`` (a point on the surface with its outward unit normal ``nx,ny,nz``),
  ``free`` (a point known to lie outside the object; the normal columns are left empty and
  ignored) or ``free_segment`` (a straight stretch known to lie outside, e.g. a probe's path:
  from ``x,y,z`` to ``x_end,y_end,z_end``, columns required only when such rows exist);
* metres, one frame for every row.

:func:`read_contacts` validates everything and names the offending line (1 = the header);
:func:`write_contacts` writes the same format atomically.
"""

from __future__ import annotations

import csv
import io
import os
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit._validation import UNIT_TOLERANCE, as_array
from heftkit.errors import DataFormatError, InsufficientDataError, ShapeError
from heftkit.io._atomic import atomic_write_text

__all__ = [
    "CONTACT_COLUMNS",
    "CONTACT_KINDS",
    "SEGMENT_END_COLUMNS",
    "ContactSet",
    "decode_contacts",
    "format_contacts",
    "parse_contacts",
    "read_contacts",
    "write_contacts",
]

#: Required columns of CONTACTS.csv, in the order the writer emits them.
CONTACT_COLUMNS: tuple[str, ...] = ("x", "y", "z", "nx", "ny", "nz", "kind")
#: Valid values of the ``kind`` column.
CONTACT_KINDS: tuple[str, ...] = ("contact", "free", "free_segment")
#: The far end of a ``free_segment`` row: optional columns, required when such a row exists.
SEGMENT_END_COLUMNS: tuple[str, ...] = ("x_end", "y_end", "z_end")


@dataclass(frozen=True)
class ContactSet:
    """Touches and free-space points in one frame (metres)."""

    contacts_m: NDArray[np.float64]
    """Contact points on the surface (n, 3), m."""
    normals: NDArray[np.float64]
    """Outward unit normals (n, 3) at the contacts."""
    free_m: NDArray[np.float64]
    """Points known to be outside the object (k, 3), m; may be empty (0, 3)."""
    free_segments_m: NDArray[np.float64] = field(default_factory=lambda: np.empty((0, 2, 3)))
    """Straight stretches known to be outside the object, e.g. probes' paths short of their
    contacts (s, 2, 3): start and end, m; may be empty (0, 2, 3), the default."""

    def __post_init__(self) -> None:
        contacts = as_array(self.contacts_m, (None, 3), "contacts_m")
        normals = as_array(self.normals, (None, 3), "normals")
        if len(normals) != len(contacts):
            raise ShapeError(
                f"normals must have shape ({len(contacts)}, 3) like contacts_m, got {normals.shape}"
            )
        free = np.asarray(self.free_m, dtype=np.float64)
        free = as_array(free.reshape(-1, 3) if free.size == 0 else free, (None, 3), "free_m")
        object.__setattr__(self, "contacts_m", contacts)
        object.__setattr__(self, "normals", normals)
        object.__setattr__(self, "free_m", free)
        seg = np.asarray(self.free_segments_m, dtype=np.float64)
        seg = as_array(
            seg.reshape(-1, 2, 3) if seg.size == 0 else seg, (None, 2, 3), "free_segments_m"
        )
        object.__setattr__(self, "free_segments_m", seg)

    @property
    def n_contacts(self) -> int:
        """Number of contact rows."""
        return len(self.contacts_m)

    @property
    def n_free(self) -> int:
        """Number of free-space rows."""
        return len(self.free_m)

    @property
    def n_free_segments(self) -> int:
        """Number of free-segment rows."""
        return len(self.free_segments_m)


def _number(text: str, column: str, line: int, source: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise DataFormatError(
            f"{source} line {line}: column {column!r} is not a number: {text!r}"
        ) from None
    if not np.isfinite(value):
        raise DataFormatError(f"{source} line {line}: column {column!r} is not finite: {text!r}")
    return value


def decode_contacts(data: bytes, source: str) -> str:
    """CONTACTS.csv bytes as text: UTF-8 with or without a byte-order mark.

    Raises
    ------
    DataFormatError
        The bytes are not UTF-8 text (a binary file, another encoding): the message names the
        file and the first offending byte and its offset.
    """
    if b"\x00" in data:
        at = data.index(b"\x00")
        raise DataFormatError(
            f"{source}: not a CSV text file (a NUL byte at offset {at}); expected UTF-8 text "
            f"with a header row {','.join(CONTACT_COLUMNS)}"
        )
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise DataFormatError(
            f"{source}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start}); "
            f"expected a UTF-8 CSV with a header row {','.join(CONTACT_COLUMNS)}"
        ) from None


def parse_contacts(
    text: str,
    *,
    source: str = "CONTACTS.csv",
    min_contacts: int | None = None,
    normal_tolerance: float = UNIT_TOLERANCE,
) -> ContactSet:
    """Parse CONTACTS.csv text (see :func:`read_contacts`); ``source`` names it in errors."""
    if min_contacts is None:
        from heftkit.shape import GPISConfig  # the one home of the minimum (a fit needs it)

        min_contacts = GPISConfig.min_contacts
    reader = csv.reader(io.StringIO(text.removeprefix("\ufeff")))
    header: list[str] | None = None
    for row in reader:
        if any(cell.strip() for cell in row):
            header = [cell.strip().lower() for cell in row]
            break
    if header is None:
        raise DataFormatError(
            f"{source}: empty file, expected a header row {','.join(CONTACT_COLUMNS)}"
        )
    missing = [c for c in CONTACT_COLUMNS if c not in header]
    if missing:
        raise DataFormatError(
            f"{source}: missing column(s) {', '.join(missing)}; header is {','.join(header)}"
        )
    col = {
        name: header.index(name)
        for name in (*CONTACT_COLUMNS, *SEGMENT_END_COLUMNS)
        if name in header
    }
    contacts: list[list[float]] = []
    normals: list[list[float]] = []
    free: list[list[float]] = []
    segments: list[list[list[float]]] = []
    for row in reader:
        line = reader.line_num
        if not any(cell.strip() for cell in row):
            continue
        if len(row) < len(header):
            raise DataFormatError(
                f"{source} line {line}: {len(row)} field(s), the header has {len(header)}"
            )
        kind = row[col["kind"]].strip().lower()
        if kind not in CONTACT_KINDS:
            raise DataFormatError(
                f"{source} line {line}: unknown kind {row[col['kind']]!r}; valid kinds: "
                f"{', '.join(CONTACT_KINDS)}"
            )
        point = [_number(row[col[c]], c, line, source) for c in ("x", "y", "z")]
        if kind == "free":
            free.append(point)
            continue
        if kind == "free_segment":
            absent = [c for c in SEGMENT_END_COLUMNS if c not in col]
            if absent:
                raise DataFormatError(
                    f"{source} line {line}: a free_segment row needs the column(s) "
                    f"{', '.join(absent)} (its far end); header is {','.join(header)}"
                )
            end = [_number(row[col[c]], c, line, source) for c in SEGMENT_END_COLUMNS]
            segments.append([point, end])
            continue
        cells = [row[col[c]].strip() for c in ("nx", "ny", "nz")]
        if not all(cells):
            raise DataFormatError(
                f"{source} line {line}: contact row without a full normal nx,ny,nz"
            )
        normal = [
            _number(cell, c, line, source)
            for cell, c in zip(cells, ("nx", "ny", "nz"), strict=True)
        ]
        length = float(np.linalg.norm(normal))
        if abs(length - 1.0) > normal_tolerance:
            raise DataFormatError(
                f"{source} line {line}: contact normal has length {length:.6g}, expected a unit "
                f"vector (1 ± {normal_tolerance:g})"
            )
        contacts.append(point)
        normals.append(normal)
    if len(contacts) < min_contacts:
        raise InsufficientDataError(
            f"{source}: {len(contacts)} contact row(s), at least {min_contacts} are needed"
        )
    return ContactSet(
        np.array(contacts),
        np.array(normals),
        np.array(free, dtype=float).reshape(-1, 3),
        np.array(segments, dtype=float).reshape(-1, 2, 3),
    )


def read_contacts(
    path: str | os.PathLike[str],
    *,
    min_contacts: int | None = None,
    normal_tolerance: float = UNIT_TOLERANCE,
) -> ContactSet:
    """Read and validate a CONTACTS.csv file.

    Parameters
    ----------
    path
        The CSV file.
    min_contacts
        Fewest ``contact`` rows accepted; None (default): what a GPIS fit needs,
        ``heftkit.shape.GPISConfig.min_contacts`` (4).
    normal_tolerance
        Largest accepted ``|‖n‖ − 1|`` of a contact normal (default
        ``heftkit._validation.UNIT_TOLERANCE``, 1e-3, as for every unit vector heftkit reads).

    Returns
    -------
    ContactSet
        Contacts (n, 3) m with unit normals (n, 3), free points (k, 3) m and free segments
        (s, 2, 3) m. Normals are
        returned as written (within the tolerance of unit length);
        :meth:`heftkit.shape.GPIS.fit` renormalises them to unit length.

    Raises
    ------
    DataFormatError
        Not UTF-8 text (binary, another encoding; a UTF-8 byte-order mark is fine), empty
        file, missing column, unknown kind, a non-numeric or non-finite number, a
        missing or non-unit normal on a contact row, or a free_segment row without its end
        columns; the message names the line.
    InsufficientDataError
        Fewer than ``min_contacts`` contact rows.
    OSError
        If the file cannot be read.
    """
    with open(path, "rb") as fh:
        data = fh.read()
    return parse_contacts(
        decode_contacts(data, str(path)),
        source=str(path),
        min_contacts=min_contacts,
        normal_tolerance=normal_tolerance,
    )


def format_contacts(
    contacts_m: ArrayLike | ContactSet,
    normals: ArrayLike | None = None,
    free_m: ArrayLike | None = None,
) -> str:
    """CONTACTS.csv text for contacts (n, 3) m, normals (n, 3), free points (k, 3) m (or a
    :class:`ContactSet`, with its free segments). The header is :data:`CONTACT_COLUMNS`, plus
    :data:`SEGMENT_END_COLUMNS` only when there are free segments."""
    data = (
        contacts_m
        if isinstance(contacts_m, ContactSet)
        else ContactSet(
            np.asarray(contacts_m, dtype=float),
            np.asarray(normals if normals is not None else np.empty((0, 3)), dtype=float),
            np.asarray(free_m if free_m is not None else np.empty((0, 3)), dtype=float),
        )
    )
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    ends = ["", "", ""] if data.n_free_segments else []
    writer.writerow([*CONTACT_COLUMNS, *(SEGMENT_END_COLUMNS if ends else ())])
    for p, n in zip(data.contacts_m, data.normals, strict=True):
        writer.writerow(
            [*(repr(float(v)) for v in p), *(repr(float(v)) for v in n), "contact", *ends]
        )
    for p in data.free_m:
        writer.writerow([*(repr(float(v)) for v in p), "", "", "", "free", *ends])
    for a, b in data.free_segments_m:
        writer.writerow(
            [*(repr(float(v)) for v in a), "", "", "", "free_segment"] + [repr(float(v)) for v in b]
        )
    return buf.getvalue()


def write_contacts(
    path: str | os.PathLike[str],
    contacts_m: ArrayLike | ContactSet,
    normals: ArrayLike | None = None,
    free_m: ArrayLike | None = None,
) -> None:
    """Write CONTACTS.csv atomically: a :class:`ContactSet`, or contacts, normals, free points.

    Values are written with full float precision (``repr``), so reading the file back gives
    the same numbers bit for bit.
    """
    atomic_write_text(path, format_contacts(contacts_m, normals, free_m))
