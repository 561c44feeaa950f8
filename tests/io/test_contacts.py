"""CONTACTS.csv: the documented contract, each bad input named by line, a lossless round trip."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from heftkit.errors import DataFormatError, InsufficientDataError, ShapeError
from heftkit.io._contacts import (
    CONTACT_COLUMNS,
    SEGMENT_END_COLUMNS,
    ContactSet,
    format_contacts,
    parse_contacts,
    read_contacts,
    write_contacts,
)

GOOD = """x,y,z,nx,ny,nz,kind
0.1,0,0,1,0,0,contact
-0.1,0,0,-1,0,0,contact
0,0.1,0,0,1,0,contact
0,0,0.1,0,0,1,contact
0.5,0.5,0.5,,,,free
"""


def _body(*rows: str) -> str:
    return "\n".join(["x,y,z,nx,ny,nz,kind", *rows]) + "\n"


CONTACTS4 = [
    "0.1,0,0,1,0,0,contact",
    "-0.1,0,0,-1,0,0,contact",
    "0,0.1,0,0,1,0,contact",
    "0,0,0.1,0,0,1,contact",
]


def test_reads_contacts_and_free_points(tmp_path: Path) -> None:
    path = tmp_path / "c.csv"
    path.write_text(GOOD)
    data = read_contacts(path)
    assert data.n_contacts == 4 and data.n_free == 1
    assert np.array_equal(data.contacts_m[0], [0.1, 0, 0])
    assert np.array_equal(data.normals[1], [-1, 0, 0])
    assert np.array_equal(data.free_m, [[0.5, 0.5, 0.5]])


def test_extra_columns_any_order_case_and_blank_lines_are_accepted() -> None:
    text = (
        "kind, NX,ny,nz,x,y,z,stamp\n"
        "contact,1,0,0,0.1,0,0,1\n\n"
        "Contact,-1,0,0,-0.1,0,0,2\n"
        "contact,0,1,0,0,0.1,0,3\n"
        "contact,0,0,1,0,0,0.1,4\n"
        "free,0,0,0,1,2,3,5\n"
    )
    data = parse_contacts(text)
    assert np.array_equal(data.contacts_m[1], [-0.1, 0, 0])
    assert np.array_equal(data.normals[0], [1, 0, 0])
    assert np.array_equal(data.free_m, [[1, 2, 3]])  # normals on free rows are ignored


@pytest.mark.parametrize(
    ("text", "error", "match"),
    [
        ("", DataFormatError, "empty file"),
        ("x,y,z,nx,ny,kind\n" + "1,0,0,1,0,contact\n", DataFormatError, "missing column.*nz"),
        (
            _body(*CONTACTS4, "1,2,3,,,,outside"),
            DataFormatError,
            "line 6.*'outside'.*contact, free",
        ),
        (_body(*CONTACTS4[:3], "0,0,0.1,0,0,2,contact"), DataFormatError, "line 5.*length 2"),
        (
            _body("0.1,0,0,,,,contact", *CONTACTS4[1:]),
            DataFormatError,
            "line 2.*without a full normal",
        ),
        (_body("0.1,0,0,1,0,,contact", *CONTACTS4[1:]), DataFormatError, "line 2.*normal"),
        (
            _body(*CONTACTS4[:2], "nan,0.1,0,0,1,0,contact", CONTACTS4[3]),
            DataFormatError,
            "line 4.*'x'.*finite",
        ),
        (_body(*CONTACTS4, "1,abc,3,,,,free"), DataFormatError, "line 6.*'y'.*not a number"),
        (_body(*CONTACTS4, "1,2,inf,,,,free"), DataFormatError, "line 6.*'z'.*finite"),
        (_body(*CONTACTS4, "1,2"), DataFormatError, "line 6.*2 field"),
        (
            _body(*CONTACTS4[:3], "1,1,1,,,,free"),
            InsufficientDataError,
            "3 contact row.*at least 4",
        ),
    ],
)
def test_bad_input_is_named(text: str, error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        parse_contacts(text)


def test_normal_tolerance_is_relative_1e3() -> None:
    ok = _body(*CONTACTS4[:3], "0,0,0.1,0,0,1.0009,contact")
    bad = _body(*CONTACTS4[:3], "0,0,0.1,0,0,1.0011,contact")
    assert parse_contacts(ok).normals[3, 2] == 1.0009
    with pytest.raises(DataFormatError, match="line 5"):
        parse_contacts(bad)


def test_missing_file_is_an_os_error(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        read_contacts(tmp_path / "nope.csv")


_coords = arrays(
    np.float64,
    st.tuples(st.integers(4, 12), st.just(3)),
    elements=st.floats(-10, 10, allow_nan=False, width=64),
)


@settings(max_examples=30, deadline=None)
@given(
    points=_coords,
    free=arrays(
        np.float64,
        st.tuples(st.integers(0, 5), st.just(3)),
        elements=st.floats(-1e3, 1e3, allow_nan=False),
    ),
    seed=st.integers(0, 1000),
)
def test_round_trip_is_lossless(points: np.ndarray, free: np.ndarray, seed: int) -> None:
    normals = np.random.default_rng(seed).normal(size=points.shape)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    text = format_contacts(points, normals, free)
    assert text.splitlines()[0] == ",".join(CONTACT_COLUMNS)
    back = parse_contacts(text)
    assert np.array_equal(back.contacts_m, points)
    assert np.array_equal(back.normals, normals)
    assert np.array_equal(back.free_m, free.reshape(-1, 3))


def test_write_is_atomic_and_reads_back(tmp_path: Path) -> None:
    path = tmp_path / "sub" / "c.csv"
    data = parse_contacts(GOOD)
    write_contacts(path, data)
    assert read_contacts(path).n_free == 1
    assert [p.name for p in path.parent.iterdir()] == ["c.csv"]  # no temporary left behind
    with pytest.raises(ShapeError):
        write_contacts(path, np.zeros((4, 3)), np.zeros((3, 3)))
    assert read_contacts(path).n_contacts == 4  # the failed write left the old file intact


def test_contact_set_validates_shapes() -> None:
    with pytest.raises(ShapeError, match="contacts_m"):
        ContactSet(np.zeros((4, 2)), np.zeros((4, 3)), np.zeros((0, 3)))
    empty_free = ContactSet(np.zeros((4, 3)), np.zeros((4, 3)), np.array([]))
    assert empty_free.free_m.shape == (0, 3)


def test_a_utf8_byte_order_mark_is_read_like_plain_utf8(tmp_path: Path) -> None:
    """Spreadsheet exports start with a BOM; it used to glue onto the first column's name
    ("missing column(s) x")."""
    path = tmp_path / "bom.csv"
    path.write_bytes(b"\xef\xbb\xbf" + GOOD.encode())
    data = read_contacts(path)
    assert data.n_contacts == 4 and data.n_free == 1
    assert np.array_equal(parse_contacts("\ufeff" + GOOD).contacts_m, data.contacts_m)


@pytest.mark.parametrize(
    ("payload", "match"),
    [
        (b"\xff" + GOOD.encode(), r"not UTF-8 text \(byte 0xff at offset 0\)"),
        (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", r"NUL byte at offset 8"),
        (GOOD.encode("latin-1") + "0.2,0,0,1,0,0,contact # é\n".encode("latin-1"), "0xe9"),
    ],
)
def test_binary_or_non_utf8_files_raise_a_named_error_with_the_file(
    tmp_path: Path, payload: bytes, match: str
) -> None:
    path = tmp_path / "bad.csv"
    path.write_bytes(payload)
    with pytest.raises(DataFormatError, match=match) as info:
        read_contacts(path)
    assert str(path) in str(info.value)


def test_a_nan_row_names_the_file_and_line(tmp_path: Path) -> None:
    path = tmp_path / "nan.csv"
    path.write_text(_body(*CONTACTS4, "nan,0,0,1,0,0,contact"))
    with pytest.raises(DataFormatError, match=rf"{path.name} line 6: column 'x' is not finite"):
        read_contacts(path)


def _seg_body(*rows: str) -> str:
    ends = [f"{r},,," for r in CONTACTS4]
    return "\n".join(["x,y,z,nx,ny,nz,kind,x_end,y_end,z_end", *ends, *rows]) + "\n"


def test_free_segments_are_read_with_their_far_ends() -> None:
    data = parse_contacts(_seg_body("0.5,0.5,0.5,,,,free_segment,0.6,0.7,0.8", "1,2,3,,,,FREE,,,"))
    assert data.n_free_segments == 1 and data.n_free == 1
    assert np.array_equal(data.free_segments_m, [[[0.5, 0.5, 0.5], [0.6, 0.7, 0.8]]])
    # files without segments need no end columns, and have none
    plain = parse_contacts(GOOD)
    assert plain.free_segments_m.shape == (0, 2, 3)
    assert format_contacts(plain).splitlines()[0] == ",".join(CONTACT_COLUMNS)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (
            _body(*CONTACTS4, "0,0,0,,,,free_segment"),
            r"line 6: a free_segment row needs the column\(s\) x_end, y_end, z_end",
        ),
        (_seg_body("0,0,0,,,,free_segment,1,nan,0"), r"line 6: .*y_end"),
        (_seg_body("0,0,0,,,,free_segment,1,,0"), r"line 6: .*y_end"),
    ],
)
def test_bad_free_segments_are_named(text: str, match: str) -> None:
    with pytest.raises(DataFormatError, match=match):
        parse_contacts(text)


@settings(max_examples=30, deadline=None)
@given(
    points=_coords,
    segments=arrays(
        np.float64,
        st.tuples(st.integers(1, 5), st.just(2), st.just(3)),
        elements=st.floats(-1e3, 1e3, allow_nan=False),
    ),
)
def test_free_segments_round_trip_bit_exact(points: np.ndarray, segments: np.ndarray) -> None:
    normals = np.tile([0.0, 0.0, 1.0], (len(points), 1))
    data = ContactSet(points, normals, np.zeros((1, 3)), segments)
    text = format_contacts(data)
    assert text.splitlines()[0] == ",".join([*CONTACT_COLUMNS, *SEGMENT_END_COLUMNS])
    back = parse_contacts(text)
    assert np.array_equal(back.free_segments_m, segments)
    assert np.array_equal(back.contacts_m, points) and back.n_free == 1


def test_contact_set_checks_the_segments_shape() -> None:
    with pytest.raises(ShapeError, match=r"free_segments_m must have shape \(n, 2, 3\)"):
        ContactSet(
            np.zeros((4, 3)), np.tile([1.0, 0, 0], (4, 1)), np.zeros((0, 3)), np.zeros((2, 3))
        )
