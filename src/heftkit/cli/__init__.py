"""The ``heftkit`` command line: a thin shell that parses, calls the library and prints.

Each sub-command lives in its own module exposing ``register(subparsers)``, which adds the
parser and sets ``func`` (``argparse.Namespace -> int``). Any :class:`~heftkit.HeftkitError`
or ``OSError`` becomes exit status 2 with one line on stderr, never a traceback.
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence

from heftkit import __version__
from heftkit.cli._common import OneLineArgumentParser, guard
from heftkit.errors import HeftkitError

__all__ = ["main"]

#: Sub-command modules under ``heftkit.cli``; each defines ``register(subparsers)``.
COMMAND_MODULES: tuple[str, ...] = (
    "estimate",
    "next_pose",
    "plan",
    "simulate_log",
    "simulate_probe",
    "shape",
    "next_touch",
    "reproduce",
    "export",
    "view",
)


def build_parser() -> OneLineArgumentParser:
    """The top-level parser with every sub-command registered."""
    parser = OneLineArgumentParser(
        prog="heftkit",
        description="Proprioceptive inference of a held object's weight, COM and shape.",
    )
    parser.add_argument("--version", action="version", version=f"heftkit {__version__}")
    sub = parser.add_subparsers(
        dest="command", metavar="COMMAND", parser_class=OneLineArgumentParser
    )
    sub.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(f"heftkit.cli.{name}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except (HeftkitError, OSError) as exc:
        guard(exc)
