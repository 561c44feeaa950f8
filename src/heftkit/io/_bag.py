"""ROS bags (ROS 1 ``.bag``, ROS 2 sqlite3 and MCAP) as wrist F/T samples.

The wrench comes from a ``geometry_msgs/WrenchStamped`` topic (its header stamp, and its
header ``frame_id`` as the sensor frame unless one is given); the sensor's orientation in
the world from TF (``/tf`` and ``/tf_static``, ``tf2_msgs/TFMessage``): the chain of
transforms between the world frame and the sensor frame, each edge slerped to every wrench
stamp (:func:`heftkit.io._align.slerp_at`) and composed. Samples outside TF's time span or
in a gap longer than ``max_gap_s`` get NaN orientations (counted as invalid). Only the
rotations matter: the static model sees the world through gravity alone.

Read with ``rosbags`` (pure Python, no ROS install), imported only when a bag is read.
A bag without the topic or the TF chain raises :class:`~heftkit.errors.DataFormatError`
naming what is missing and listing what is there.
"""

from __future__ import annotations

import os
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit.errors import DataFormatError, HeftkitError
from heftkit.estimation import WrenchSamples
from heftkit.io._align import DEFAULT_MAX_POSE_GAP_S, slerp_at

__all__ = ["BAG_SUFFIXES", "WRENCH_TYPE", "BagSource", "is_bag", "read_bag"]

#: Message type of the wrench topic.
WRENCH_TYPE = "geometry_msgs/msg/WrenchStamped"
_TF_TYPE = "tf2_msgs/msg/TFMessage"
_TF_TOPICS = ("/tf", "/tf_static")
#: File suffixes read as bags (a ROS 2 bag is its directory, or a file in it).
BAG_SUFFIXES = (".bag", ".db3", ".mcap")
_NS = 1e-9


def is_bag(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a ROS 1 bag, a ROS 2 bag directory, or a storage file in one."""
    p = Path(path)
    return p.suffix in BAG_SUFFIXES or (p.is_dir() and (p / "metadata.yaml").exists())


def _bag_root(path: Path) -> Path:
    """The path rosbags opens: a ``.bag`` file, or a ROS 2 bag's directory."""
    if path.suffix == ".bag" or path.is_dir():
        return path
    if (path.parent / "metadata.yaml").exists():
        return path.parent
    raise DataFormatError(
        f"{path}: a ROS 2 storage file must sit in its bag directory beside metadata.yaml "
        "(pass the directory)"
    )


def _frame(name: str) -> str:
    return name.lstrip("/")


@dataclass(frozen=True)
class BagSource:
    """Where a bag's samples came from (written into EST.json's ``source``)."""

    path: str
    """The bag read."""
    wrench_topic: str
    """Topic of the wrench messages."""
    sensor_frame: str
    """Frame of the wrench (the header's ``frame_id`` unless overridden)."""
    world_frame: str
    """Frame the orientation is expressed in."""
    tf_chain: tuple[str, ...]
    """Frames from the world frame to the sensor frame."""
    n_messages: int
    """Wrench messages read."""
    n_without_pose: int
    """Of those, how many had no TF at their stamp (NaN orientation)."""

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "kind": "rosbag",
            "path": self.path,
            "wrench_topic": self.wrench_topic,
            "sensor_frame": self.sensor_frame,
            "world_frame": self.world_frame,
            "tf_chain": list(self.tf_chain),
            "n_messages": self.n_messages,
            "n_without_pose": self.n_without_pose,
        }


