"""One entry point for every recording ``heftkit estimate`` reads.

* LOG.csv (optionally ``.gz``): wrench and orientation per row (:mod:`heftkit.io._wrench_log`);
* WRENCH.csv with POSES.csv: separate streams aligned in time (:mod:`heftkit.io._streams`);
* a ROS bag: ROS 1 ``.bag``, ROS 2 directory (sqlite3 or MCAP) (:mod:`heftkit.io._bag`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

from heftkit.estimation import WrenchSamples
from heftkit.io._align import DEFAULT_MAX_POSE_GAP_S

__all__ = ["Recording", "RecordingOptions", "read_recording"]


@dataclass(frozen=True)
class RecordingOptions:
    """How to read a recording; fields that do not apply to its kind are ignored."""

    pose_path: str | None = None
    """POSES.csv (``t,qw,qx,qy,qz``) when the recording is a wrench-only CSV stream."""
    wrench_topic: str | None = None
    """Bag: the ``geometry_msgs/WrenchStamped`` topic (default: the only one)."""
    world_frame: str | None = None
    """Bag: the TF frame gravity is given in (default: the TF root above the sensor)."""
    sensor_frame: str | None = None
    """Bag: the wrench's frame (default: the messages' header ``frame_id``)."""
    max_pose_gap_s: float = DEFAULT_MAX_POSE_GAP_S
    """Streams and bags: longest pose gap interpolated across, s (default 0.5 s)."""


@dataclass(frozen=True)
class Recording:
    """Samples and a description of where they came from (EST.json's ``source``)."""

    samples: WrenchSamples
    """The samples, orientation of the sensor in the recording's world frame."""
    source: dict[str, Any] = field(default_factory=dict)
    """``kind`` (``"csv"``, ``"streams"``, ``"rosbag"``), paths, and for bags the topic,
    frames and TF chain."""


def read_recording(path: str | os.PathLike[str], options: RecordingOptions) -> Recording:
    """Read any supported recording (see the module docstring).

    Raises
    ------
    DataFormatError
        Whatever the format's reader raises (one line naming the file and the problem).
    """
    from heftkit.io._bag import is_bag

    if is_bag(path):
        from heftkit.io._bag import read_bag

        samples, src = read_bag(
            path,
            wrench_topic=options.wrench_topic,
            world_frame=options.world_frame,
            sensor_frame=options.sensor_frame,
            max_gap_s=options.max_pose_gap_s,
        )
        return Recording(samples, src.to_json_dict())
    if options.pose_path is not None:
        from heftkit.io._streams import read_wrench_and_pose_streams

        samples = read_wrench_and_pose_streams(
            path, options.pose_path, max_gap_s=options.max_pose_gap_s
        )
        return Recording(
            samples, {"kind": "streams", "path": str(path), "poses": options.pose_path}
        )
    from heftkit.io._wrench_log import read_wrench_log

    return Recording(read_wrench_log(path), {"kind": "csv", "path": str(path)})
