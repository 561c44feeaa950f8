"""``heftkit estimate`` on real setups' recordings: bags, pose streams, gravity vectors, the
hand's own mass, the report frame, and the model options."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parents[1] / "io"))
from bag_writer import FORMATS, write_bag

from heftkit.cli import main
from heftkit.io._wrench_log import read_wrench_log, write_wrench_log

EXAMPLE = Path(__file__).parents[2] / "examples/data/example_log.csv"


def run(argv, capsys) -> dict:
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def bad(argv, capsys) -> str:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    err = capsys.readouterr().err
    assert exc.value.code == 2 and err.count("\n") == 1 and "Traceback" not in err
    return err


SAME = ("mass_kg", "mass_std_kg", "com_m", "com_cov_m2", "force_bias_n", "n_used", "n_rejected")


def _assert_same_estimate(a: dict, b: dict) -> None:
    for key in SAME:
        np.testing.assert_allclose(a[key], b[key], rtol=1e-9, atol=1e-12, err_msg=key)


@pytest.fixture(scope="module")
def clean_example():
    s = read_wrench_log(EXAMPLE)
    return s.subset(s.valid_mask)


@pytest.mark.parametrize("fmt", FORMATS)
def test_bag_estimate_is_identical_to_the_csv_estimate(
    tmp_path, capsys, clean_example, fmt
) -> None:
    s = clean_example
    csv = tmp_path / "log.csv"
    write_wrench_log(csv, s)
    bag = write_bag(tmp_path / "run", fmt, s.t_s, s.force_n, s.torque_nm, s.quat_world_sensor_wxyz)
    from_csv = run(["estimate", str(csv)], capsys)
    from_bag = run(
        ["estimate", str(bag), "--wrench-topic", "/ft/wrench", "--world-frame", "world"], capsys
    )
    _assert_same_estimate(from_bag, from_csv)
    assert from_bag["source"]["tf_chain"] == ["world", "base", "ft_sensor"]
    assert from_csv["source"] == {"kind": "csv", "path": str(csv)}


def test_separate_streams_estimate_like_the_combined_log(tmp_path, capsys, clean_example) -> None:
    s = clean_example
    csv = tmp_path / "log.csv"
    write_wrench_log(csv, s)
    wrench, poses = tmp_path / "wrench.csv", tmp_path / "poses.csv"
    w = np.column_stack([s.t_s, s.force_n, s.torque_nm])
    np.savetxt(wrench, w, delimiter=",", fmt="%.9g", header="t,fx,fy,fz,tx,ty,tz", comments="")
    # poses in another order, with a position column the reader ignores
    p = np.column_stack([s.t_s, np.zeros(len(s)), s.quat_world_sensor_wxyz])[::-1]
    np.savetxt(poses, p, delimiter=",", fmt="%.9g", header="t,x,qw,qx,qy,qz", comments="")
    a = run(["estimate", str(csv)], capsys)
    b = run(["estimate", str(wrench), "--poses", str(poses)], capsys)
    for key in ("mass_kg", "com_m", "n_used"):
        np.testing.assert_allclose(b[key], a[key], rtol=1e-7, err_msg=key)
    assert b["source"]["kind"] == "streams"


def test_bag_without_the_topic_exits_2_listing_topics(tmp_path, capsys, clean_example) -> None:
    s = clean_example
    bag = write_bag(
        tmp_path / "run",
        "ros1",
        s.t_s[:20],
        s.force_n[:20],
        s.torque_nm[:20],
        s.quat_world_sensor_wxyz[:20],
    )
    err = bad(["estimate", str(bag), "--wrench-topic", "/netft"], capsys)
    assert "no topic /netft" in err and "/ft/wrench (geometry_msgs/msg/WrenchStamped)" in err
    err = bad(["estimate", str(bag), "--world-frame", "map"], capsys)
    assert "no TF chain from 'map' to 'ft_sensor'" in err


def test_gravity_vector_in_a_tilted_world(tmp_path, capsys) -> None:
    log, truth = tmp_path / "log.csv", tmp_path / "truth.json"
    g = "--gravity=0,-9.81,0"  # a world frame with y up
    assert (
        main(
            [
                "simulate-log",
                g,
                "--mass",
                "9",
                "--com=0.1,-0.05,0.2",
                "--out",
                str(log),
                "--truth",
                str(truth),
            ]
        )
        == 0
    )
    capsys.readouterr()
    assert main(["estimate", str(log), g, "--out", str(tmp_path / "est.json")]) == 0
    est = json.loads((tmp_path / "est.json").read_text())
    assert est["mass_kg"] == pytest.approx(9.0, rel=2e-3)
    np.testing.assert_allclose(est["com_m"], [0.1, -0.05, 0.2], atol=3e-3)
    assert est["gravity_world_mps2"] == [0.0, -9.81, 0.0] and est["gravity_mps2"] == pytest.approx(
        9.81
    )
    # the default (−z) gravity reads the same log as a different, wrong payload (or refuses)
    wrong = _fit_or_none(log)
    assert wrong is None or abs(wrong["mass_kg"] - 9.0) > 0.5
    # next-pose answers in the same world: tilt axes are horizontal (⊥ gravity)
    pose = run(["next-pose", str(tmp_path / "est.json")], capsys)
    for cand in pose["candidates"]:
        if cand["tilt_deg"] > 0:
            assert abs(np.dot(cand["tilt_axis_world"], [0, 1, 0])) < 1e-9


def _fit_or_none(log) -> dict | None:
    out = Path(log).with_suffix(".default-gravity.json")
    try:
        main(["estimate", str(log), "--out", str(out)])
    except SystemExit:
        return None
    return json.loads(out.read_text())


def _simulate(tmp_path, name, mass, com, capsys, seed=0) -> Path:
    out = tmp_path / f"{name}.csv"
    assert (
        main(
            [
                "simulate-log",
                "--mass",
                str(mass),
                f"--com={com}",
                "--seed",
                str(seed),
                "--out",
                str(out),
            ]
        )
        == 0
    )
    capsys.readouterr()
    return out


def _combined(m1, c1, m2, c2):
    m = m1 + m2
    return m, (m1 * np.array(c1) + m2 * np.array(c2)) / m


def test_hand_given_or_calibrated_from_an_empty_hand_log(tmp_path, capsys) -> None:
    hand_m, hand_c = 1.8, [0.0, 0.01, -0.06]
    pay_m, pay_c = 7.5, [0.12, -0.03, -0.25]
    m, c = _combined(hand_m, hand_c, pay_m, pay_c)
    loaded = _simulate(tmp_path, "loaded", m, ",".join(map(str, c)), capsys, seed=1)
    empty = _simulate(tmp_path, "empty", hand_m, ",".join(map(str, hand_c)), capsys, seed=2)
    total = run(["estimate", str(loaded)], capsys)
    given = run(
        [
            "estimate",
            str(loaded),
            "--hand-mass",
            str(hand_m),
            f"--hand-com={','.join(map(str, hand_c))}",
        ],
        capsys,
    )
    calib = run(["estimate", str(loaded), "--hand-log", str(empty)], capsys)
    assert total["mass_kg"] == pytest.approx(m, rel=2e-3)
    for est in (given, calib):
        assert est["mass_kg"] == pytest.approx(pay_m, abs=4 * est["mass_std_kg"] + 1e-3)
        np.testing.assert_allclose(est["com_m"], pay_c, atol=5e-3)
        assert any("hand subtracted" in w for w in est["warnings"])
    assert calib["hand"]["source"] == "empty-hand log"
    assert calib["mass_std_kg"] > total["mass_std_kg"]  # the hand's own uncertainty adds
    # a hand heavier than everything measured leaves no payload: exit 2 naming it
    assert "no payload, or the hand model is wrong" in bad(
        ["estimate", str(loaded), "--hand-mass", "50"], capsys
    )


def test_report_in_the_hand_frame(tmp_path, capsys) -> None:
    log = _simulate(tmp_path, "log", 10.0, "0.1,0.05,-0.2", capsys)
    # hand frame 0.1 m along sensor z, rotated 90° about z
    pose = "--hand-pose=0,0,0.1,0.7071067811865476,0,0,0.7071067811865476"
    sensor = run(["estimate", str(log)], capsys)
    hand = run(["estimate", str(log), pose, "--frame", "hand"], capsys)
    c_s = np.array(sensor["com_m"])
    expected = np.array([c_s[1], -c_s[0], c_s[2] - 0.1])  # R_z(90°)ᵀ (c − p)
    np.testing.assert_allclose(hand["com_m"], expected, atol=1e-9)
    np.testing.assert_allclose(
        np.linalg.eigvalsh(hand["com_cov_m2"]), np.linalg.eigvalsh(sensor["com_cov_m2"]), rtol=1e-9
    )
    assert hand["frame"]["name"] == "hand" and sensor["frame"] == {"name": "sensor"}


def test_model_options_reach_the_fit_and_help_shows_defaults(tmp_path, capsys) -> None:
    log = _simulate(tmp_path, "log", 10.0, "0.1,0.05,-0.2", capsys)
    strict = run(["estimate", str(log), "--reject-sigma", "3", "--max-rate", "0.005"], capsys)
    loose = run(["estimate", str(log)], capsys)
    assert strict["n_used"] < loose["n_used"]
    # A prior 7 kg off the data makes the dwells disagree: accepted only on request.
    tight_prior = run(
        ["estimate", str(log), "--mass-prior=3,0.001", "--accept-implausible"], capsys
    )
    assert tight_prior["mass_kg"] == pytest.approx(3.0, abs=0.01)
    with pytest.raises(SystemExit):
        main(["estimate", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for needle in (
        "default 0,0,-9.80665",
        "default 0.3",
        "default 0.02",
        "default 10,100",
        "default 6.0",
        "default 0.01",
        "default 0.15",
        "default 0.5",
        "rad/s",
        "N·m",
    ):
        assert needle in text, needle
    assert "--force-noise must be a finite number > 0" in bad(
        ["estimate", str(log), "--force-noise", "-1"], capsys
    )
    assert "--gravity must be a finite, non-zero vector" in bad(
        ["estimate", str(log), "--gravity=0,0,0"], capsys
    )
    assert "not both" in bad(
        ["estimate", str(log), "--hand-mass", "1", "--hand-log", str(log)], capsys
    )


def test_building_the_parser_does_not_import_rosbags() -> None:
    code = "import sys, heftkit.cli as c; c.build_parser(); print('rosbags' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