class _TfEdges:
    """Time series of rotation R_parent_child per TF edge."""

    def __init__(self) -> None:
        self.parent: dict[str, str] = {}
        self.t: dict[str, list[float]] = defaultdict(list)
        self.q: dict[str, list[tuple[float, float, float, float]]] = defaultdict(list)
        self.static: set[str] = set()

    def add(self, msg: Any, static: bool) -> None:
        for tr in msg.transforms:
            child, parent = _frame(tr.child_frame_id), _frame(tr.header.frame_id)
            if child in self.parent and self.parent[child] != parent:
                raise DataFormatError(
                    f"TF frame {child!r} has two parents ({self.parent[child]!r}, {parent!r})"
                )
            self.parent[child] = parent
            r = tr.transform.rotation
            self.t[child].append(tr.header.stamp.sec + tr.header.stamp.nanosec * _NS)
            self.q[child].append((r.w, r.x, r.y, r.z))
            if static:
                self.static.add(child)

    def chain_to_root(self, frame: str) -> list[str]:
        chain = [frame]
        while chain[-1] in self.parent:
            chain.append(self.parent[chain[-1]])
            if len(chain) > len(self.parent) + 1:
                raise DataFormatError(f"TF has a cycle through {frame!r}")
        return chain

    def rotation_to_root(self, frame: str, t_s: NDArray[np.float64], max_gap_s: float) -> Any:
        """R_root_frame at each time (n, 4) (w, x, y, z), NaN where any edge is uncovered."""
        q = np.tile([1.0, 0.0, 0.0, 0.0], (t_s.shape[0], 1))
        for child in self.chain_to_root(frame)[:-1]:
            t_e = np.asarray(self.t[child])
            q_e = np.asarray(self.q[child], dtype=np.float64)
            if child in self.static:
                edge = np.tile(q_e[-1], (t_s.shape[0], 1))
            else:
                edge = slerp_at(t_s, t_e, q_e, max_gap_s=max_gap_s)
            q = _compose(edge, q)
        return q

    def describe(self) -> str:
        edges = sorted(f"{p}→{c}" for c, p in self.parent.items())
        return ", ".join(edges[:30]) + (" …" if len(edges) > 30 else "")


def _compose(q_a_b: NDArray[np.float64], q_b_c: NDArray[np.float64]) -> NDArray[np.float64]:
    """q_a_c = q_a_b ⊗ q_b_c, row-wise (n, 4) (w, x, y, z); NaN rows stay NaN."""
    out = np.full_like(q_b_c, np.nan)
    ok = np.all(np.isfinite(q_a_b), axis=1) & np.all(np.isfinite(q_b_c), axis=1)
    if np.any(ok):
        r = Rotation.from_quat(q_a_b[ok], scalar_first=True) * Rotation.from_quat(
            q_b_c[ok], scalar_first=True
        )
        out[ok] = r.as_quat(scalar_first=True)
    return out


def _topics_listing(reader: Any) -> str:
    return ", ".join(f"{name} ({info.msgtype})" for name, info in sorted(reader.topics.items()))


def read_bag(
    path: str | os.PathLike[str],
    *,
    wrench_topic: str | None = None,
    world_frame: str | None = None,
    sensor_frame: str | None = None,
    max_gap_s: float = DEFAULT_MAX_POSE_GAP_S,
) -> tuple[WrenchSamples, BagSource]:
    """Read wrench samples and the sensor's orientation from a ROS bag.

    Parameters
    ----------
    path
        ROS 1 ``.bag``; ROS 2 bag directory (sqlite3 or MCAP storage), or a storage file in it.
    wrench_topic
        ``geometry_msgs/WrenchStamped`` topic; None: the bag's only such topic.
    world_frame
        Frame the orientation is expressed in (gravity is given in it); None: the root of
        the TF tree above the sensor frame.
    sensor_frame
        Frame of the wrench; None: the messages' header ``frame_id``.
    max_gap_s
        Longest TF gap interpolated across, s.

    Returns
    -------
    samples, source
        The samples (time = header stamp, s) and where they came from.

    Raises
    ------
    DataFormatError
        Unreadable bag; no such topic, or none / several WrenchStamped topics; no TF chain
        between the world and sensor frames; no wrench message covered by TF.
    """
    try:
        from rosbags.highlevel import AnyReader, AnyReaderError
    except ImportError:  # pragma: no cover - rosbags is a dependency
        raise DataFormatError("reading ROS bags needs the 'rosbags' package") from None
    root = _bag_root(Path(path))
    try:
        with AnyReader([root]) as reader:
            return _read_open_bag(
                reader, str(path), wrench_topic, world_frame, sensor_frame, max_gap_s
            )
    except (HeftkitError, FileNotFoundError):
        raise
    except (AnyReaderError, Exception) as exc:  # rosbags raises several unrelated types
        raise DataFormatError(
            f"{path}: not a readable ROS bag ({type(exc).__name__}: {exc})"
        ) from None


