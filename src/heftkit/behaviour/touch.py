"""What the behaviour needs from a robot to touch: a guarded move (:class:`Toucher`) and its
result (:class:`Touch`). The shape model it learns into is a
:class:`heftkit.surface.UpdatableSurface`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from heftkit._validation import as_array, as_unit_vectors

__all__ = ["Touch", "Toucher"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Touch:
    """A measured contact (EE1 frame)."""

    point_m: Array
    """Contact point (3,), m."""
    normal: Array
    """Outward unit surface normal (3,) there (e.g. the measured contact force direction)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "point_m", as_array(self.point_m, (3,), "Touch.point_m"))
        object.__setattr__(self, "normal", as_unit_vectors(self.normal, (3,), "Touch.normal"))


@runtime_checkable
class Toucher(Protocol):
    """A guarded move: from ``start_m`` along ``direction`` until contact or ``max_distance_m``."""

    def touch(self, start_m: Array, direction: Array, max_distance_m: float) -> Touch | None:
        """The contact met, or None when the path up to ``max_distance_m`` was free."""
        ...
