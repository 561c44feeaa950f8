"""Wrist F/T samples: the input of every payload estimator."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from heftkit._validation import as_array
from heftkit.errors import InvalidValueError, ShapeError
from heftkit.spatial import QUATERNION_NORM_TOLERANCE

__all__ = ["WORLD_GRAVITY_DIRECTION", "WrenchSamples", "gravity_in_sensor", "require_samples"]

#: Unit direction of gravity in the world frame (world z points up).
WORLD_GRAVITY_DIRECTION = np.array([0.0, 0.0, -1.0])


def gravity_in_sensor(quat_wxyz: NDArray[np.float64], gravity_mps2: float) -> NDArray[np.float64]:
    """Gravity in the sensor frame (3,), ``R_world_sensorᵀ (0, 0, −g)``, for one unit
    quaternion (w, x, y, z) of the sensor in the world.

    It is −g times the last row of the rotation matrix. Written out because the online
    update's 50 µs budget cannot afford a scipy ``Rotation`` per sample (≈ 17–30 µs); the
    tests check it against :class:`scipy.spatial.transform.Rotation`.
    """
    w, x, y, z = quat_wxyz
    return np.array(
        [
            -gravity_mps2 * 2.0 * (x * z - w * y),
            -gravity_mps2 * 2.0 * (y * z + w * x),
            -gravity_mps2 * (1.0 - 2.0 * (x * x + y * y)),
        ]
    )


@dataclass(frozen=True)
class WrenchSamples:
    """A stream of wrist F/T samples with the sensor orientation, in the sensor frame.

    Rows may hold NaN (dropped sensor packets); estimators reject such rows and count them.
    Construction fails only on structural problems (shapes, quaternions that are finite
    but not unit).
    """

    t_s: NDArray[np.float64]
    """Sample times (n,), s. Estimators sort by time; the order of rows does not matter."""
    force_n: NDArray[np.float64]
    """Force the payload exerts on the sensor (n, 3), sensor frame, N."""
    torque_nm: NDArray[np.float64]
    """Torque the payload exerts on the sensor about its origin (n, 3), sensor frame, N·m."""
    quat_world_sensor_wxyz: NDArray[np.float64]
    """Orientation of the sensor frame in the world frame (n, 4), unit quaternion (w, x, y, z)."""

    def __post_init__(self) -> None:
        t = as_array(self.t_s, (None,), "t_s", finite=False)
        n = t.shape[0]
        f = as_array(self.force_n, (n, 3), "force_n", finite=False)
        tau = as_array(self.torque_nm, (n, 3), "torque_nm", finite=False)
        q = as_array(self.quat_world_sensor_wxyz, (n, 4), "quat_world_sensor_wxyz", finite=False)
        norms = np.linalg.norm(q, axis=1)
        finite_q = np.isfinite(norms)
        bad = finite_q & (np.abs(norms - 1.0) > QUATERNION_NORM_TOLERANCE)
        if np.any(bad):
            i = int(np.flatnonzero(bad)[0])
            raise InvalidValueError(
                f"quaternion (w, x, y, z) in sample {i} has norm {norms[i]:.6g}, expected 1 "
                f"± {QUATERNION_NORM_TOLERANCE} ({int(bad.sum())} such samples)"
            )
        q = q.copy()
        q[finite_q] /= norms[finite_q, None]
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "force_n", f)
        object.__setattr__(self, "torque_nm", tau)
        object.__setattr__(self, "quat_world_sensor_wxyz", q)

    def __len__(self) -> int:
        return int(self.t_s.shape[0])

    @classmethod
    def from_arrays(
        cls, t_s: ArrayLike, force_n: ArrayLike, torque_nm: ArrayLike, quat_wxyz: ArrayLike
    ) -> WrenchSamples:
        """Build from array-likes; ``quat_wxyz`` is (w, x, y, z), sensor in world."""
        return cls(
            np.asarray(t_s, dtype=float),
            np.asarray(force_n, dtype=float),
            np.asarray(torque_nm, dtype=float),
            np.asarray(quat_wxyz, dtype=float),
        )

    @property
    def valid_mask(self) -> NDArray[np.bool_]:
        """Rows whose every field is finite (n,)."""
        mask: NDArray[np.bool_] = (
            np.isfinite(self.t_s)
            & np.all(np.isfinite(self.force_n), axis=1)
            & np.all(np.isfinite(self.torque_nm), axis=1)
            & np.all(np.isfinite(self.quat_world_sensor_wxyz), axis=1)
        )
        return mask

    def sorted_by_time(self) -> WrenchSamples:
        """The samples in time order (stable; rows with NaN time go last)."""
        order = np.argsort(self.t_s, kind="stable")
        return WrenchSamples(
            self.t_s[order],
            self.force_n[order],
            self.torque_nm[order],
            self.quat_world_sensor_wxyz[order],
        )

    def subset(self, mask: NDArray[np.bool_]) -> WrenchSamples:
        """The samples selected by a boolean mask (n,)."""
        if mask.shape != self.t_s.shape:
            raise ShapeError(f"mask must have shape {self.t_s.shape}, got {mask.shape}")
        return WrenchSamples(
            self.t_s[mask],
            self.force_n[mask],
            self.torque_nm[mask],
            self.quat_world_sensor_wxyz[mask],
        )

    def gravity_unit_sensor(self) -> NDArray[np.float64]:
        """Unit gravity direction in the sensor frame (n, 3): ``R_world_sensorᵀ (0, 0, -1)``.

        Rows with a non-finite quaternion give NaN.
        """
        out = np.full((len(self), 3), np.nan)
        ok = np.all(np.isfinite(self.quat_world_sensor_wxyz), axis=1)
        if np.any(ok):
            rot = Rotation.from_quat(self.quat_world_sensor_wxyz[ok], scalar_first=True)
            out[ok] = rot.inv().apply(WORLD_GRAVITY_DIRECTION)
        return out


def require_samples(samples: object, caller: str) -> WrenchSamples:
    """``samples`` if it is a :class:`WrenchSamples`, else :class:`InvalidValueError`.

    The estimators take their input only as :class:`WrenchSamples`, whose construction
    checks shapes and quaternions; a bare array would otherwise fail deep inside a fit with
    an unnamed error.
    """
    if not isinstance(samples, WrenchSamples):
        raise InvalidValueError(
            f"{caller} expects WrenchSamples (t_s, force_n, torque_nm, quat_world_sensor_wxyz),"
            f" got {type(samples).__name__}"
        )
    return samples
