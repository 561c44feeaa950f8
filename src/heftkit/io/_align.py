"""Orientation streams resampled to wrench stamps: spherical linear interpolation (slerp).

A recording keeps the wrench and the pose in separate streams with their own stamps (a ROS
bag's wrench topic and TF; two CSVs). Each wrench sample gets the orientation slerped
between the two pose samples around its stamp; one outside the pose stream's time span, or
in a gap longer than ``max_gap_s``, gets NaN (the estimator counts it as invalid) rather
than an extrapolated or long-interpolated guess.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation, Slerp

__all__ = ["DEFAULT_MAX_POSE_GAP_S", "slerp_at"]

#: Longest gap between two pose samples that is interpolated across, s.
DEFAULT_MAX_POSE_GAP_S = 0.5


def slerp_at(
    t_query_s: NDArray[np.float64],
    t_pose_s: NDArray[np.float64],
    quat_wxyz: NDArray[np.float64],
    *,
    max_gap_s: float = DEFAULT_MAX_POSE_GAP_S,
) -> NDArray[np.float64]:
    """Orientation at each query time (n, 4), unit quaternions (w, x, y, z); NaN where not
    covered.

    Parameters
    ----------
    t_query_s
        Query times (n,), s, any order.
    t_pose_s, quat_wxyz
        Pose stream: times (m,), s, and unit quaternions (m, 4), (w, x, y, z), any order;
        rows with a non-finite entry are dropped, and of repeated stamps the last is kept.
    max_gap_s
        Longest pose gap interpolated across, s.
    """
    t_q = np.asarray(t_query_s, dtype=np.float64)
    out = np.full((t_q.shape[0], 4), np.nan)
    t_p = np.asarray(t_pose_s, dtype=np.float64)
    q_p = np.asarray(quat_wxyz, dtype=np.float64)
    ok = np.isfinite(t_p) & np.all(np.isfinite(q_p), axis=1)
    t_p, q_p = t_p[ok], q_p[ok]
    if t_p.shape[0] == 0:
        return out
    order = np.argsort(t_p, kind="stable")
    t_p, q_p = t_p[order], q_p[order]
    last = np.append(np.diff(t_p) > 0, True)  # the last of each run of equal stamps
    t_p, q_p = t_p[last], q_p[last]
    if t_p.shape[0] == 1:
        hit = t_q == t_p[0]
        out[hit] = q_p[0]
        return out
    inside = np.isfinite(t_q) & (t_q >= t_p[0]) & (t_q <= t_p[-1])
    right = np.clip(np.searchsorted(t_p, t_q[inside], side="left"), 1, t_p.shape[0] - 1)
    gap = t_p[right] - t_p[right - 1]
    exact = t_q[inside] == t_p[right - 1]
    covered = (gap <= max_gap_s) | exact | (t_q[inside] == t_p[right])
    idx = np.flatnonzero(inside)[covered]
    if idx.size:
        slerp = Slerp(t_p, Rotation.from_quat(q_p, scalar_first=True))
        out[idx] = slerp(t_q[idx]).as_quat(scalar_first=True)
    return out
