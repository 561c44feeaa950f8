"""The holding hand's friction-limited grip: when it holds, and where the object settles
when it does not.

The grasp holds a load (f, τ) on the sensor while ``(‖f‖/F)² + (‖τ‖/T)² ≤ 1``
(:class:`~heftkit.sim.statics.config.GripConfig`). Past it the object turns in the hand
about the grasp point (EE1's origin) in the sense of the load torque — for gravity alone
that swings the COM toward below the grasp — until the load is back within the limit.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit.sim.statics.config import GripConfig

__all__ = ["LoadFn", "grip_utilisation", "settle_rotation"]

Array = NDArray[np.float64]
LoadFn = Callable[[Rotation], tuple[Array, Array]]
"""The load (f, τ) on the EE1 sensor (EE1 frame, N and N·m) when the object is turned by a
rotation about EE1's origin (EE1 frame) from its present pose."""

#: A torque smaller than this cannot set the turning axis (the load is then a pure force), N·m.
_MIN_AXIS_TORQUE_NM = 1e-9


def grip_utilisation(force_n: Array, torque_nm: Array, grip: GripConfig) -> float:
    """``sqrt((‖f‖/F)² + (‖τ‖/T)²)``: ≤ 1 while the grip holds (dimensionless)."""
    a = float(np.linalg.norm(force_n)) / grip.max_force_n
    b = float(np.linalg.norm(torque_nm)) / grip.max_torque_nm
    return float(np.hypot(a, b))


def settle_rotation(load: LoadFn, grip: GripConfig) -> Rotation | None:
    """The rotation (about EE1's origin, EE1 frame) that brings the object to a load the grip
    holds: identity when it already holds, None when no rotation up to
    ``grip.max_slip_rad`` does (the object drops).

    Steps of ``grip.step_rad`` about the current load torque's axis, so the result is the
    first equilibrium met along the path the object really takes.
    """
    R = Rotation.identity()
    n_steps = int(np.ceil(grip.max_slip_rad / grip.step_rad))
    for _ in range(n_steps + 1):
        f, tau = load(R)
        if grip_utilisation(f, tau, grip) <= 1.0:
            return R
        size = float(np.linalg.norm(tau))
        if size < _MIN_AXIS_TORQUE_NM:
            return None
        R = Rotation.from_rotvec(grip.step_rad * tau / size) * R
    return None
