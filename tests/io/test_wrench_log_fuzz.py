"""Hypothesis over the LOG.csv reader: whatever the bytes, only heftkit's own errors."""

import gzip

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from heftkit.errors import HeftkitError
from heftkit.io._wrench_log import LOG_COLUMNS, iter_wrench_log, read_wrench_log

CELL = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64).map(repr),
    st.integers(-(10**400), 10**400).map(str),
    st.sampled_from(
        ["", "nan", "NA", " 1 ", '"2"', "1_0", "1e309", "-0", "0x10", "°", "é", "\x00"]
    ),
    st.text(max_size=8),
)


@st.composite
def csv_bytes(draw: st.DrawFn) -> bytes:
    header = list(LOG_COLUMNS)
    if draw(st.booleans()):
        header = draw(st.permutations(header))
    if draw(st.booleans()):
        header = header[: draw(st.integers(0, len(header)))] + draw(
            st.lists(st.text(max_size=4), max_size=3)
        )
    rows = draw(
        st.lists(st.lists(CELL, min_size=0, max_size=len(header) + 3), min_size=0, max_size=20)
    )
    # mostly well-formed rows, so the parser gets past the header often
    if draw(st.booleans()):
        rows += [[draw(st.floats(-200, 200).map(repr)) for _ in range(7)] + ["1", "0", "0", "0"]]
    end = draw(st.sampled_from(["\n", "\r\n", "\r"]))
    text = end.join(",".join(r) for r in [header, *rows])
    encoding = draw(st.sampled_from(["utf-8", "utf-8-sig", "latin-1", "utf-16", "cp1252"]))
    data = text.encode(encoding, errors="replace")
    if draw(st.booleans()):
        cut = draw(st.integers(0, len(data)))
        data = data[:cut]
    if draw(st.integers(0, 4)) == 0:
        data = gzip.compress(data)
        if draw(st.booleans()):
            data = data[: draw(st.integers(0, len(data)))]
    return data


def _read_all(path) -> None:
    try:
        s = read_wrench_log(path)
        assert np.all(np.isfinite(s.force_n) | np.isnan(s.force_n))
    except HeftkitError:
        pass
    try:
        for part in iter_wrench_log(path, chunk_bytes=64):
            assert len(part) >= 1
    except HeftkitError:
        pass


@settings(
    max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(data=st.one_of(st.binary(max_size=400), csv_bytes()))
def test_reader_raises_only_heftkit_errors(tmp_path, data: bytes) -> None:
    path = tmp_path / "log.csv"
    path.write_bytes(data)
    _read_all(path)  # anything else (UnicodeDecodeError, csv.Error, IndexError …) fails
