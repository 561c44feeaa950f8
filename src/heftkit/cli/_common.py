"""Shared CLI plumbing: an argument parser whose errors are one line, and the exit-2 guard."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any, NoReturn

from heftkit.errors import HeftkitError
from heftkit.io.atomic import atomic_write_json

__all__ = ["EXIT_BAD_INPUT", "OneLineArgumentParser", "emit_json", "fail", "guard", "parse_floats"]

#: Exit status for any bad input (file format, values, arguments).
EXIT_BAD_INPUT = 2


def fail(message: str) -> NoReturn:
    """Print ``heftkit: error: message`` on one line to stderr and exit with status 2."""
    sys.stderr.write(f"heftkit: error: {' '.join(str(message).split())}\n")
    raise SystemExit(EXIT_BAD_INPUT)


class OneLineArgumentParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` that reports usage errors as one line, exit status 2."""

    def error(self, message: str) -> NoReturn:
        fail(f"{self.prog}: {message}")


def parse_floats(text: str, n: int, name: str) -> list[float]:
    """Parse ``"a,b,c"`` into ``n`` floats, or fail with one line naming ``name``."""
    parts = text.split(",")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        fail(f"{name} must be {n} comma-separated numbers, got {text!r}")
    if len(values) != n:
        fail(f"{name} must be {n} comma-separated numbers, got {len(values)} in {text!r}")
    return values


def emit_json(obj: Any, out: str | None) -> None:
    """Write ``obj`` as JSON to ``out`` atomically, or to stdout when ``out`` is None."""
    if out is None:
        sys.stdout.write(json.dumps(obj, indent=2) + "\n")
    else:
        atomic_write_json(out, obj)


def guard(error: HeftkitError | OSError) -> NoReturn:
    """Turn a library or OS error into the one-line exit-2 answer."""
    if isinstance(error, OSError):
        where = f": {error.filename}" if error.filename else ""
        fail(f"{error.strerror or error}{where}")
    fail(str(error))
