import json

import numpy as np
import pytest

from heftkit.cli import main
from heftkit.io._wrench_log import LOG_COLUMNS


def run(argv, capsys):
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def bad(argv, capsys) -> str:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    err = capsys.readouterr().err
    assert exc.value.code == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    return err


def test_simulate_then_estimate_round_trip(tmp_path, capsys) -> None:
    log, truth_path, est_path = tmp_path / "log.csv", tmp_path / "truth.json", tmp_path / "est.json"
    code, _, _ = run(
        [
            "simulate-log",
            "--mass",
            "17.5",
            "--com",
            "0.2,-0.1,-0.35",
            "--kicks",
            "2",
            "--spike-rate",
            "0.003",
            "--nan-rate",
            "0.003",
            "--seed",
            "4",
            "--out",
            str(log),
            "--truth",
            str(truth_path),
        ],
        capsys,
    )
    assert code == 0
    assert run(["estimate", str(log), "--out", str(est_path)], capsys)[0] == 0
    est, truth = json.loads(est_path.read_text()), json.loads(truth_path.read_text())
    for key in (
        "mass_kg",
        "mass_std_kg",
        "com_m",
        "com_cov_m2",
        "force_bias_n",
        "torque_bias_nm",
        "n_samples",
        "n_used",
        "n_rejected",
        "warnings",
    ):
        assert key in est
    assert abs(est["mass_kg"] - truth["mass_kg"]) / truth["mass_kg"] < 0.005
    assert np.linalg.norm(np.subtract(est["com_m"], truth["com_m"])) < 0.005
    np.testing.assert_allclose(est["force_bias_n"], truth["force_bias_n"], atol=0.1)
    assert est["n_rejected"] == est["n_samples"] - est["n_used"] > 0
    # next-pose reads it back
    code, out, _ = run(["next-pose", str(est_path), "--max-tilt-deg", "25"], capsys)
    pose = json.loads(out)
    assert code == 0 and pose["tilt_deg"] <= 25 and len(pose["quat_world_sensor_wxyz"]) == 4


def test_stdout_and_bias_none(tmp_path, capsys) -> None:
    log = tmp_path / "log.csv"
    run(
        ["simulate-log", "--force-bias", "0,0,0", "--torque-bias", "0,0,0", "--out", str(log)],
        capsys,
    )
    code, out, _ = run(["estimate", str(log), "--bias", "none", "--gravity", "9.80665"], capsys)
    est = json.loads(out)
    assert (
        code == 0
        and est["force_bias_n"] is None
        and est["mass_kg"] == pytest.approx(12.0, rel=1e-3)
    )


@pytest.mark.parametrize(
    ("content", "needle"),
    [
        ("", "empty"),
        ("t,fx\n0,1\n", "missing column"),
        (",".join(LOG_COLUMNS) + "\n0,1,x,3,0,0,0,1,0,0,0\n", "not a number"),
        (
            ",".join(LOG_COLUMNS) + "\n0,nan,1,3,0,0,0,1,0,0,0\n1,1,nan,3,0,0,0,1,0,0,0\n",
            "none of the 2 samples",
        ),
        (",".join(LOG_COLUMNS) + "\n0,1,1,3,0,0,0,0.5,0,0,0\n", "norm"),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, content, needle) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(content)
    assert needle in bad(["estimate", str(path)], capsys)


def test_bad_arguments_exit_2(tmp_path, capsys) -> None:
    assert "bias" in bad(["estimate", "x.csv", "--bias", "maybe"], capsys)
    assert "No such file" in bad(["estimate", str(tmp_path / "missing.csv")], capsys)
    assert "--com" in bad(
        ["simulate-log", "--com", "1,2", "--out", str(tmp_path / "l.csv")], capsys
    )


EXAMPLE_LOG = "examples/data/example_log.csv"


def _example_lines() -> list[str]:
    from pathlib import Path

    return (Path(__file__).parents[2] / EXAMPLE_LOG).read_text().splitlines()


@pytest.mark.parametrize("n_rows", [2, 3, 5, 10, 15])
def test_logs_shorter_than_the_disturbance_window_estimate(tmp_path, capsys, n_rows) -> None:
    path = tmp_path / "short.csv"
    path.write_text("\n".join(_example_lines()[: n_rows + 1]) + "\n")
    # an estimate, or (too few usable samples) one line and exit 2: never a traceback
    try:
        code, out, _ = run(["estimate", str(path)], capsys)
    except SystemExit as exc:
        err = capsys.readouterr().err
        assert exc.code == 2 and err.count("\n") == 1 and "samples" in err
        return
    est = json.loads(out)
    assert code == 0 and est["n_samples"] == n_rows and np.isfinite(est["mass_kg"])


@pytest.mark.parametrize(
    ("transform", "needle"),
    [
        (lambda b: b[:40] + b"\xb0\xe9" + b[40:], "not UTF-8"),
        (lambda b: b"\x00\x00" + b, "binary"),
        (lambda b: b.replace(b"\n0.01,1.53162427,", b"\n0.01,1e300,", 1), "line 3, column fx"),
    ],
)
def test_unreadable_logs_exit_2(tmp_path, capsys, transform, needle) -> None:
    from pathlib import Path

    raw = (Path(__file__).parents[2] / EXAMPLE_LOG).read_bytes()
    path = tmp_path / "bad.csv"
    path.write_bytes(transform(raw))
    assert needle in bad(["estimate", str(path)], capsys)


def test_gzip_and_bom_logs_estimate_like_the_plain_log(tmp_path, capsys) -> None:
    import gzip
    from pathlib import Path

    raw = (Path(__file__).parents[2] / EXAMPLE_LOG).read_bytes()
    outs = []
    for name, data in [
        ("a.csv", raw),
        ("b.csv.gz", gzip.compress(raw)),
        ("c.csv", b"\xef\xbb\xbf" + raw),
    ]:
        (tmp_path / name).write_bytes(data)
        code, out, _ = run(["estimate", str(tmp_path / name)], capsys)
        assert code == 0
        outs.append(json.loads(out)["mass_kg"])
    assert outs[0] == outs[1] == outs[2]
