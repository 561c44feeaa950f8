"""``heftkit simulate-probe``: bad options are refused in the user's own terms."""

from __future__ import annotations

from pathlib import Path

import pytest

from heftkit.cli import main


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--free-rays", "-1"], "--free-rays must be >= 0, got -1"),
        (["--normal-noise-deg", "-5"], "--normal-noise-deg must be finite and >= 0, got -5"),
        (["--normal-noise-deg", "nan"], "--normal-noise-deg must be finite and >= 0, got nan"),
        (
            ["--position-noise-m", "-0.002"],
            "--position-noise-m must be finite and >= 0, got -0.002",
        ),
        (["--contacts", "0"], "--contacts must be >= 1, got 0"),
    ],
)
def test_bad_options_exit_2_naming_the_flag(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], match: str
) -> None:
    out = tmp_path / "c.csv"
    with pytest.raises(SystemExit) as exc:
        main(["simulate-probe", "box", "--out", str(out), *args])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and match in err, err
    assert "ProbeConfig" not in err and "rad" not in err
    assert not out.exists()
