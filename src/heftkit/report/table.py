"""Table I of the paper, reproduced: per object and policy, the load transfer and failures.

Wrench-norm figures are those of :class:`~heftkit.behaviour.result.TrialResult` (percent of
EE1's initial wrench norm); max/min/mean are over the trials in which EE2 supported the
object (a failed trial without support has no load figure and counts only as a failure).
The paper's own row (Kaiser et al., Table I) is printed beside each of its five objects.
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections import Counter
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from heftkit.behaviour.result import TrialResult
from heftkit.errors import DataFormatError
from heftkit.io._atomic import atomic_write_text

__all__ = [
    "PAPER_TABLE1",
    "PaperRow",
    "Table1Row",
    "read_table1",
    "table1",
    "table1_markdown",
    "write_table1",
]


@dataclass(frozen=True)
class PaperRow:
    """One row of the paper's Table I (RoboSimian experiments)."""

    runs: int
    """Number of runs."""
    ee1_reduction_max_pct: float
    """Largest % reduction in EE1's wrench norm."""
    ee1_reduction_min_pct: float
    """Smallest % reduction in EE1's wrench norm."""
    ee2_increase_max_pct: float
    """Largest % increase in EE2's wrench norm."""
    ee2_increase_min_pct: float
    """Smallest % increase in EE2's wrench norm."""
    failures: int
    """Number of failed runs."""
    comment: str
    """The paper's comment (failure causes)."""


#: The paper's Table I, by heftkit object name.
PAPER_TABLE1: dict[str, PaperRow] = {
    "chair": PaperRow(
        4, 9.1, -0.1, 38.4, -0.7, 0, "Insufficient grip on EE1, object slip in hand."
    ),
    "hand_truck": PaperRow(5, 64.3, 24.8, 81.9, 46.9, 1, "Insufficient grip on EE1."),
    "pallet": PaperRow(4, 15.0, -8.9, 51.9, 37.5, 0, ""),
    "stanchion": PaperRow(7, 13.4, -2.3, 49.0, 20.0, 3, "Workspace constraints."),
    "truss": PaperRow(
        5, 22.4, 21.1, 19.4, 15.0, 3, "Object-robot collision, workspace constraint, grip."
    ),
}


@dataclass(frozen=True)
class Table1Row:
    """One row of the reproduced Table I: an object under one policy (NaN: no figure)."""

    object: str
    """Object name."""
    policy: str
    """Policy (``heftkit`` or ``symmetric``)."""
    runs: int
    """Trials run."""
    failures: int
    """Trials that ended in failure."""
    failure_reasons: str
    """Failure reasons with counts, e.g. ``"grip_limit x1; out_of_reach x2"`` ("" if none)."""
    ee1_reduction_max_pct: float
    """Largest % reduction of EE1's wrench norm."""
    ee1_reduction_min_pct: float
    """Smallest % reduction of EE1's wrench norm."""
    ee1_reduction_mean_pct: float
    """Mean % reduction of EE1's wrench norm."""
    ee2_increase_max_pct: float
    """Largest % increase of EE2's wrench norm (of EE1's initial norm)."""
    ee2_increase_min_pct: float
    """Smallest % increase of EE2's wrench norm."""
    ee2_increase_mean_pct: float
    """Mean % increase of EE2's wrench norm."""
    mean_touches: float
    """Mean guarded moves of the second hand per trial."""
    paper_runs: float
    """The paper's runs (NaN for objects the paper did not run)."""
    paper_ee1_reduction_max_pct: float
    """The paper's largest EE1 reduction, %."""
    paper_ee1_reduction_min_pct: float
    """The paper's smallest EE1 reduction, %."""
    paper_ee2_increase_max_pct: float
    """The paper's largest EE2 increase, %."""
    paper_ee2_increase_min_pct: float
    """The paper's smallest EE2 increase, %."""
    paper_failures: float
    """The paper's failed runs."""

    @classmethod
    def columns(cls) -> tuple[str, ...]:
        """The ``table1.csv`` header."""
        return tuple(f.name for f in fields(cls))


def _stats(values: list[float]) -> tuple[float, float, float]:
    finite = [v for v in values if math.isfinite(v)]
    if not finite:
        return math.nan, math.nan, math.nan
    return max(finite), min(finite), float(np.mean(finite))


