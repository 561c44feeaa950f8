"""``heftkit reproduce --executor dask|local --workers N --scheduler ADDR`` end to end on the
fake simulator: a LocalCluster sweep writes the local pool's tables; bad combinations are one
line with exit status 2."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest
import sweep_fakes

from heftkit.cli import main
from heftkit.cli import reproduce as cli_reproduce

pytest.importorskip("distributed", reason="Dask is the optional [cluster] extra")

HERE = Path(__file__).resolve().parent


@pytest.fixture(autouse=True)
def fake_sim(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(cli_reproduce.SIMULATORS, "statics", "sweep_fakes:FAKE")
    # The cluster's worker processes import the fake simulator from this folder.
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(HERE), *sys.path]))


def _err(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    return err


@pytest.mark.slow
def test_dask_local_cluster_writes_the_local_pools_tables(tmp_path: Path, capsys) -> None:
    common = ["reproduce", "--sim", "statics", "--quiet", "--no-figures"]
    assert main([*common, "--out", str(tmp_path / "local"), "--workers", "2"]) == 0
    capsys.readouterr()
    argv = [*common, "--out", str(tmp_path / "dask"), "--executor", "dask", "--workers", "2"]
    assert main(argv) == 0
    assert "10 trials (10 run, 0 already finished) on 2 worker(s)" in capsys.readouterr().out
    for name in ("trials.csv", "table1.csv", "targets.csv"):
        assert (tmp_path / "dask" / name).read_bytes() == (tmp_path / "local" / name).read_bytes()
    assert len(list((tmp_path / "dask" / "events").glob("*.jsonl"))) == 10
    sweep_fakes.CALLS.clear()


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (
            ["--scheduler", "tcp://127.0.0.1:9"],
            "--scheduler tcp://127.0.0.1:9 needs --executor dask",
        ),
        (["--workers", "0"], "--workers must be >= 1, got 0"),
        (["--workers", "2", "--jobs", "1"], "--workers 2 and --jobs 1 disagree"),
        (
            ["--executor", "dask", "--scheduler", "tcp://127.0.0.1:9", "--workers", "2"],
            "has its own workers",
        ),
        (["--executor", "ray"], "invalid choice: 'ray'"),
    ],
)
def test_bad_executor_options_are_one_line(
    tmp_path: Path, capsys, args: list[str], needle: str
) -> None:
    assert needle in _err(
        capsys, ["reproduce", "--sim", "statics", "--out", str(tmp_path), "--quiet", *args]
    )
