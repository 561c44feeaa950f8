"""Write small ROS bags (ROS 1, ROS 2 sqlite3, ROS 2 MCAP) with rosbags' own writers.

A wrench topic (geometry_msgs/WrenchStamped in ``sensor_frame``) and TF: a static
``world → base`` rotation on /tf_static and a dynamic ``base → sensor_frame`` on /tf, so
that ``world → sensor`` composes to the given orientations.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

FORMATS = ("ros1", "sqlite3", "mcap")
R_WORLD_BASE = Rotation.from_rotvec([0.1, -0.2, 0.7])


def _store(fmt: str):
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    if fmt != "ros1":
        return get_typestore(Stores.ROS2_HUMBLE)
    ts = get_typestore(Stores.ROS1_NOETIC)  # ships no tf2_msgs: register TFMessage
    ts.register(
        get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage")
    )
    return ts


def write_bag(
    path: Path,
    fmt: str,
    t_s: np.ndarray,
    force_n: np.ndarray,
    torque_nm: np.ndarray,
    quat_world_sensor_wxyz: np.ndarray,
    *,
    sensor_frame: str = "ft_sensor",
    wrench_topic: str = "/ft/wrench",
    tf_t_s: np.ndarray | None = None,
    tf_quat_wxyz: np.ndarray | None = None,
    with_tf: bool = True,
    with_static: bool = True,
) -> Path:
    """Write the bag; ``tf_t_s`` (default: the wrench stamps) are the stamps of /tf, with
    ``tf_quat_wxyz`` the world → sensor orientations there (default: the wrench's nearest).

    Returns the path to pass to heftkit (the .bag file or the ROS 2 bag directory).
    """
    from rosbags.rosbag1 import Writer as Writer1
    from rosbags.rosbag2 import StoragePlugin
    from rosbags.rosbag2 import Writer as Writer2

    ts = _store(fmt)
    T = ts.types
    ros1 = fmt == "ros1"

    def header(t: float, frame: str):
        sec = int(np.floor(t))
        stamp = T["builtin_interfaces/msg/Time"](sec=sec, nanosec=round((t - sec) * 1e9))
        if ros1:
            return T["std_msgs/msg/Header"](seq=0, stamp=stamp, frame_id=frame)
        return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)

    V3, Q = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]

    def tf_msg(t: float, parent: str, child: str, rot: Rotation):
        w, x, y, z = rot.as_quat(scalar_first=True)
        tr = T["geometry_msgs/msg/Transform"](
            translation=V3(x=0.1, y=0.0, z=0.5), rotation=Q(x=x, y=y, z=z, w=w)
        )
        ts_msg = T["geometry_msgs/msg/TransformStamped"](
            header=header(t, parent), child_frame_id=child, transform=tr
        )
        return T["tf2_msgs/msg/TFMessage"](transforms=[ts_msg])

    ser = ts.serialize_ros1 if ros1 else ts.serialize_cdr
    tf_t = t_s if tf_t_s is None else tf_t_s
    R_ws = Rotation.from_quat(quat_world_sensor_wxyz, scalar_first=True)
    if tf_quat_wxyz is not None:
        R_ws = Rotation.from_quat(tf_quat_wxyz, scalar_first=True)
    elif tf_t_s is not None:
        idx = np.clip(np.searchsorted(t_s, tf_t), 0, len(t_s) - 1)
        R_ws = R_ws[idx]
    R_bs = R_WORLD_BASE.inv() * R_ws

    if ros1:
        out = path.with_suffix(".bag")
        writer = Writer1(out)
    else:
        out = path
        plugin = StoragePlugin.MCAP if fmt == "mcap" else StoragePlugin.SQLITE3
        writer = Writer2(out, version=9, storage_plugin=plugin)
    with writer:
        kw = {"typestore": ts}
        c_w = writer.add_connection(wrench_topic, "geometry_msgs/msg/WrenchStamped", **kw)
        c_tf = writer.add_connection("/tf", "tf2_msgs/msg/TFMessage", **kw)
        c_st = writer.add_connection("/tf_static", "tf2_msgs/msg/TFMessage", **kw)
        events = []
        for i, t in enumerate(t_s):
            f, tau = force_n[i], torque_nm[i]
            msg = T["geometry_msgs/msg/WrenchStamped"](
                header=header(t, sensor_frame),
                wrench=T["geometry_msgs/msg/Wrench"](
                    force=V3(x=f[0], y=f[1], z=f[2]), torque=V3(x=tau[0], y=tau[1], z=tau[2])
                ),
            )
            events.append((t, c_w, ser(msg, "geometry_msgs/msg/WrenchStamped")))
        if with_tf:
            base = "base" if with_static else "world"
            for i, t in enumerate(tf_t):
                rot = R_bs[i] if with_static else R_ws[i]
                events.append(
                    (t, c_tf, ser(tf_msg(t, base, sensor_frame, rot), "tf2_msgs/msg/TFMessage"))
                )
            if with_static:
                events.append(
                    (
                        tf_t[0],
                        c_st,
                        ser(
                            tf_msg(tf_t[0], "world", "base", R_WORLD_BASE), "tf2_msgs/msg/TFMessage"
                        ),
                    )
                )
        events.sort(key=lambda e: e[0])
        for t, conn, data in events:
            writer.write(conn, round(t * 1e9) + 1, data)
    return out