def table1(results: Sequence[TrialResult]) -> list[Table1Row]:
    """Table I rows, one per (object, policy) in order of first appearance."""
    groups: dict[tuple[str, str], list[TrialResult]] = {}
    for r in results:
        groups.setdefault((r.object, r.policy), []).append(r)
    rows = []
    for (obj, policy), group in groups.items():
        failed = [r for r in group if r.outcome == "failure"]
        reasons = Counter(str(r.failure_reason) for r in failed)
        e1 = _stats([r.ee1_reduction_pct for r in group])
        e2 = _stats([r.ee2_increase_pct for r in group])
        paper = PAPER_TABLE1.get(obj)
        nan = math.nan
        rows.append(
            Table1Row(
                object=obj,
                policy=policy,
                runs=len(group),
                failures=len(failed),
                failure_reasons="; ".join(f"{k} x{n}" for k, n in sorted(reasons.items())),
                ee1_reduction_max_pct=e1[0],
                ee1_reduction_min_pct=e1[1],
                ee1_reduction_mean_pct=e1[2],
                ee2_increase_max_pct=e2[0],
                ee2_increase_min_pct=e2[1],
                ee2_increase_mean_pct=e2[2],
                mean_touches=float(np.mean([r.touches for r in group])),
                paper_runs=float(paper.runs) if paper else nan,
                paper_ee1_reduction_max_pct=paper.ee1_reduction_max_pct if paper else nan,
                paper_ee1_reduction_min_pct=paper.ee1_reduction_min_pct if paper else nan,
                paper_ee2_increase_max_pct=paper.ee2_increase_max_pct if paper else nan,
                paper_ee2_increase_min_pct=paper.ee2_increase_min_pct if paper else nan,
                paper_failures=float(paper.failures) if paper else nan,
            )
        )
    return rows


def _cell(value: object) -> str:
    if isinstance(value, float):
        return "" if math.isnan(value) else f"{value:.6g}"
    return str(value)


def write_table1(path: str | os.PathLike[str], rows: Sequence[Table1Row]) -> None:
    """Write ``table1.csv`` atomically (NaN as an empty cell)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(Table1Row.columns())
    for row in rows:
        writer.writerow([_cell(v) for v in asdict(row).values()])
    atomic_write_text(path, buf.getvalue())


def read_table1(path: str | os.PathLike[str]) -> list[Table1Row]:
    """Read a ``table1.csv`` back.

    Raises
    ------
    DataFormatError
        Wrong header or a cell that does not parse (file and line named).
    """
    p = Path(path)
    rows = list(csv.reader(io.StringIO(p.read_text(encoding="utf-8"))))
    columns = Table1Row.columns()
    if not rows or tuple(rows[0]) != columns:
        raise DataFormatError(f"{p}: line 1: not a table1.csv header")
    types = {f.name: f.type for f in fields(Table1Row)}
    out = []
    for number, row in enumerate(rows[1:], start=2):
        values: dict[str, object] = {}
        try:
            for c, v in zip(columns, row, strict=True):
                kind = types[c]
                if kind in ("float", float):
                    values[c] = math.nan if v == "" else float(v)
                elif kind in ("int", int):
                    values[c] = int(v)
                else:
                    values[c] = v
        except ValueError as exc:
            raise DataFormatError(f"{p}: line {number}: {exc}") from None
        out.append(Table1Row(**values))  # type: ignore[arg-type]
    return out


def _pair(hi: float, lo: float, mean: float | None = None) -> str:
    if math.isnan(hi):
        return "–"
    text = f"{hi:.1f} / {lo:.1f}"
    return text if mean is None else f"{text} ({mean:.1f})"


def table1_markdown(rows: Sequence[Table1Row]) -> str:
    """Table I as a Markdown table, the paper's row beside each of its objects."""
    lines = [
        "| Object | Policy | Runs | % EE1 reduction max / min (mean) "
        "| % EE2 increase max / min (mean) | Failures | Reasons | Touches (mean) "
        "| Paper: runs | Paper: % EE1 max / min | Paper: % EE2 max / min | Paper: failures |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        has_paper = not math.isnan(r.paper_runs)
        lines.append(
            "| "
            + " | ".join(
                [
                    r.object,
                    r.policy,
                    str(r.runs),
                    _pair(
                        r.ee1_reduction_max_pct, r.ee1_reduction_min_pct, r.ee1_reduction_mean_pct
                    ),
                    _pair(r.ee2_increase_max_pct, r.ee2_increase_min_pct, r.ee2_increase_mean_pct),
                    f"{r.failures}/{r.runs}",
                    r.failure_reasons or "–",
                    f"{r.mean_touches:.1f}",
                    f"{int(r.paper_runs)}" if has_paper else "–",
                    _pair(r.paper_ee1_reduction_max_pct, r.paper_ee1_reduction_min_pct),
                    _pair(r.paper_ee2_increase_max_pct, r.paper_ee2_increase_min_pct),
                    f"{int(r.paper_failures)}/{int(r.paper_runs)}" if has_paper else "–",
                ]
            )
            + " |"
        )
    return "\n".join(lines) + "\n"
