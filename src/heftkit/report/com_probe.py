"""A COM probe through the robot interface, recorded for the paper's Figs. 3 and 4c.

The holding wrist dwells, turns, dwells again; every reading streams into the paper's
heteroscedastic COM model (:class:`~heftkit.estimation.HeteroscedasticCOMEstimator`)
and the estimate, its spread and, after each dwell, its ellipsoid are kept. The same
readings also stream into heftkit's default estimator
(:class:`~heftkit.estimation.JointPayloadEstimator`, online: mass, COM and the sensor's
bias together), whose running COM Fig. 4c draws beside the paper's. Only the
:class:`~heftkit.behaviour.robot.Robot` protocol is used, so any robot (the statics
simulator with kicks on, a real one) can be probed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit.behaviour.robot import Robot
from heftkit.errors import InsufficientDataError
from heftkit.estimation import HeteroscedasticCOMEstimator, JointPayloadEstimator
from heftkit.estimation._linear_model import com_from_params

__all__ = ["DEFAULT_TURNS_DEG", "ComProbe", "probe_com"]

Array = NDArray[np.float64]

#: The paper's probe (Sec. III-A, Fig. 4c): three orientations, 30° turns about two axes.
DEFAULT_TURNS_DEG: tuple[tuple[float, float, float], ...] = ((30.0, 0.0, 0.0), (0.0, 30.0, 0.0))


@dataclass(frozen=True)
class ComProbe:
    """The estimate through one COM probe (EE1 frame, m)."""

    t_s: Array
    """Sample times (n,), s, robot clock."""
    com_norm_m: Array
    """‖r_s‖ of the running COM estimate (n,), m."""
    com_std_m: Array
    """Its spread √tr Λ (n,), m."""
    dwell_com_m: Array
    """COM estimate (k, 3) at the end of each of the k dwells."""
    dwell_cov_m2: Array
    """Its covariance (k, 3, 3), m²."""
    dwell_gravity_ee1: Array
    """Unit gravity direction (k, 3) in EE1 during each dwell (the dotted lines of Fig. 3)."""
    true_com_m: Array | None = None
    """The true COM (3,) when known (a simulator), else None."""
    joint_com_norm_m: Array | None = None
    """‖r_s‖ (n,) of heftkit's default estimator (online, with bias) at the same samples, m;
    None if not recorded."""
    joint_com_std_m: Array | None = None
    """Its spread √tr Λ (n,), m; None if not recorded."""


def probe_com(
    robot: Robot,
    dwell_s: float,
    turns_deg: Sequence[ArrayLike] = DEFAULT_TURNS_DEG,
    true_com_m: ArrayLike | None = None,
) -> ComProbe:
    """Dwell, then for each turn: turn the wrist (rotation vector in EE1, degrees) and dwell.

    Parameters
    ----------
    robot
        A robot holding the object in EE1.
    dwell_s
        Length of each dwell's reading, s.
    turns_deg
        Relative wrist turns, rotation vectors (3,) in EE1, degrees.
    true_com_m
        The true COM (3,) to draw beside the estimate, if known.

    Raises
    ------
    InsufficientDataError
        The sensor read no load (nothing held).
    """
    est = HeteroscedasticCOMEstimator()
    joint = JointPayloadEstimator()
    t, norm, std, joint_norm, joint_std = [], [], [], [], []
    means, covs, gravity = [], [], []
    for k in range(len(turns_deg) + 1):
        if k:
            robot.turn_wrist(np.deg2rad(np.asarray(turns_deg[k - 1], dtype=float)))
        stream = robot.read_wrenches(dwell_s)
        f_all = stream.ee1.force_n
        for i in range(len(stream.t_s)):
            f, tau = f_all[i], stream.ee1.torque_nm[i]
            if not (np.all(np.isfinite(f)) and np.all(np.isfinite(tau))):
                continue
            est.update(f, tau)
            joint.update(f, tau, stream.ee1.quat_world_sensor_wxyz[i])
            if est.n_ == 0:
                continue
            t.append(float(stream.t_s[i]))
            norm.append(float(np.linalg.norm(est.com_m_)))
            std.append(float(np.sqrt(np.trace(est.com_cov_m2_))))
            com, cov = com_from_params(joint.theta_, joint.theta_cov_)
            joint_norm.append(float(np.linalg.norm(com)))
            joint_std.append(float(np.sqrt(max(np.trace(cov), 0.0))))
        if est.n_ == 0:
            raise InsufficientDataError("COM probe: the holding hand's sensor read no load")
        g = np.nanmedian(f_all, axis=0)
        gravity.append(g / np.linalg.norm(g))
        means.append(est.com_m_.copy())
        covs.append(est.com_cov_m2_.copy())
    return ComProbe(
        t_s=np.asarray(t),
        com_norm_m=np.asarray(norm),
        com_std_m=np.asarray(std),
        dwell_com_m=np.asarray(means),
        dwell_cov_m2=np.asarray(covs),
        dwell_gravity_ee1=np.asarray(gravity),
        true_com_m=None if true_com_m is None else np.asarray(true_com_m, dtype=float),
        joint_com_norm_m=np.asarray(joint_norm),
        joint_com_std_m=np.asarray(joint_std),
    )
