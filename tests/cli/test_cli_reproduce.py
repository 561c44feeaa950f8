"""``heftkit reproduce``: a sweep on a fake simulator end to end, resume, and bad input as one
line with exit status 2."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "sweep"))

import sweep_fakes

from heftkit.cli import main
from heftkit.cli import reproduce as cli_reproduce
from heftkit.sweep.store import read_trials


@pytest.fixture(autouse=True)
def fake_sim(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(cli_reproduce.SIMULATORS, "statics", "sweep_fakes:FAKE")
    sweep_fakes.CALLS.clear()
    sweep_fakes.STOP_AT.clear()


def _err(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    return err


def test_reproduce_writes_everything_and_resumes(tmp_path: Path, capsys) -> None:
    out = tmp_path / "rep"
    assert main(["reproduce", "--out", str(out), "--jobs", "1", "--quiet"]) == 0
    stdout = capsys.readouterr().out
    assert "| cube | heftkit | 3 |" in stdout and "10 trials (10 run, 0 already finished)" in stdout
    for name in ("trials.csv", "table1.csv", "table1.md", "targets.csv", "fig9_wrench_norms.png"):
        assert (out / name).stat().st_size > 0
    assert len(list((out / "events").glob("*.jsonl"))) == 10
    assert (out / "events" / "rod_g1_s0_symmetric.jsonl").exists()
    before = (out / "trials.csv").read_bytes()
    sweep_fakes.CALLS.clear()
    assert main(["reproduce", "--out", str(out), "--jobs", "1", "--quiet", "--no-figures"]) == 0
    assert sweep_fakes.CALLS == []
    assert "10 trials (0 run, 10 already finished)" in capsys.readouterr().out
    assert (out / "trials.csv").read_bytes() == before


def test_objects_grasps_policy_seed(tmp_path: Path, capsys) -> None:
    out = tmp_path / "r"
    argv = [
        "reproduce",
        "--objects",
        "rod",
        "--grasps",
        "1",
        "--policy",
        "heftkit",
        "--seed",
        "5",
        "--out",
        str(out),
        "--jobs",
        "1",
        "--quiet",
        "--no-figures",
    ]
    assert main(argv) == 0
    rows = read_trials(out / "trials.csv")
    assert [(r.object, r.grasp, r.seed, r.policy) for r in rows] == [("rod", 0, 5, "heftkit")]


def test_object_file_alone_runs_only_the_file(tmp_path: Path) -> None:
    out = tmp_path / "r"
    argv = [
        "reproduce",
        "--object-file",
        "x.json",
        "--out",
        str(out),
        "--jobs",
        "1",
        "--quiet",
        "--no-figures",
        "--policy",
        "heftkit",
    ]
    assert main(argv) == 0
    assert {r.object for r in read_trials(out / "trials.csv")} == {"filed"}


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--objects", "sofa"], "unknown object 'sofa'; valid: cube, rod"),
        (["--grasps", "0"], "--grasps must be >= 1, got 0"),
        (["--jobs", "0"], "--jobs must be >= 1, got 0"),
        (["--policy", "greedy"], "unknown policy 'greedy'; valid: heftkit, symmetric"),
        (["--sim", "gazebo"], "invalid choice: 'gazebo'"),
    ],
)
def test_bad_input_is_one_line(tmp_path: Path, capsys, args: list[str], needle: str) -> None:
    err = _err(capsys, ["reproduce", "--out", str(tmp_path), "--quiet", *args])
    assert needle in err


def test_foreign_trials_csv_is_one_line(tmp_path: Path, capsys) -> None:
    (tmp_path / "trials.csv").write_text("name,value\nx,1\n")
    err = _err(capsys, ["reproduce", "--out", str(tmp_path), "--quiet", "--jobs", "1"])
    assert "trials.csv: line 1: not a heftkit trials.csv header" in err


def test_render_needs_the_mujoco_scene(tmp_path: Path, capsys) -> None:
    err = _err(capsys, ["reproduce", "--out", str(tmp_path), "--quiet", "--render"])
    assert "--render needs --sim mujoco (the statics simulator has no scene to render)" in err


def test_render_without_offscreen_gl_says_so_once_and_runs_without_frames(
    monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    import argparse

    # a back end MuJoCo refuses at import: the probe (a fresh interpreter) reports it
    monkeypatch.setenv("MUJOCO_GL", "no-such-gl")
    args = argparse.Namespace(render=True, sim="mujoco")
    assert cli_reproduce._render(args) is False
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith("heftkit reproduce: --render: ")
    assert "no-such-gl" in err and err.rstrip().endswith("frames skipped")


def test_render_where_offscreen_gl_works_plans_rendered_trials(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import argparse

    from heftkit.sweep.spec import plan_trials

    monkeypatch.setenv("MUJOCO_GL", "egl")
    assert cli_reproduce._render(argparse.Namespace(render=True, sim="mujoco")) is True
    assert cli_reproduce._render(argparse.Namespace(render=False, sim="mujoco")) is False
    plan = plan_trials([sweep_fakes.FAKE.builtin_object("rod")], render=True)
    assert plan and all(spec.render for spec in plan)
