"""A slip of the object in the holding hand: when it starts, about which axis, how far."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit.sim.statics.config import SlipInjection

__all__ = ["SlipEvent", "injected_slip"]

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


def injected_slip(
    injection: SlipInjection, t_s: float, com_ee1_m: Array, g_ee1_mps2: Array
) -> SlipEvent:
    """The slip an injection starts at ``t_s``.

    Parameters
    ----------
    injection
        The configured slip (its axis, or None for the axis that swings the COM toward
        gravity, the way a real grasp gives).
    t_s
        When it starts on the robot's clock, s.
    com_ee1_m
        The object's COM (3,) in EE1 at ``t_s``, m.
    g_ee1_mps2
        Gravity (3,) in EE1 at ``t_s``, m/s².
    """
    if injection.axis_ee1 is not None:
        axis = np.asarray(injection.axis_ee1, dtype=float)
    else:
        axis = np.cross(com_ee1_m, g_ee1_mps2)
        if np.linalg.norm(axis) < 1e-12:  # the COM on the gravity line: any horizontal axis
            g = g_ee1_mps2
            axis = (
                np.cross(g, [1.0, 0.0, 0.0])
                if abs(g[0]) < abs(g[2])
                else np.cross(g, [0.0, 0.0, 1.0])
            )
    axis = axis / np.linalg.norm(axis)
    return SlipEvent(t_s, injection.angle_rad, axis, injection.rate_rad_s, "injected")
