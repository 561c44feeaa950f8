"""Shared CLI plumbing: an argument parser whose errors are one line, and the exit-2 guard."""

from __future__ import annotations

import argparse
import json
import re
import sys
from typing import Any, NoReturn

from heftkit.errors import HeftkitError
from heftkit.io._atomic import atomic_write_json

__all__ = [
    "EXIT_BAD_INPUT",
    "REMOVED_IN",
    "HelpFormatter",
    "OneLineArgumentParser",
    "add_deprecated_alias",
    "emit_json",
    "fail",
    "guard",
    "parse_floats",
    "plain_text",
    "stdout_is_terminal",
    "warn",
]

#: Exit status for any bad input (file format, values, arguments).
EXIT_BAD_INPUT = 2
#: The release that drops the deprecated option spellings (kept for one release).
REMOVED_IN = "0.3"
_PREFIX = "heftkit: "


def fail(message: str) -> NoReturn:
    """Print ``heftkit: error: message`` on one line to stderr and exit with status 2."""
    text = " ".join(str(message).split())
    # One prefix, once: a message that already names the program (argparse's own, or a
    # library message quoting a command) is not prefixed twice.
    while text.startswith(_PREFIX):
        text = text[len(_PREFIX) :]
    sys.stderr.write(f"heftkit: error: {text}\n")
    raise SystemExit(EXIT_BAD_INPUT)


def warn(message: str) -> None:
    """Print ``heftkit: warning: message`` on one line to stderr (the command goes on)."""
    sys.stderr.write(f"heftkit: warning: {' '.join(str(message).split())}\n")


class _DeprecatedAlias(argparse.Action):
    """Store like the new option, and say on stderr that the old spelling is going."""

    def __init__(self, option_strings: list[str], dest: str, new: str, **kwargs: Any) -> None:
        self.new = new
        super().__init__(option_strings, dest, **kwargs)

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: Any,
        option_string: str | None = None,
    ) -> None:
        warn(
            f"{option_string} is deprecated and will be removed in heftkit {REMOVED_IN}; "
            f"use {self.new}"
        )
        setattr(namespace, self.dest, values)


def add_deprecated_alias(
    parser: argparse.ArgumentParser | Any, old: str, new: str, dest: str, **kwargs: Any
) -> None:
    """Accept ``old`` as a hidden, deprecated spelling of ``new`` (same ``dest``).

    ``kwargs`` (``type``, ``metavar``) are those of the new option. The alias is not shown
    in ``--help``; using it prints one warning line naming ``new``.
    """
    parser.add_argument(
        old,
        action=_DeprecatedAlias,
        new=new,
        dest=dest,
        help=argparse.SUPPRESS,
        default=argparse.SUPPRESS,
        **kwargs,
    )


#: Sphinx/reST roles and literals that docstrings use and a terminal should not show.
_ROLE = re.compile(r":(?:func|class|mod|meth|attr|data|obj|exc|ref):`~?([^`]+)`")
_LITERAL = re.compile(r"``([^`]+)``")


def plain_text(text: str) -> str:
    """``text`` without reST markup: ``:func:`~a.b``` → ``a.b``, double backquotes → one."""
    return _LITERAL.sub(r"\1", _ROLE.sub(r"\1", text))


class HelpFormatter(argparse.HelpFormatter):
    """Help with every default shown and no reST markup.

    An option whose help does not already state its default gets ``(default: X)``
    appended (options without a default, flags and ``--help`` excepted), so a default can
    never hide; descriptions and help lines are shown as plain text.
    """

    def _get_help_string(self, action: argparse.Action) -> str:
        help_text = plain_text(action.help or "")
        default = action.default
        if (
            "default" not in help_text
            and f"({default})" not in help_text  # "(40)": the default, said tersely
            and action.option_strings
            and default is not None
            and default is not argparse.SUPPRESS
            and not isinstance(default, bool)
            and action.nargs != 0
        ):
            help_text += " (default: %(default)s)"
        return help_text

    def _format_text(self, text: str) -> str:
        return super()._format_text(plain_text(text))


class OneLineArgumentParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` that reports usage errors as one line, exit status 2.

    Its help uses :class:`HelpFormatter` (every default shown, plain text) unless a
    command asks for another formatter.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        if kwargs.get("formatter_class") in (None, argparse.ArgumentDefaultsHelpFormatter):
            kwargs["formatter_class"] = HelpFormatter
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        # ``prog`` is "heftkit plan": say the command once, after the one prefix.
        prog = self.prog.removeprefix("heftkit").strip()
        fail(f"{prog}: {message}" if prog else message)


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


def stdout_is_terminal() -> bool:
    """Whether stdout is a terminal (a person reading) rather than a pipe or file."""
    isatty = getattr(sys.stdout, "isatty", None)
    return bool(isatty and isatty())


def guard(error: HeftkitError | OSError) -> NoReturn:
    """Turn a library or OS error into the one-line exit-2 answer."""
    if isinstance(error, OSError):
        where = f": {error.filename}" if error.filename else ""
        fail(f"{error.strerror or error}{where}")
    fail(str(error))
