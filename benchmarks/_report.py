"""Shared output of the benchmark scripts: a rich table on the terminal and, on request, the
same table as a markdown report with the command that produced it."""

from __future__ import annotations

import platform
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

from heftkit.io._atomic import atomic_write_text


def report(
    title: str, header: Sequence[str], rows: Sequence[Sequence[str]], out: Path | None
) -> None:
    """Print ``rows`` under ``header``; with ``out``, also write them there as markdown."""
    table = Table(title=title)
    for h in header:
        table.add_column(h)
    for r in rows:
        table.add_row(*r)
    Console().print(table)
    if out is None:
        return
    script = Path(sys.argv[0]).as_posix()
    cmd = " ".join(["python", script, *sys.argv[1:]])
    machine = f"{platform.machine()}, Python {platform.python_version()}, numpy {np.__version__}"
    lines = [
        f"### {title}",
        "",
        f"Command: `{cmd}` ({machine})",
        "",
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
        *("| " + " | ".join(r) + " |" for r in rows),
    ]
    atomic_write_text(out, "\n".join(lines) + "\n")
