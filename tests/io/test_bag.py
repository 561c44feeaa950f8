"""ROS bags of each format (written here with rosbags) read back as the same samples."""

from pathlib import Path

import numpy as np
import pytest
from bag_writer import FORMATS, write_bag

from heftkit.errors import DataFormatError
from heftkit.io._bag import read_bag
from heftkit.io._wrench_log import read_wrench_log

EXAMPLE = Path(__file__).parents[2] / "examples/data/example_log.csv"


@pytest.fixture(scope="module")
def example():
    s = read_wrench_log(EXAMPLE)
    return s.subset(s.valid_mask)


def _same_rotation(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.nanmax(np.abs(np.abs(np.sum(a * b, axis=1)) - 1.0)))


@pytest.mark.parametrize("fmt", FORMATS)
def test_each_format_round_trips_through_a_tf_chain(tmp_path, example, fmt) -> None:
    path = write_bag(
        tmp_path / "run",
        fmt,
        example.t_s,
        example.force_n,
        example.torque_nm,
        example.quat_world_sensor_wxyz,
    )
    samples, source = read_bag(path)
    assert source.tf_chain == ("world", "base", "ft_sensor") and source.n_without_pose == 0
    assert source.wrench_topic == "/ft/wrench" and source.sensor_frame == "ft_sensor"
    np.testing.assert_array_equal(samples.force_n, example.force_n)
    np.testing.assert_array_equal(samples.torque_nm, example.torque_nm)
    np.testing.assert_allclose(samples.t_s, example.t_s, atol=1e-9)
    assert _same_rotation(samples.quat_world_sensor_wxyz, example.quat_world_sensor_wxyz) < 1e-12


def test_tf_at_its_own_rate_is_slerped_to_the_wrench_stamps(tmp_path) -> None:
    from scipy.spatial.transform import Rotation

    t = np.arange(0.0, 2.0, 0.01)
    tf_t = np.arange(0.0, 2.0001, 0.1)  # TF at 10 Hz, wrench at 100 Hz
    rate = np.array([0.3, 0.1, 0.0])  # rad/s about a fixed axis: slerp is exact
    q_tf = Rotation.from_rotvec(np.outer(tf_t, rate)).as_quat(scalar_first=True)
    q = Rotation.from_rotvec(np.outer(t, rate)).as_quat(scalar_first=True)
    f = np.tile([0.0, 0.0, -98.0], (len(t), 1))
    path = write_bag(tmp_path / "run", "mcap", t, f, 0 * f, q, tf_t_s=tf_t, tf_quat_wxyz=q_tf)
    samples, source = read_bag(path)
    assert source.n_without_pose == 0
    assert _same_rotation(samples.quat_world_sensor_wxyz, q) < 1e-9
    # a TF gap longer than max_gap_s leaves those samples without a pose (NaN, invalid)
    samples, source = read_bag(path, max_gap_s=0.05)
    assert source.n_without_pose == len(t) - len(tf_t) + 1


@pytest.mark.parametrize("fmt", FORMATS)
def test_missing_topic_lists_what_is_there(tmp_path, example, fmt) -> None:
    path = write_bag(
        tmp_path / "run",
        fmt,
        example.t_s[:50],
        example.force_n[:50],
        example.torque_nm[:50],
        example.quat_world_sensor_wxyz[:50],
    )
    with pytest.raises(
        DataFormatError,
        match=r"no topic /wrist/ft; topics: .*/ft/wrench \(geometry_msgs/msg/WrenchStamped\).*/tf \(tf2_msgs/msg/TFMessage\)",
    ):
        read_bag(path, wrench_topic="/wrist/ft")


@pytest.mark.parametrize("fmt", FORMATS)
def test_missing_tf_chain_names_the_frames_and_lists_the_edges(tmp_path, example, fmt) -> None:
    path = write_bag(
        tmp_path / "run",
        fmt,
        example.t_s[:50],
        example.force_n[:50],
        example.torque_nm[:50],
        example.quat_world_sensor_wxyz[:50],
    )
    with pytest.raises(
        DataFormatError,
        match=r"no TF chain from 'odom' to 'ft_sensor'; TF edges: base→ft_sensor, world→base",
    ):
        read_bag(path, world_frame="odom")
    with pytest.raises(
        DataFormatError,
        match="no TF chain from 'the world' to 'gripper': the sensor frame is not in TF",
    ):
        read_bag(path, sensor_frame="gripper")


def test_bag_without_tf_says_so(tmp_path, example) -> None:
    path = write_bag(
        tmp_path / "run",
        "sqlite3",
        example.t_s[:50],
        example.force_n[:50],
        example.torque_nm[:50],
        example.quat_world_sensor_wxyz[:50],
        with_tf=False,
        with_static=False,
    )
    with pytest.raises(
        DataFormatError, match=r"no TF \(/tf, /tf_static\) to orient the sensor frame 'ft_sensor'"
    ):
        read_bag(path)


def test_tf_that_covers_no_wrench_stamp(tmp_path, example) -> None:
    n = 50
    path = write_bag(
        tmp_path / "run",
        "ros1",
        example.t_s[:n],
        example.force_n[:n],
        example.torque_nm[:n],
        example.quat_world_sensor_wxyz[:n],
        tf_t_s=example.t_s[:n] + 100.0,
    )
    with pytest.raises(DataFormatError, match="covers none of the 50 wrench stamps"):
        read_bag(path)


def test_not_a_bag(tmp_path) -> None:
    path = tmp_path / "junk.bag"
    path.write_bytes(b"#ROSBAG V2.0\n" + b"\x00garbage" * 20)
    with pytest.raises(DataFormatError, match="not a readable ROS bag"):
        read_bag(path)
    lone = tmp_path / "lone.mcap"
    lone.write_bytes(b"x")
    with pytest.raises(DataFormatError, match=r"beside metadata\.yaml"):
        read_bag(lone)
