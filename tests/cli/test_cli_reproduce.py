"""``heftkit reproduce``: a sweep on a fake simulator end to end, resume, and bad input as one
line with exit status 2; the trials a plain run plans (MuJoCo's short sweep), ``--full`` and
``--grasps`` on the real backends, planned without running them.

The fake simulator stands in for ``--sim statics``, so every test that runs a sweep names
``--sim statics``: the default (MuJoCo) would run real physics."""

import argparse
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "sweep"))

import sweep_fakes

from heftkit.cli import build_parser, main
from heftkit.cli import reproduce as cli_reproduce
from heftkit.sweep.backend import Backend
from heftkit.sweep.mujoco import MUJOCO
from heftkit.sweep.spec import TrialSpec
from heftkit.sweep.statics import PAPER_OBJECTS
from heftkit.sweep.store import read_trials

#: The simulator the tests that run a sweep name: the fake one, registered as ``statics``.
STATICS = ["--sim", "statics"]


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
    assert main(["reproduce", *STATICS, "--out", str(out), "--jobs", "1", "--quiet"]) == 0
    stdout = capsys.readouterr().out
    assert "| cube | heftkit | 3 |" in stdout and "10 trials (10 run, 0 already finished)" in stdout
    for name in ("trials.csv", "table1.csv", "table1.md", "targets.csv", "fig9_wrench_norms.png"):
        assert (out / name).stat().st_size > 0
    assert len(list((out / "events").glob("*.jsonl"))) == 10
    assert (out / "events" / "rod_g1_s0_symmetric.jsonl").exists()
    before = (out / "trials.csv").read_bytes()
    sweep_fakes.CALLS.clear()
    assert (
        main(["reproduce", *STATICS, "--out", str(out), "--jobs", "1", "--quiet", "--no-figures"])
        == 0
    )
    assert sweep_fakes.CALLS == []
    assert "10 trials (0 run, 10 already finished)" in capsys.readouterr().out
    assert (out / "trials.csv").read_bytes() == before


def test_objects_grasps_policy_seed(tmp_path: Path, capsys) -> None:
    out = tmp_path / "r"
    argv = [
        "reproduce",
        *STATICS,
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
        *STATICS,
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
    err = _err(capsys, ["reproduce", *STATICS, "--out", str(tmp_path), "--quiet", *args])
    assert needle in err


def test_foreign_trials_csv_is_one_line(tmp_path: Path, capsys) -> None:
    (tmp_path / "trials.csv").write_text("name,value\nx,1\n")
    err = _err(capsys, ["reproduce", *STATICS, "--out", str(tmp_path), "--quiet", "--jobs", "1"])
    assert "trials.csv: line 1: not a heftkit trials.csv header" in err


def test_render_needs_the_mujoco_scene(tmp_path: Path, capsys) -> None:
    err = _err(capsys, ["reproduce", *STATICS, "--out", str(tmp_path), "--quiet", "--render"])
    assert "--render needs --sim mujoco (the statics simulator has no scene to render)" in err


def test_render_without_offscreen_gl_says_so_once_and_runs_without_frames(
    monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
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
    from heftkit.sweep.spec import plan_trials

    monkeypatch.setenv("MUJOCO_GL", "egl")
    assert cli_reproduce._render(argparse.Namespace(render=True, sim="mujoco")) is True
    assert cli_reproduce._render(argparse.Namespace(render=False, sim="mujoco")) is False
    plan = plan_trials([sweep_fakes.FAKE.builtin_object("rod")], render=True)
    assert plan and all(spec.render for spec in plan)


# ------------------------------------------------- what a run plans (issue 10 §4: the default)
def _planned(argv: list[str]) -> tuple[Backend, list[TrialSpec]]:
    """The backend and trials ``heftkit reproduce ARGV`` would run (nothing runs)."""
    args = build_parser().parse_args(["reproduce", *argv])
    return cli_reproduce.plan_sweep(args)


def _grasps(backend: Backend) -> dict[str, int]:
    return {name: backend.builtin_object(name).n_grasps for name in backend.object_names()}


def test_a_mujoco_run_plans_its_short_sweep_first_grasp_each_both_policies() -> None:
    backend, plan = _planned(["--sim", "mujoco"])
    assert backend is MUJOCO
    assert [(s.object, s.grasp, s.policy) for s in plan] == [
        (name, 0, policy) for name in PAPER_OBJECTS for policy in ("heftkit", "symmetric")
    ]
    assert len(plan) == 10
    # one grasp per object: no injected slip (it needs two grasps of the object to run)
    assert not any(s.slip_injected for s in plan)
    assert {s.seed for s in plan} == {0} and not any(s.render for s in plan)


def test_full_plans_every_grasp_of_every_object() -> None:
    backend, plan = _planned(["--sim", "mujoco", "--full"])
    assert backend is MUJOCO
    grasps = _grasps(MUJOCO)
    assert {(s.object, s.grasp) for s in plan} == {
        (name, g) for name, n in grasps.items() for g in range(n)
    }
    assert len(plan) == 2 * sum(grasps.values()) == 52
    # every object keeps its injected-slip grasp, under both policies
    assert sorted({s.object for s in plan if s.slip_injected}) == sorted(PAPER_OBJECTS)
    assert sum(s.slip_injected for s in plan) == 2 * len(PAPER_OBJECTS)


def test_grasps_still_caps_a_mujoco_run_explicitly() -> None:
    _, plan = _planned(["--sim", "mujoco", "--grasps", "2", "--policy", "heftkit"])
    assert [(s.object, s.grasp) for s in plan] == [(n, g) for n in PAPER_OBJECTS for g in (0, 1)]


def test_statics_runs_every_grasp_by_default_as_before() -> None:
    backend, plan = _planned(["--sim", "statics"])  # the fake simulator, see fake_sim
    assert backend is sweep_fakes.FAKE
    assert len(plan) == 2 * sum(_grasps(sweep_fakes.FAKE).values()) == 10
    assert plan == _planned(["--sim", "statics", "--full"])[1]


def test_a_plain_run_plans_the_mujoco_short_sweep() -> None:
    # MuJoCo met issue 10's targets on both seeds (session 14): it is the default
    backend, plain = _planned([])
    assert backend is MUJOCO
    assert plain == _planned(["--sim", "mujoco"])[1]


@pytest.mark.parametrize(
    ("sim", "grasps", "full", "expected"),
    [
        ("mujoco", None, False, 1),
        ("mujoco", None, True, None),
        ("mujoco", 3, False, 3),
        ("statics", None, False, None),
        ("statics", None, True, None),
        ("statics", 2, False, 2),
    ],
)
def test_grasps_per_object(sim: str, grasps: int | None, full: bool, expected: int | None) -> None:
    args = argparse.Namespace(sim=sim, grasps=grasps, full=full)
    assert cli_reproduce.grasps_per_object(args) == expected


def test_full_with_grasps_is_one_line(tmp_path: Path, capsys) -> None:
    err = _err(capsys, ["reproduce", "--full", "--grasps", "2", "--out", str(tmp_path)])
    assert "argument --grasps: not allowed with argument --full" in err
    assert not (tmp_path / "trials.csv").exists()


def test_help_says_what_the_default_is(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["reproduce", "--help"])
    assert exc.value.code == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "--sim {mujoco,statics}" in out and "(default: mujoco)" in out
    assert "on MuJoCo physics by default" in out and "--full runs every grasp" in out
    assert "--grasps N" in out and "(default: mujoco 1, the short sweep; statics all)" in out
