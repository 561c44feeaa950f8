"""The trial event log: every state, reading summary, estimate and decision as JSON Lines.

Each line is one JSON object with at least ``t_s`` (the robot clock, s), ``kind`` (what
happened, e.g. ``"state"``, ``"wrenches"``, ``"estimate"``, ``"plan"``, ``"touch"``,
``"push"``, ``"slip"``, ``"outcome"``) and ``state`` (the behaviour state it happened in);
the rest depends on the kind. Every line is flushed and ``fsync``-ed as it is written, so a
crash loses nothing already logged; :func:`read_events` skips a torn last line (what a
crash in the middle of a write leaves) and reports every other malformed line.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from types import TracebackType
from typing import IO, Any

import numpy as np

from heftkit.errors import DataFormatError, InvalidValueError

__all__ = ["EventLog", "read_events"]


def _plain(value: Any) -> Any:
    """``value`` as JSON-ready Python: arrays to lists, numpy scalars to floats/ints."""
    if isinstance(value, np.ndarray):
        return [_plain(v) for v in value.tolist()] if value.ndim else _plain(value.item())
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        f = float(value)
        return f if math.isfinite(f) else None
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


class EventLog:
    """Append-only JSON Lines log of one trial (or an in-memory list when ``path`` is None).

    Parameters
    ----------
    path
        File to append to (created with its folder); None keeps events in memory only.

    Notes
    -----
    Non-finite floats are written as ``null`` (JSON has no NaN).
    """

    def __init__(self, path: str | os.PathLike[str] | None = None) -> None:
        self.path = None if path is None else Path(path)
        self.events: list[dict[str, Any]] = []
        """Every event emitted so far, as written."""
        self._listeners: list[Callable[[dict[str, Any]], None]] = []
        self._fh: IO[str] | None = None
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._fh = open(self.path, "a", encoding="utf-8")

    def emit(self, kind: str, t_s: float, state: str, **data: Any) -> dict[str, Any]:
        """Write one event and return it (as plain JSON-ready data).

        Raises
        ------
        InvalidValueError
            An empty ``kind`` or a non-finite ``t_s``.
        """
        if not kind:
            raise InvalidValueError("an event needs a kind")
        if not math.isfinite(t_s):
            raise InvalidValueError(f"event time must be finite, got {t_s!r}")
        event = {"t_s": float(t_s), "kind": kind, "state": state, **_plain(data)}
        self.events.append(event)
        if self._fh is not None:
            self._fh.write(json.dumps(event, separators=(",", ":")) + "\n")
            self._fh.flush()
            os.fsync(self._fh.fileno())
        for listener in self._listeners:
            listener(event)
        return event

    def subscribe(self, listener: Callable[[dict[str, Any]], None]) -> None:
        """Call ``listener(event)`` after each later event is written (e.g. to render a
        frame of the scene at every state change); listeners run in the order given."""
        self._listeners.append(listener)

    def of_kind(self, kind: str) -> list[dict[str, Any]]:
        """The events of one kind, in order."""
        return [e for e in self.events if e["kind"] == kind]

    def close(self) -> None:
        """Close the file (idempotent)."""
        if self._fh is not None:
            self._fh.close()
            self._fh = None

    def __enter__(self) -> EventLog:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def read_events(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The events of a JSON Lines log, in order; a torn (unterminated) last line is skipped.

    Raises
    ------
    DataFormatError
        A complete line that is not a JSON object with ``t_s``, ``kind`` and ``state``
        (the message names the file and line).
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise DataFormatError(f"{p}: cannot read event log: {exc.strerror}") from None
    lines = text.split("\n")
    complete = lines[:-1]  # the part after the last newline is torn or empty
    return list(_parse(p, complete))


def _parse(p: Path, lines: list[str]) -> Iterator[dict[str, Any]]:
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            event = json.loads(line)
        except json.JSONDecodeError as exc:
            raise DataFormatError(f"{p}: line {number}: not JSON ({exc.msg})") from None
        if not isinstance(event, dict) or not {"t_s", "kind", "state"} <= event.keys():
            raise DataFormatError(f"{p}: line {number}: an event needs t_s, kind and state")
        yield event
