import json

import numpy as np
import pytest

from heftkit.cli import main
from heftkit.io.wrench_log import LOG_COLUMNS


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
