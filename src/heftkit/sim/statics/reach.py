"""Reach of RoboSimian's two front limbs from their link lengths (not a box).

Figures from ``shared/robosimian/limb-parameters.md`` (the public RoboSimian URDF): each limb
mounts on the torso at y = ±0.20940 m, its first joint 0.17203 m out along the mount; after
it come links of (0.28650, −0.11700), (0.28650, −0.11700) and (0.19250, −0.11700) m, the F/T
adapter (0.20739, −0.121) m and sensor 0.0263755 m, then a hand of our own design. The
reachable set of a hand is a shell around its shoulder (the second joint):
``min_radius_m ≤ ‖p − shoulder‖ ≤ max_radius_m``, in front of the torso, and (for the
second hand) outside a clearance ball around the holding hand.

World frame: origin midway between the two front shoulders, x forward, y left, z up. The
holding hand is the right limb (y < 0), as in the paper.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit._validation import as_array, check_positive
from heftkit.errors import ConfigError

__all__ = ["LINK_OFFSETS_M", "ReachModel", "limb_length_m"]

#: Half the lateral distance between the front limb mounts (limb-parameters.md), m.
MOUNT_HALF_SPACING_M = 0.20940
#: Offset of the first joint along the mount, m.
JOINT1_OFFSET_M = 0.17203
#: In-plane offsets (x, y) of the links after the shoulder and of the F/T adapter, m.
LINK_OFFSETS_M: tuple[tuple[float, float], ...] = (
    (0.28650, -0.11700),
    (0.28650, -0.11700),
    (0.19250, -0.11700),
    (0.20739, -0.121),
    (0.0263755, 0.0),
)
#: Our hand (not public): sensor face to the grasp centre, m.
HAND_LENGTH_M = 0.12
#: Share of the fully stretched length usable (a stretched arm is singular), dimensionless.
STRETCH_SHARE = 0.9
#: Smallest distance the folded arm reaches from its shoulder (link capsules of ~0.055 m
#: radius collide when folded tighter), m.
FOLDED_RADIUS_M = 0.30
#: The hands stay in front of the torso: at world x ≥ this (the shoulders sit at
#: x = JOINT1_OFFSET_M, the torso behind them), m.
TORSO_FRONT_X_M = 0.05
#: Clearance ball around the holding hand that the second hand keeps out of, m.
HOLDING_CLEARANCE_M = 0.12


def limb_length_m() -> float:
    """Length of one limb from its shoulder (second joint) to the grasp centre, m."""
    return float(sum(np.hypot(x, y) for x, y in LINK_OFFSETS_M) + HAND_LENGTH_M)


@dataclass(frozen=True)
class ReachModel:
    """Where each hand can be (world frame, m)."""

    holding_shoulder_world_m: tuple[float, float, float]
    """The holding (right) limb's shoulder, m."""
    support_shoulder_world_m: tuple[float, float, float]
    """The second (left) limb's shoulder, m."""
    min_radius_m: float
    """Closest a hand reaches to its shoulder, m."""
    max_radius_m: float
    """Farthest a hand reaches from its shoulder, m."""
    torso_front_x_m: float
    """Hands stay at x ≥ this (in front of the torso), m."""
    clearance_m: float
    """Radius of the ball around the holding hand the second hand keeps out of, m."""

    def __post_init__(self) -> None:
        for name in ("holding_shoulder_world_m", "support_shoulder_world_m"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (3,) or not np.isfinite(v).all():
                raise ConfigError(f"ReachModel.{name} must be 3 finite numbers, got {v!r}")
        for name in ("min_radius_m", "max_radius_m", "clearance_m"):
            check_positive(getattr(self, name), f"ReachModel.{name}")
        if not self.min_radius_m < self.max_radius_m:
            raise ConfigError(
                f"ReachModel.min_radius_m ({self.min_radius_m}) must be below "
                f"max_radius_m ({self.max_radius_m})"
            )

    @classmethod
    def robosimian(cls) -> ReachModel:
        """RoboSimian's front limbs, from the public link lengths."""
        return cls(
            holding_shoulder_world_m=(JOINT1_OFFSET_M, -MOUNT_HALF_SPACING_M, 0.0),
            support_shoulder_world_m=(JOINT1_OFFSET_M, MOUNT_HALF_SPACING_M, 0.0),
            min_radius_m=FOLDED_RADIUS_M,
            max_radius_m=STRETCH_SHARE * limb_length_m(),
            torso_front_x_m=TORSO_FRONT_X_M,
            clearance_m=HOLDING_CLEARANCE_M,
        )

    def _shell(
        self, points_world_m: ArrayLike, shoulder: tuple[float, float, float]
    ) -> NDArray[np.bool_]:
        p = as_array(points_world_m, (None, 3), "points_world_m")
        r = np.linalg.norm(p - np.asarray(shoulder), axis=1)
        mask: NDArray[np.bool_] = (
            (r >= self.min_radius_m) & (r <= self.max_radius_m) & (p[:, 0] >= self.torso_front_x_m)
        )
        return mask

    def holding_reaches(self, points_world_m: ArrayLike) -> NDArray[np.bool_]:
        """Mask (k,) of the points (k, 3) (world, m) the holding hand reaches."""
        return self._shell(points_world_m, self.holding_shoulder_world_m)

    def support_reaches(
        self, points_world_m: ArrayLike, holding_hand_world_m: ArrayLike
    ) -> NDArray[np.bool_]:
        """Mask (k,) of the points (k, 3) (world, m) the second hand reaches, outside the
        clearance ball around the holding hand at ``holding_hand_world_m`` (3,)."""
        p = as_array(points_world_m, (None, 3), "points_world_m")
        h = as_array(holding_hand_world_m, (3,), "holding_hand_world_m")
        clear = np.linalg.norm(p - h, axis=1) >= self.clearance_m
        out: NDArray[np.bool_] = self._shell(p, self.support_shoulder_world_m) & clear
        return out
