"""``trials.csv``: the sweep's record of finished trials, rewritten atomically after each one.

A trial is *finished* when its row is in the file. The whole file is rewritten through
:func:`heftkit.io.atomic_write_text` each time a trial finishes, so an interrupted or
killed sweep leaves either the previous file or the new one, never a torn row, and a resumed
sweep reads back exactly the trials it need not redo. Rows are kept in the plan's order
(rows of trials outside the current plan, from an earlier sweep into the same folder, are
kept after them), so a resumed sweep ends with the same file as an uninterrupted one.
"""

from __future__ import annotations

import csv
import io
import math
import os
import types
import typing
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from heftkit.behaviour.result import TrialResult
from heftkit.errors import DataFormatError
from heftkit.io._atomic import atomic_write_text
from heftkit.sweep.spec import TrialSpec

__all__ = ["TRIALS_CSV", "TrialKey", "read_trials", "result_key", "write_trials"]

#: File name of the trial table inside a sweep's output folder.
TRIALS_CSV = "trials.csv"

TrialKey = tuple[str, int, int, str]


def result_key(result: TrialResult) -> TrialKey:
    """(object, grasp, seed, policy) of a result, as :attr:`TrialSpec.key`."""
    return (result.object, result.grasp, result.seed, result.policy)


def _format(value: Any) -> str:
    if isinstance(value, float):
        return repr(value)  # round-trips exactly
    return str(value)


def write_trials(
    path: str | os.PathLike[str],
    results: Iterable[TrialResult],
    plan: Sequence[TrialSpec] = (),
) -> None:
    """Write ``results`` as ``trials.csv`` (atomically): planned trials first, in plan order.

    Parameters
    ----------
    path
        File to write.
    results
        Results to write; a later result with the same key replaces an earlier one.
    plan
        Order of the rows; results of trials not in ``plan`` follow in their given order.
    """
    by_key: dict[TrialKey, TrialResult] = {}
    for r in results:
        by_key[result_key(r)] = r
    order = {spec.key: i for i, spec in enumerate(plan)}
    rows = sorted(by_key.values(), key=lambda r: order.get(result_key(r), len(order)))
    buf = io.StringIO()
    columns = TrialResult.columns()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for r in rows:
        row = r.as_row()
        writer.writerow([_format(row[c]) for c in columns])
    atomic_write_text(path, buf.getvalue())


def _converter(hint: Any) -> tuple[type, bool]:
    """(base type, None allowed) of a field's type hint."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        base, _ = _converter(args[0])
        return base, len(args) < len(typing.get_args(hint))
    if origin is typing.Literal:
        return type(typing.get_args(hint)[0]), False
    return hint, False


def _parse(text: str, hint: Any, column: str, where: str) -> Any:
    base, nullable = _converter(hint)
    if base is float:
        if text == "":
            return math.nan
        try:
            return float(text)
        except ValueError:
            raise DataFormatError(f"{where}: column {column}: not a number: {text!r}") from None
    if base is bool:
        if text not in ("True", "False"):
            raise DataFormatError(f"{where}: column {column}: expected True or False, got {text!r}")
        return text == "True"
    if base is int:
        try:
            return int(text)
        except ValueError:
            raise DataFormatError(f"{where}: column {column}: not an integer: {text!r}") from None
    if nullable and text == "":
        return None
    return text


def read_trials(path: str | os.PathLike[str]) -> list[TrialResult]:
    """The results in a ``trials.csv``, in file order ([] when the file does not exist).

    Raises
    ------
    DataFormatError
        A header other than :meth:`TrialResult.columns` (a file from another version or
        another program), a row of the wrong length or a cell that does not parse; the
        message names the file, line and column.
    """
    p = Path(path)
    if not p.exists():
        return []
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise DataFormatError(f"{p}: cannot read: {exc.strerror}") from None
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        return []
    columns = TrialResult.columns()
    if tuple(rows[0]) != columns:
        missing = [c for c in columns if c not in rows[0]]
        extra = [c for c in rows[0] if c not in columns]
        raise DataFormatError(
            f"{p}: line 1: not a heftkit trials.csv header (missing {missing or 'none'}, "
            f"unexpected {extra or 'none'}); move it away or choose another --out"
        )
    hints = typing.get_type_hints(TrialResult)
    results: list[TrialResult] = []
    for number, row in enumerate(rows[1:], start=2):
        if not row:
            continue
        where = f"{p}: line {number}"
        if len(row) != len(columns):
            raise DataFormatError(f"{where}: {len(row)} cells, expected {len(columns)}")
        values = {c: _parse(v, hints[c], c, where) for c, v in zip(columns, row, strict=True)}
        try:
            results.append(TrialResult(**values))
        except ValueError as exc:
            raise DataFormatError(f"{where}: {exc}") from None
    return results
