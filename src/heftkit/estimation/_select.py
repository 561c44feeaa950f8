"""Streaming sample selection: valid rows, quasi-static samples and their dwells, in chunks.

A log is read in consecutive chunks (:class:`~heftkit.estimation.WrenchSamples` each, in
time order). Whether a sample is quasi-static depends only on the samples within
``QuasiStaticConfig.settle_s + rate_window_s / 2`` of it (and one neighbour beyond), so a
chunk's samples are decided once the next chunk has brought that much context; the tail
of the buffer is carried over. The decisions are the same as
:func:`~heftkit.estimation._robust.quasi_static_mask` on the whole log at once.

Only what the fit needs of each quasi-static sample is kept, column by column (time, the
six wrench channels, the quaternion, the row number: 96 bytes a sample); moving and invalid
rows are counted and dropped. The dwells are the contiguous runs of quasi-static samples.
"""

from __future__ import annotations

import array
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from heftkit.estimation._config import QuasiStaticConfig
from heftkit.estimation._robust import quasi_static_mask
from heftkit.estimation._samples import WrenchSamples

__all__ = ["StaticSamples", "StaticSelector", "UnsortedLogError", "select_static"]

#: Relative margin on the context window, against rounding in the time arithmetic.
_CONTEXT_MARGIN = 1e-3
#: Fields kept per quasi-static sample: t, the six wrench channels, the quaternion, the row
#: (as float64: exact below 2⁵³ rows).
_N_FIELDS = 12


class UnsortedLogError(Exception):
    """A chunk's times go back: streaming needs a time-sorted log (callers sort instead)."""


@dataclass(frozen=True)
class StaticSamples:
    """The quasi-static samples of a log, in time order, and the counts of the rest."""

    t_s: NDArray[np.float64]
    """Times (n,), s, non-decreasing."""
    wrench: NDArray[np.float64]
    """Force and torque (n, 6), sensor frame, N and N·m (a view of a channel-major array)."""
    quat_wxyz: NDArray[np.float64]
    """Sensor orientation in the world (n, 4), unit quaternion (w, x, y, z)."""
    rows: NDArray[np.int64]
    """Row of each sample in the input (n,)."""
    labels: NDArray[np.int64]
    """Dwell (contiguous quasi-static run) of each sample (n,), 0..k−1, non-decreasing."""
    n_total: int
    """Rows in the input, invalid ones included."""
    n_valid: int
    """Rows whose every field is finite."""

    @property
    def n_moving(self) -> int:
        """Valid rows that are not quasi-static."""
        return self.n_valid - int(self.t_s.shape[0])


