import numpy as np
import pytest

from heftkit import DataFormatError
from heftkit.io._wrench_log import LOG_COLUMNS, read_wrench_log, write_wrench_log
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


EXAMPLE = "examples/data/example_log.csv"


def _example_bytes() -> bytes:
    from pathlib import Path

    return (Path(__file__).parents[2] / EXAMPLE).read_bytes()


def test_gzip_bom_and_crlf_read_the_same_as_plain_utf8(tmp_path) -> None:
    import gzip

    raw = _example_bytes()
    plain = tmp_path / "plain.csv"
    plain.write_bytes(raw)
    variants = {
        "gz.csv.gz": gzip.compress(raw),
        "bom.csv": b"\xef\xbb\xbf" + raw,
        "crlf.csv": raw.replace(b"\n", b"\r\n"),
    }
    ref = read_wrench_log(plain)
    assert len(ref) == 2800
    for name, data in variants.items():
        path = tmp_path / name
        path.write_bytes(data)
        back = read_wrench_log(path)
        np.testing.assert_array_equal(back.force_n, ref.force_n)
        np.testing.assert_array_equal(back.t_s, ref.t_s)


def test_small_chunks_give_the_same_samples_and_the_same_errors(tmp_path) -> None:
    from heftkit.io._text import read_numeric_table
    from heftkit.io._wrench_log import LOG_LIMITS, iter_wrench_log

    path = tmp_path / "log.csv"
    path.write_bytes(_example_bytes())
    whole = read_numeric_table(path, LOG_COLUMNS, LOG_LIMITS).data
    small = read_numeric_table(path, LOG_COLUMNS, LOG_LIMITS, chunk_bytes=997).data
    np.testing.assert_array_equal(small, whole)
    parts = list(iter_wrench_log(path, chunk_bytes=4096))
    assert len(parts) > 10
    np.testing.assert_array_equal(np.concatenate([p.force_n for p in parts]), whole[:, 1:4])
    # a bad cell deep in the file is named by its line whatever the chunking
    lines = _example_bytes().split(b"\n")
    lines[2000] = lines[2000].replace(b",", b",oops", 1)
    path.write_bytes(b"\n".join(lines))
    for chunk in (997, 1 << 20):
        with pytest.raises(DataFormatError, match="line 2001, column fx: not a number: 'oops"):
            read_numeric_table(path, LOG_COLUMNS, LOG_LIMITS, chunk_bytes=chunk)


@pytest.mark.parametrize(
    ("data", "match"),
    [
        (b"\x00\x01\x02binary\x00" * 50, "binary file"),
        ("t,fx\n0,1\n".encode("utf-16"), "UTF-16"),
        (
            HEADER.encode() + b"\n0,1,2,3,0,0,0,1,0,0,0\n1,\xb0,2,3,0,0,0,1,0,0,0\n",
            r"line 3: not UTF-8 text \(byte 0xb0",
        ),
        (
            HEADER.encode() + b"\n0,1e300,2,3,0,0,0,1,0,0,0\n",
            "line 2, column fx: value 1e.300 exceeds the limit",
        ),
        (
            HEADER.encode() + b"\n0,1,2,3,0,0,-1e400,1,0,0,0\n",
            "line 2, column tz: value -inf is infinite",
        ),
        (HEADER.encode() + b"\n0,1,2,3,0,0,0,1e300,0,0,0\n", "column qw: value 1e.300 exceeds"),
        (HEADER.encode() + b"\n1e20,1,2,3,0,0,0,1,0,0,0\n", "column t: value 1e.20 exceeds"),
        (HEADER.encode() + b"\n0,1_0,2,3,0,0,0,1,0,0,0\n", "not a number: '1_0'"),
        (b"\x1f\x8b\x08\x00garbage", "gzip"),
        (b"\n\n  \n", "empty"),
        (b"t," * 600_000, "longer than"),
    ],
)
def test_unreadable_files_name_the_problem(tmp_path, data, match) -> None:
    path = tmp_path / "bad.csv"
    path.write_bytes(data)
    with pytest.raises(DataFormatError, match=match):
        read_wrench_log(path)


def test_bom_header_finds_column_t(tmp_path) -> None:
    path = tmp_path / "bom.csv"
    path.write_bytes(b"\xef\xbb\xbf" + HEADER.encode() + b"\n0,1,2,3,0,0,0,1,0,0,0\n")
    assert read_wrench_log(path).t_s.tolist() == [0.0]


def test_short_rows_quotes_and_blank_lines(tmp_path) -> None:
    path = tmp_path / "log.csv"
    path.write_text(HEADER + '\n\n"0",1,2,3,0,0,0,1,0,0,0\n1,1,2,3\n\n')
    s = read_wrench_log(path)
    assert len(s) == 2 and s.force_n[0].tolist() == [1, 2, 3]
    assert np.isnan(s.quat_world_sensor_wxyz[1]).all()
