"""Separate wrench and pose streams (two CSVs with their own stamps), aligned in time.

``WRENCH.csv``: columns ``t,fx,fy,fz,tx,ty,tz`` (s; N, N·m; the wrench the payload exerts
on the sensor, sensor frame). ``POSES.csv``: columns ``t,qw,qx,qy,qz`` (s; the sensor's
orientation in the world, unit quaternion (w, x, y, z)); other columns of either (a
position ``x,y,z``, a sequence number) are ignored. Both follow LOG.csv's rules for cells,
encodings and limits. Each wrench sample gets the orientation slerped to its stamp
(:func:`heftkit.io._align.slerp_at`); samples outside the pose stream's span or in a gap
longer than ``max_gap_s`` are NaN rows (counted as invalid by the estimator).
"""

from __future__ import annotations

import os

import numpy as np

from heftkit.errors import DataFormatError, HeftkitError
from heftkit.estimation import WrenchSamples
from heftkit.io._align import DEFAULT_MAX_POSE_GAP_S, slerp_at
from heftkit.io._text import read_numeric_table
from heftkit.io._wrench_log import LOG_LIMITS

__all__ = ["POSE_COLUMNS", "WRENCH_COLUMNS", "read_wrench_and_pose_streams"]

#: Required columns of a wrench stream CSV.
WRENCH_COLUMNS: tuple[str, ...] = ("t", "fx", "fy", "fz", "tx", "ty", "tz")
#: Required columns of a pose stream CSV.
POSE_COLUMNS: tuple[str, ...] = ("t", "qw", "qx", "qy", "qz")


def read_wrench_and_pose_streams(
    wrench_path: str | os.PathLike[str],
    pose_path: str | os.PathLike[str],
    *,
    max_gap_s: float = DEFAULT_MAX_POSE_GAP_S,
) -> WrenchSamples:
    """Read a wrench stream and a pose stream and align the orientations to the wrench
    stamps.

    Raises
    ------
    DataFormatError
        Any problem of either file (named, with line and column), a quaternion in the pose
        stream that is finite but not unit norm, or streams that do not overlap in time.
    """
    wrench = read_numeric_table(wrench_path, WRENCH_COLUMNS, LOG_LIMITS[:7]).data
    poses = read_numeric_table(pose_path, POSE_COLUMNS, (LOG_LIMITS[0], *LOG_LIMITS[7:])).data
    q = poses[:, 1:5]
    norms = np.sqrt(np.einsum("ij,ij->i", q, q))
    with np.errstate(invalid="ignore"):
        bad = np.abs(norms - 1.0) > 1e-2
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise DataFormatError(
            f"{pose_path}: data row {i + 1}: quaternion (qw, qx, qy, qz) has norm {norms[i]:.6g}"
            ", expected 1"
        )
    quat = slerp_at(wrench[:, 0], poses[:, 0], q, max_gap_s=max_gap_s)
    if not np.any(np.isfinite(quat[:, 0])):
        t_w, t_p = wrench[:, 0], poses[:, 0]
        raise DataFormatError(
            f"{wrench_path} and {pose_path} do not overlap in time: wrench stamps "
            f"{np.nanmin(t_w):.6g}…{np.nanmax(t_w):.6g} s, pose stamps "
            f"{np.nanmin(t_p):.6g}…{np.nanmax(t_p):.6g} s"
        )
    try:
        return WrenchSamples(wrench[:, 0], wrench[:, 1:4], wrench[:, 4:7], quat)
    except HeftkitError as exc:
        raise DataFormatError(f"{wrench_path}: {exc}") from None
