"""heftkit.io: every reader and writer the CLI uses, from one import path."""

import subprocess
import sys

import heftkit.io as io

PUBLIC = {
    "ContactSet",
    "EstimateDocument",
    "Recording",
    "RecordingOptions",
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_json",
    "atomic_write_text",
    "iter_wrench_log",
    "read_contacts",
    "read_estimate_document",
    "read_estimate_json",
    "read_recording",
    "read_wrench_log",
    "write_contacts",
    "write_urdf",
    "write_wrench_log",
    "write_yaml",
}


def test_all_is_pinned() -> None:
    assert set(io.__all__) == PUBLIC
    assert len(io.__all__) == len(set(io.__all__))


def test_every_name_resolves_and_is_documented() -> None:
    for name in io.__all__:
        obj = getattr(io, name)
        assert obj.__doc__, name


def test_unknown_name_is_an_attribute_error() -> None:
    try:
        io.read_everything  # noqa: B018
    except AttributeError as exc:
        assert "read_everything" in str(exc)
    else:
        raise AssertionError("expected AttributeError")


def test_import_is_lazy() -> None:
    code = (
        "import sys, heftkit.io; print('heftkit.io._bag' in sys.modules, 'rosbags' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


def test_all_matches_the_lazy_table() -> None:
    assert set(io.__all__) == set(io._WHERE)
