"""Where EE2's arm has been: a graph of the joint configurations its motions went through
since EE1 last moved, joined where the arm really travelled between them.

Every approach route EE2 completed, every guarded line's samples, and the trail of its
reference between them (:meth:`Roadmap.trail`: the Cartesian ticks of back-offs, pushes and
retracts that join one motion to the next) are joint-space paths the real arm followed
(an edge is checked again for contact before it is used: a line that ran into the object
left one that touches). With the object held still, travelling them again is as clear as it was,
so an approach may go there by the graph when no single route of
:class:`~heftkit.sim.mujoco.routes.Ee2Routes` is clear: chair g0 of the seed-0 sweep
refused every support push at a point its first touch had reached, the touch's line clear
at every sample, because no clear joint line led from where EE2 was (after a refused shape
probe) to that line's start.

:class:`Roadmap` is plain data and graph search (no MuJoCo); ``routes`` records into it and
asks it for paths.
"""

from __future__ import annotations

import heapq
from collections.abc import Iterable, Sequence
from itertools import pairwise

import numpy as np
from numpy.typing import NDArray

from heftkit.errors import InvalidValueError

__all__ = ["Roadmap"]

Array = NDArray[np.float64]


class Roadmap:
    """Joint configurations (each (n,), rad) and the travelled edges between them.

    Parameters
    ----------
    same_rad
        Two configurations whose largest joint difference is at most this are one node,
        rad (> 0): the end of one motion is the start of the next.
    """

    def __init__(self, same_rad: float) -> None:
        if not same_rad > 0:
            raise InvalidValueError(f"Roadmap.same_rad must be > 0, got {same_rad!r}")
        self.same_rad = same_rad
        self._nodes: list[Array] = []
        self._edges: dict[int, set[int]] = {}
        #: The node the arm's reference was last recorded at (:meth:`trail`,
        #: :meth:`add_path`), or None.
        self._last: int | None = None

    def __len__(self) -> int:
        return len(self._nodes)

    @property
    def nodes(self) -> tuple[Array, ...]:
        """The configurations (each (n,)), in the order first met."""
        return tuple(self._nodes)

    def clear(self) -> None:
        """Forget every node and edge (EE1 moved the object: the travelled lines no
        longer lie where it is)."""
        self._nodes.clear()
        self._edges.clear()
        self._last = None

    def node(self, q: Array) -> int:
        """Index of the node at ``q`` (n,), added when no node lies within ``same_rad``."""
        q = np.asarray(q, dtype=float)
        if self._nodes:
            gaps = np.max(np.abs(np.asarray(self._nodes) - q), axis=1)
            i = int(np.argmin(gaps))
            if gaps[i] <= self.same_rad:
                return i
        self._nodes.append(q.copy())
        self._edges[len(self._nodes) - 1] = set()
        return len(self._nodes) - 1

    def add_path(self, qs: Sequence[Array]) -> None:
        """Record a travelled path through the configurations ``qs`` (each (n,)), in order:
        an edge between each consecutive pair (none for a single configuration)."""
        ids = [self.node(q) for q in qs]
        for a, b in pairwise(ids):
            self._join(a, b)
        if ids:
            self._last = ids[-1]

    def trail(self, q: Array, step_rad: float) -> None:
        """The arm's reference moved on to ``q`` (n,): when it lies ``step_rad`` (rad, ≥ 0)
        or more (largest joint difference) from the node last recorded (here or by
        :meth:`add_path`), ``q`` becomes a node joined to that one (the first call only
        records it). Without it, the roadmap of the seed-3 truss g0 trial (session 16)
        was ten pieces, one per touch, each joined to the next by Cartesian ticks it did
        not keep; EE2, left by a shape probe's retract inside the truss's web with no
        clear joint line home, found no travelled way to the touches below the truss
        that had found its support points, and all three support pushes were refused."""
        if not step_rad >= 0:
            raise InvalidValueError(f"Roadmap.trail step_rad must be >= 0, got {step_rad!r}")
        q = np.asarray(q, dtype=float)
        if self._last is not None:
            if float(np.max(np.abs(q - self._nodes[self._last]))) < max(step_rad, self.same_rad):
                return
            i = self.node(q)
            self._join(self._last, i)
            self._last = i
        else:
            self._last = self.node(q)

    def _join(self, a: int, b: int) -> None:
        if a != b:
            self._edges[a].add(b)
            self._edges[b].add(a)

    def remove_edge(self, a: int, b: int) -> None:
        """Forget the edge between nodes ``a`` and ``b`` (absent: nothing)."""
        self._edges.get(a, set()).discard(b)
        self._edges.get(b, set()).discard(a)

    def nearest(self, q: Array, count: int) -> list[int]:
        """Up to ``count`` node indices, nearest ``q`` (n,) first (largest joint difference)."""
        if not self._nodes:
            return []
        gaps = np.max(np.abs(np.asarray(self._nodes) - np.asarray(q, dtype=float)), axis=1)
        return [int(i) for i in np.argsort(gaps, kind="stable")[:count]]

    def shortest(self, sources: Iterable[int], goal: int) -> list[int] | None:
        """Node indices of the shortest travelled path (summed largest joint difference per
        edge) from any of ``sources`` to ``goal``, both ends included; None when none
        connects."""
        dist: dict[int, float] = {}
        prev: dict[int, int] = {}
        heap: list[tuple[float, int]] = []
        for s in sources:
            dist[s] = 0.0
            heap.append((0.0, s))
        heapq.heapify(heap)
        while heap:
            d, i = heapq.heappop(heap)
            if d > dist.get(i, np.inf):
                continue
            if i == goal:
                out = [i]
                while out[-1] in prev:
                    out.append(prev[out[-1]])
                return out[::-1]
            for j in self._edges[i]:
                nd = d + float(np.max(np.abs(self._nodes[j] - self._nodes[i])))
                if nd < dist.get(j, np.inf):
                    dist[j] = nd
                    prev[j] = i
                    heapq.heappush(heap, (nd, j))
        return None