def _read_open_bag(
    reader: Any,
    path: str,
    wrench_topic: str | None,
    world_frame: str | None,
    sensor_frame: str | None,
    max_gap_s: float,
) -> tuple[WrenchSamples, BagSource]:
    wrench_topics = [n for n, info in reader.topics.items() if info.msgtype == WRENCH_TYPE]
    if wrench_topic is None:
        if len(wrench_topics) != 1:
            raise DataFormatError(
                f"{path}: {'no' if not wrench_topics else 'several'} {WRENCH_TYPE} topics; "
                f"choose one with --wrench-topic; topics: {_topics_listing(reader)}"
            )
        wrench_topic = wrench_topics[0]
    if wrench_topic not in reader.topics:
        raise DataFormatError(f"{path}: no topic {wrench_topic}; topics: {_topics_listing(reader)}")
    if reader.topics[wrench_topic].msgtype != WRENCH_TYPE:
        raise DataFormatError(
            f"{path}: topic {wrench_topic} is {reader.topics[wrench_topic].msgtype}, "
            f"expected {WRENCH_TYPE}"
        )
    wrench_conns = [c for c in reader.connections if c.topic == wrench_topic]
    tf_conns = [c for c in reader.connections if c.topic in _TF_TOPICS and c.msgtype == _TF_TYPE]
    stamps: list[float] = []
    values: list[tuple[float, ...]] = []
    frames: set[str] = set()
    tf = _TfEdges()
    for conn, _, raw in reader.messages(connections=wrench_conns + tf_conns):
        msg = reader.deserialize(raw, conn.msgtype)
        if conn.topic == wrench_topic:
            h, w = msg.header, msg.wrench
            stamps.append(h.stamp.sec + h.stamp.nanosec * _NS)
            values.append((w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z))
            frames.add(_frame(h.frame_id))
        else:
            tf.add(msg, static=conn.topic == "/tf_static")
    if not stamps:
        raise DataFormatError(f"{path}: topic {wrench_topic} has no messages")
    if sensor_frame is None:
        if len(frames) != 1 or not next(iter(frames)):
            raise DataFormatError(
                f"{path}: the wrench messages' frame_id is {sorted(frames)!r}; give the "
                "sensor frame with --sensor-frame"
            )
        sensor_frame = next(iter(frames))
    sensor_frame = _frame(sensor_frame)
    if not tf.parent:
        raise DataFormatError(
            f"{path}: no TF (/tf, /tf_static) to orient the sensor frame {sensor_frame!r}; "
            f"topics: {_topics_listing(reader)}"
        )
    known = set(tf.parent) | set(tf.parent.values())
    if sensor_frame not in known:
        raise DataFormatError(
            f"{path}: no TF chain from {world_frame or 'the world'!r} to {sensor_frame!r}: the "
            f"sensor frame is not in TF; TF edges: {tf.describe()}"
        )
    up_sensor = tf.chain_to_root(sensor_frame)
    world = _frame(world_frame) if world_frame is not None else up_sensor[-1]
    up_world = tf.chain_to_root(world)
    if up_world[-1] != up_sensor[-1] or world == sensor_frame:
        raise DataFormatError(
            f"{path}: no TF chain from {world!r} to {sensor_frame!r}; TF edges: {tf.describe()}"
        )
    t = np.asarray(stamps)
    q_root_sensor = tf.rotation_to_root(sensor_frame, t, max_gap_s)
    q_root_world = tf.rotation_to_root(world, t, max_gap_s)
    q_world_root = q_root_world * np.array([1.0, -1.0, -1.0, -1.0])  # conjugate = inverse
    quat = _compose(q_world_root, q_root_sensor)
    n_without = int(np.sum(~np.isfinite(quat[:, 0])))
    if n_without == len(stamps):
        raise DataFormatError(
            f"{path}: TF between {world!r} and {sensor_frame!r} covers none of the "
            f"{len(stamps)} wrench stamps ({t.min():.6f}…{t.max():.6f} s)"
        )
    common = next(f for f in up_sensor if f in up_world)
    chain = tuple(
        up_world[: up_world.index(common)] + up_sensor[: up_sensor.index(common) + 1][::-1]
    )
    data = np.asarray(values, dtype=np.float64)
    samples = WrenchSamples(t, data[:, :3], data[:, 3:], quat)
    source = BagSource(path, wrench_topic, sensor_frame, world, chain, len(stamps), n_without)
    return samples, source
