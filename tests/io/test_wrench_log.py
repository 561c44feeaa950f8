import numpy as np
import pytest

from heftkit import DataFormatError
from heftkit.io.wrench_log import LOG_COLUMNS, read_wrench_log, write_wrench_log
from heftkit.sim.logs import PayloadTruth, PoseSchedule, SensorNoise, simulate_log

HEADER = ",".join(LOG_COLUMNS)


def test_round_trip(tmp_path) -> None:
    log = simulate_log(
        PayloadTruth(8.0, np.array([0.1, 0, -0.1])),
        PoseSchedule(n_poses=2),
        SensorNoise(nan_rate=0.01),
        seed=1,
    )
    path = tmp_path / "log.csv"
    write_wrench_log(path, log.samples)
    back = read_wrench_log(path)
    np.testing.assert_allclose(back.force_n, log.samples.force_n, rtol=1e-8, equal_nan=True)
    np.testing.assert_allclose(
        back.quat_world_sensor_wxyz, log.samples.quat_world_sensor_wxyz, rtol=1e-8, equal_nan=True
    )
    assert int((~back.valid_mask).sum()) == int((~log.samples.valid_mask).sum()) > 0


def test_extra_columns_and_any_order(tmp_path) -> None:
    path = tmp_path / "log.csv"
    path.write_text("qw,qx,qy,qz,note,t,fx,fy,fz,tx,ty,tz\n1,0,0,0,hello,0.0,0,0,-98,0.1,0,0\n")
    s = read_wrench_log(path)
    assert s.force_n[0, 2] == -98.0 and s.torque_nm[0, 0] == 0.1


@pytest.mark.parametrize(
    ("content", "match"),
    [
        ("", "empty"),
        ("t,fx,fy,fz\n0,1,2,3\n", "missing column"),
        (HEADER + "\n", "no data rows"),
        (HEADER + "\n0,1,2,abc,0,0,0,1,0,0,0\n", r"line 2, column fz: not a number: 'abc'"),
        (HEADER + "\n0,1,2,3,0,0,0,2,0,0,0\n", "norm 2"),
    ],
)
def test_bad_files_raise_data_format_error(tmp_path, content, match) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(content)
    with pytest.raises(DataFormatError, match=match):
        read_wrench_log(path)
