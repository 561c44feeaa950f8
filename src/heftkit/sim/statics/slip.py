"""A slip of the object in the holding hand: when it starts, about which axis, how far."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

__all__ = ["SlipEvent"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class SlipEvent:
    """The object turning in the holding hand."""

    t_s: float
    """Robot-clock time the slip started, s."""
    angle_rad: float
    """Total rotation, rad."""
    axis_ee1: Array
    """Unit rotation axis (3,) in EE1 (about EE1's origin)."""
    rate_rad_s: float
    """Angular speed, rad/s."""
    cause: Literal["injected", "grip"]
    """``"injected"`` (configured) or ``"grip"`` (the load passed the grip limit)."""

    @property
    def end_s(self) -> float:
        """When the slip ends, s."""
        return self.t_s + self.angle_rad / self.rate_rad_s

    def rotations(self, t_s: Array) -> Rotation:
        """The slip's rotation at the times (n,)."""
        theta = np.clip((t_s - self.t_s) * self.rate_rad_s, 0.0, self.angle_rad)
        return Rotation.from_rotvec(theta[:, None] * self.axis_ee1[None, :])
