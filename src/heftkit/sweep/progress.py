"""A rich progress bar of a sweep's trials on stderr (a no-op when disabled)."""

from __future__ import annotations

from types import TracebackType
from typing import Any

from heftkit.behaviour.result import TrialResult
from heftkit.sweep.spec import TrialSpec

__all__ = ["SweepProgress"]


class SweepProgress:
    """Trials done out of ``total``, the last one's outcome, elapsed and remaining time.

    Parameters
    ----------
    total
        Planned trials.
    enabled
        Draw the bar (on stderr); False makes every method a no-op (not a TTY, ``--quiet``).
    """

    def __init__(self, total: int, *, enabled: bool) -> None:
        self.total = total
        self.enabled = enabled
        self.done = 0
        """Trials counted so far (finished now or earlier)."""
        self._progress: Any = None
        self._task: Any = None

    def __enter__(self) -> SweepProgress:
        if self.enabled:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            self._progress = Progress(
                TextColumn("trials"),
                BarColumn(),
                MofNCompleteColumn(),
                TimeElapsedColumn(),
                TimeRemainingColumn(),
                TextColumn("{task.description}"),
                console=Console(stderr=True),
                transient=False,
            )
            self._progress.__enter__()
            self._task = self._progress.add_task("", total=self.total)
        return self

    def skip(self, n: int) -> None:
        """Count ``n`` trials finished by an earlier run."""
        self.done += n
        if self._progress is not None and n:
            self._progress.update(self._task, advance=n, description=f"{n} resumed")

    def advance(self, spec: TrialSpec, result: TrialResult) -> None:
        """Count one finished trial and show it."""
        self.done += 1
        if self._progress is not None:
            what = result.outcome if result.failure_reason is None else str(result.failure_reason)
            self._progress.update(self._task, advance=1, description=f"{spec.name}: {what}")

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self._progress is not None:
            self._progress.__exit__(exc_type, exc, tb)
            self._progress = None