class StaticSelector:
    """Push chunks in time order, then :meth:`finish` for the :class:`StaticSamples`.

    Parameters
    ----------
    config
        The quasi-static thresholds.
    """

    def __init__(self, config: QuasiStaticConfig) -> None:
        self.config = config
        self._context_s = (config.settle_s + 0.5 * config.rate_window_s) * (
            1.0 + _CONTEXT_MARGIN
        ) + _CONTEXT_MARGIN * 1e-3
        self._buf: list[NDArray[np.float64]] | None = None  # t, f, tau, q
        self._buf_rows = np.zeros(0, dtype=np.int64)
        self._n_done = 0  # samples at the buffer's head already decided
        # One growable buffer per field (t, f, τ, q, row): ``array.array`` grows in place
        # (realloc) with a small over-allocation, so the store never holds two copies.
        self._cols = [array.array("d") for _ in range(_N_FIELDS)]
        self._run_starts: list[int] = []
        self._n_static = 0
        self._prev_static = False
        self._t_last = -np.inf
        self.n_total = 0
        self.n_valid = 0

    def push(self, chunk: WrenchSamples, rows: NDArray[np.int64] | None = None) -> None:
        """Add the next chunk (its rows after every earlier chunk's, in time order).

        ``rows`` (n,) are the chunk's row numbers in the input (default: consecutive).

        Raises
        ------
        UnsortedLogError
            If the chunk's valid times decrease, or start before the previous chunk's end.
        """
        n = len(chunk)
        if rows is None:
            rows = np.arange(self.n_total, self.n_total + n, dtype=np.int64)
        self.n_total += n
        valid = chunk.valid_mask
        t = chunk.t_s[valid]
        self.n_valid += int(t.shape[0])
        if t.shape[0] == 0:
            return
        if t[0] < self._t_last or np.any(np.diff(t) < 0):
            raise UnsortedLogError("log is not in time order")
        self._t_last = float(t[-1])
        new = [t, chunk.force_n[valid], chunk.torque_nm[valid], chunk.quat_world_sensor_wxyz[valid]]
        if self._buf is None:
            self._buf = new
        else:
            self._buf = [np.concatenate([a, b]) for a, b in zip(self._buf, new, strict=True)]
        self._buf_rows = np.concatenate([self._buf_rows, rows[valid]])
        self._decide(final=False)

    def _decide(self, final: bool) -> None:
        if self._buf is None:
            return
        t, q = self._buf[0], self._buf[3]
        static = quasi_static_mask(t, q, self.config)
        end = t.shape[0] if final else int(np.searchsorted(t, t[-1] - self._context_s, "left"))
        if end > self._n_done:
            self._emit(slice(self._n_done, end), static)
        else:
            end = self._n_done
        if final:
            self._buf = None
            return
        # Keep the context the undecided samples need: everything within the window of
        # the first undecided one, and one sample before it.
        keep = max(int(np.searchsorted(t, t[end] - self._context_s, "left")) - 1, 0)
        keep = min(keep, end)
        self._buf = [a[keep:] for a in self._buf]
        self._buf_rows = self._buf_rows[keep:]
        self._n_done = end - keep

    def _emit(self, sl: slice, static_all: NDArray[np.bool_]) -> None:
        assert self._buf is not None
        static = static_all[sl]
        if not np.any(static):
            self._prev_static = False
            return
        t, f, tau, q = (a[sl][static] for a in self._buf)
        idx = np.flatnonzero(static)
        starts = idx[np.diff(np.concatenate([[-2], idx])) > 1]  # first sample of each run
        if self._prev_static and starts.shape[0] and starts[0] == 0:
            starts = starts[1:]  # the run continues the previous chunk's
        pos = np.searchsorted(idx, starts)
        self._run_starts.extend((self._n_static + pos).tolist())
        self._prev_static = bool(static[-1])
        rows = self._buf_rows[sl][static].astype(np.float64)
        for c, col in enumerate([t, *f.T, *tau.T, *q.T, rows]):
            self._cols[c].frombytes(np.ascontiguousarray(col, dtype=np.float64).tobytes())
        self._n_static += int(t.shape[0])

    def finish(self) -> StaticSamples:
        """Decide the remaining samples and return what was selected."""
        self._decide(final=True)
        n = self._n_static
        data = np.empty((_N_FIELDS, n))
        for c in range(_N_FIELDS):  # each buffer freed once copied: one extra column at most
            data[c] = np.frombuffer(self._cols[c], dtype=np.float64)
            self._cols[c] = array.array("d")
        rows = data[11].astype(np.int64)
        labels = np.zeros(n, dtype=np.int64)
        if n:
            marks = np.zeros(n, dtype=np.int64)
            marks[np.asarray(self._run_starts, dtype=np.int64)] = 1
            labels = np.cumsum(marks) - 1
        wrench = data[1:7].T
        quat = data[7:11].T
        return StaticSamples(data[0], wrench, quat, rows, labels, self.n_total, self.n_valid)


def select_static(chunks: Iterable[WrenchSamples], config: QuasiStaticConfig) -> StaticSamples:
    """The quasi-static samples of a time-ordered stream of chunks (:class:`StaticSelector`).

    Raises
    ------
    UnsortedLogError
        If the chunks are not in time order.
    """
    selector = StaticSelector(config)
    for chunk in chunks:
        selector.push(chunk)
    return selector.finish()
