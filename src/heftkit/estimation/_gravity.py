"""Gravity as a vector in the world frame, for estimators whose model has it along −z.

The static model sees the world only through gravity in the sensor frame,
``g_s = R_world_sensorᵀ g_world``. For any ``g_world`` there is a frame *G* (the
"gravity frame", same origin as the world) whose −z axis is along ``g_world``; with the
orientations re-expressed in *G*, ``q_G_sensor = q_G_world ⊗ q_world_sensor``, the
estimators' ``g_s = R_G_sensorᵀ (0, 0, −‖g‖)`` is exactly ``R_world_sensorᵀ g_world``. So a
tilted world (a robot base on a slope, a world frame with y up) needs no change to any
estimator: align the samples, fit, and map the dwell orientations back.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from heftkit._validation import as_array
from heftkit.errors import InvalidValueError
from heftkit.estimation._result import STANDARD_GRAVITY_MPS2, PayloadEstimate
from heftkit.estimation._samples import WORLD_GRAVITY_DIRECTION, WrenchSamples

__all__ = [
    "DEFAULT_GRAVITY_WORLD_MPS2",
    "GravityFrame",
]

#: Default gravity vector in the world frame, m/s²: standard gravity along −z.
DEFAULT_GRAVITY_WORLD_MPS2: tuple[float, float, float] = (0.0, 0.0, -STANDARD_GRAVITY_MPS2)


class GravityFrame:
    """The rotation from the world to a frame *G* whose −z is along gravity.

    Parameters
    ----------
    gravity_world_mps2
        Gravity in the world frame (3,), m/s²; finite and non-zero.

    Attributes
    ----------
    gravity_world_mps2 : ndarray (3,)
        As given, m/s².
    magnitude_mps2 : float
        ‖g‖, m/s² (what the estimators' ``gravity_mps2`` takes).
    R_G_world : scipy Rotation
        The smallest rotation taking ``g_world/‖g‖`` to (0, 0, −1) (a half turn about x
        when gravity points along +z).
    """

    def __init__(self, gravity_world_mps2: ArrayLike = DEFAULT_GRAVITY_WORLD_MPS2) -> None:
        g = as_array(gravity_world_mps2, (3,), "gravity_world_mps2")
        magnitude = float(np.linalg.norm(g))
        if not magnitude > 0:
            raise InvalidValueError(f"gravity_world_mps2 must be non-zero, got {g.tolist()}")
        self.gravity_world_mps2: NDArray[np.float64] = g
        self.magnitude_mps2 = magnitude
        u = g / magnitude
        down = WORLD_GRAVITY_DIRECTION
        axis = np.cross(u, down)
        sin, cos = float(np.linalg.norm(axis)), float(np.dot(u, down))
        if sin < 1e-12:
            rotvec = np.zeros(3) if cos > 0 else np.array([np.pi, 0.0, 0.0])
        else:
            rotvec = axis / sin * np.arctan2(sin, cos)
        self.R_G_world: Rotation = Rotation.from_rotvec(rotvec)

    @property
    def is_identity(self) -> bool:
        """Whether gravity already points along the world's −z."""
        return bool(np.isclose(self.R_G_world.magnitude(), 0.0))

    def to_gravity_frame(self, quat_world_sensor_wxyz: ArrayLike) -> NDArray[np.float64]:
        """``q_G_sensor`` (n, 4) from ``q_world_sensor`` (n, 4), (w, x, y, z); NaN rows kept."""
        return self._left_multiply(self.R_G_world, quat_world_sensor_wxyz)

    def to_world(self, quat_G_sensor_wxyz: ArrayLike) -> NDArray[np.float64]:
        """``q_world_sensor`` (n, 4) from ``q_G_sensor`` (n, 4), (w, x, y, z)."""
        return self._left_multiply(self.R_G_world.inv(), quat_G_sensor_wxyz)

    def vector_to_world(self, v_G: ArrayLike) -> NDArray[np.float64]:
        """A direction (3,) or (n, 3) in *G* expressed in the world frame."""
        return np.asarray(self.R_G_world.inv().apply(np.asarray(v_G, dtype=np.float64)))

    @staticmethod
    def _left_multiply(R: Rotation, quat_wxyz: ArrayLike) -> NDArray[np.float64]:
        q = np.asarray(quat_wxyz, dtype=np.float64)
        single = q.ndim == 1
        q = np.atleast_2d(q)
        out = np.full_like(q, np.nan)
        ok = np.all(np.isfinite(q), axis=1)
        if np.any(ok):
            rot = R * Rotation.from_quat(q[ok], scalar_first=True)
            out[ok] = rot.as_quat(scalar_first=True)
        return out[0] if single else out

    def align(self, samples: WrenchSamples) -> WrenchSamples:
        """The samples with orientations in *G* (forces and torques unchanged)."""
        if self.is_identity:
            return samples
        return WrenchSamples(
            samples.t_s,
            samples.force_n,
            samples.torque_nm,
            self.to_gravity_frame(samples.quat_world_sensor_wxyz),
        )

    def unalign(self, samples: WrenchSamples) -> WrenchSamples:
        """Inverse of :meth:`align`: orientations from *G* back to the world."""
        if self.is_identity:
            return samples
        return WrenchSamples(
            samples.t_s,
            samples.force_n,
            samples.torque_nm,
            self.to_world(samples.quat_world_sensor_wxyz),
        )

    def estimate_to_world(self, estimate: PayloadEstimate) -> PayloadEstimate:
        """An estimate fitted on aligned samples, with its dwell orientations back in the
        world frame (mass, COM, bias and θ are sensor-frame quantities and unchanged)."""
        diag = estimate.diagnostics
        if self.is_identity or diag is None or diag.n_dwell == 0:
            return estimate
        return replace(
            estimate,
            diagnostics=replace(diag, dwell_quats_wxyz=self.to_world(diag.dwell_quats_wxyz)),
        )
