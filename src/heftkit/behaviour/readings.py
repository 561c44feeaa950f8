"""What the behaviour reads off a wrench stream: robust summaries, wrench norms and the
samples the payload estimator takes.

Norms (:data:`~heftkit.behaviour.config.NORMS`):

* ``"paper"``: ``‖f‖ + ‖τ‖`` (paper Sec. V-B, N and N·m added), the norm of Table I and
  Fig. 9. Its split between force and torque depends on the unit of length and on where
  the sensor origin is, so it is reported, and balanced on by default for comparability,
  but not the only figure.
* ``"limits"``: ``‖f‖/f_max + ‖τ‖/τ_max`` with the hand's own force and torque limits
  (:class:`~heftkit.behaviour.robot.RobotLimits`): how much of what the hand can carry the
  load uses, dimensionless, independent of units and meaningful for both hands alike.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit.behaviour.robot import RobotLimits, SensorStream, WrenchStream
from heftkit.errors import InsufficientDataError
from heftkit.estimation import WrenchSamples

__all__ = [
    "WrenchSummary",
    "limits_norm",
    "paper_norm",
    "per_sample_paper_norm",
    "summarise",
    "to_samples",
]

Array = NDArray[np.float64]

#: Gravity direction the payload estimators assume in their world frame.
_ESTIMATOR_DOWN = np.array([0.0, 0.0, -1.0])


def paper_norm(force_n: Array, torque_nm: Array) -> float:
    """``‖f‖ + ‖τ‖`` of one wrench (3,), (3,) (N + N·m, the paper's)."""
    return float(np.linalg.norm(force_n) + np.linalg.norm(torque_nm))


def limits_norm(
    force_n: Array, torque_nm: Array, max_force_n: float, max_torque_nm: float
) -> float:
    """``‖f‖/f_max + ‖τ‖/τ_max`` of one wrench (3,), (3,) (dimensionless)."""
    return float(np.linalg.norm(force_n) / max_force_n + np.linalg.norm(torque_nm) / max_torque_nm)


def per_sample_paper_norm(sensor: SensorStream) -> Array:
    """``‖f‖ + ‖τ‖`` per sample (n,); NaN for dropped rows."""
    out: Array = np.linalg.norm(sensor.force_n, axis=1) + np.linalg.norm(sensor.torque_nm, axis=1)
    return out


@dataclass(frozen=True)
class WrenchSummary:
    """Robust (per-axis median) summary of both sensors over one stream."""

    t_s: float
    """Time of the last sample, s."""
    f1_n: Array
    """EE1 force (3,), N."""
    tau1_nm: Array
    """EE1 torque (3,), N·m."""
    f2_n: Array
    """EE2 force (3,), N."""
    tau2_nm: Array
    """EE2 torque (3,), N·m."""
    n_valid: int
    """Samples that entered the medians."""

    def norms(self, limits: RobotLimits, norm: str) -> tuple[float, float]:
        """(EE1, EE2) norms in ``norm`` (``"paper"`` or ``"limits"``)."""
        if norm == "limits":
            return (
                limits_norm(
                    self.f1_n, self.tau1_nm, limits.ee1_max_force_n, limits.ee1_max_torque_nm
                ),
                limits_norm(
                    self.f2_n, self.tau2_nm, limits.ee2_max_force_n, limits.ee2_max_torque_nm
                ),
            )
        return paper_norm(self.f1_n, self.tau1_nm), paper_norm(self.f2_n, self.tau2_nm)

    def as_event(self, limits: RobotLimits) -> dict[str, object]:
        """JSON-ready fields of a ``wrenches`` event."""
        p1, p2 = self.norms(limits, "paper")
        l1, l2 = self.norms(limits, "limits")
        return {
            "f1_n": self.f1_n,
            "tau1_nm": self.tau1_nm,
            "f2_n": self.f2_n,
            "tau2_nm": self.tau2_nm,
            "norm_ee1": p1,
            "norm_ee2": p2,
            "limits_norm_ee1": l1,
            "limits_norm_ee2": l2,
            "n_valid": self.n_valid,
        }


def summarise(stream: WrenchStream) -> WrenchSummary:
    """Per-axis medians of the rows where both sensors are finite.

    Raises
    ------
    InsufficientDataError
        The stream holds no such row.
    """
    e1, e2 = stream.ee1, stream.ee2
    ok = (
        np.all(np.isfinite(e1.force_n), axis=1)
        & np.all(np.isfinite(e1.torque_nm), axis=1)
        & np.all(np.isfinite(e2.force_n), axis=1)
        & np.all(np.isfinite(e2.torque_nm), axis=1)
    )
    if not np.any(ok):
        raise InsufficientDataError(f"none of the {len(stream.t_s)} wrench samples is finite")
    return WrenchSummary(
        t_s=float(stream.t_s[-1]),
        f1_n=np.median(e1.force_n[ok], axis=0),
        tau1_nm=np.median(e1.torque_nm[ok], axis=0),
        f2_n=np.median(e2.force_n[ok], axis=0),
        tau2_nm=np.median(e2.torque_nm[ok], axis=0),
        n_valid=int(ok.sum()),
    )


def _align(gravity_world_mps2: Array) -> Rotation:
    """Rotation taking the robot's world to one whose gravity points along −z."""
    g = gravity_world_mps2 / np.linalg.norm(gravity_world_mps2)
    rot, _ = Rotation.align_vectors([_ESTIMATOR_DOWN], [g])
    return rot


def to_samples(streams: list[WrenchStream], gravity_world_mps2: Array) -> WrenchSamples:
    """EE1 samples of still dwells for :class:`~heftkit.estimation.JointPayloadEstimator`.

    The estimators take world gravity along −z; when the robot's world differs, the sensor
    orientations are expressed in a world rotated so that it does (the readings, in the
    sensor frame, are unchanged).
    """
    if not streams:
        raise InsufficientDataError("no wrench stream to estimate from")
    t = np.concatenate([s.t_s for s in streams])
    f = np.vstack([s.ee1.force_n for s in streams])
    tau = np.vstack([s.ee1.torque_nm for s in streams])
    q = np.vstack([s.ee1.quat_world_sensor_wxyz for s in streams])
    align = _align(gravity_world_mps2)
    if align.magnitude() > 0:
        ok = np.all(np.isfinite(q), axis=1)
        q = q.copy()
        if np.any(ok):
            rot = align * Rotation.from_quat(q[ok], scalar_first=True)
            q[ok] = rot.as_quat(scalar_first=True)
    return WrenchSamples.from_arrays(t, f, tau, q)
