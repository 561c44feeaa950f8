"""The report: tables, targets and the four PNG figures written, and read back."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "sweep"))

import matplotlib.image
import sweep_fakes

from heftkit.report.table import read_table1
from heftkit.report.writer import FIGURES, write_report
from heftkit.sweep.runner import run_sweep
from heftkit.sweep.spec import ObjectSource, plan_trials


def test_report_writes_tables_and_figures(tmp_path: Path) -> None:
    plan = plan_trials([ObjectSource("cube", 2), ObjectSource("rod", 2)], seed=0)
    run = run_sweep(plan, tmp_path, sweep_fakes.run_trial)
    report = write_report(tmp_path, plan, run.results, sweep_fakes.FAKE)
    assert {p.name for p in report.files} >= {"table1.csv", "table1.md", "targets.csv", *FIGURES}
    rows = read_table1(tmp_path / "table1.csv")
    assert [(r.object, r.policy) for r in rows] == [
        ("cube", "heftkit"),
        ("cube", "symmetric"),
        ("rod", "heftkit"),
        ("rod", "symmetric"),
    ]
    md = (tmp_path / "table1.md").read_text()
    assert "## Targets" in md and "| cube | heftkit | 2 |" in md
    for name in FIGURES:
        img = matplotlib.image.imread(tmp_path / name)
        assert img.shape[0] > 200 and img.shape[1] > 200
        assert img[..., :3].std() > 0.01  # something was drawn
    assert not list(tmp_path.glob(".*"))  # no temporary files left behind


def test_tables_only(tmp_path: Path) -> None:
    plan = plan_trials([ObjectSource("cube", 1)], seed=0)
    run = run_sweep(plan, tmp_path, sweep_fakes.run_trial)
    report = write_report(tmp_path, plan, run.results, sweep_fakes.FAKE, figures=False)
    assert {p.name for p in report.files} == {"table1.csv", "table1.md", "targets.csv"}
    assert not (tmp_path / FIGURES[0]).exists()


def test_a_physics_report_scores_forced_slips_apart(tmp_path: Path) -> None:
    import csv
    import dataclasses

    plan = plan_trials([ObjectSource("cube", 3), ObjectSource("rod", 2)], seed=0)
    run = run_sweep(plan, tmp_path, sweep_fakes.run_trial)
    forced = [r for r in run.results if r.slip_injected and r.policy == "heftkit"]
    assert forced  # the fake sweep forces a slip per object
    physics = dataclasses.replace(sweep_fakes.FAKE, physics=True)
    report = write_report(tmp_path, plan, run.results, physics, figures=False)
    rows = {(r.object, r.policy): r for r in read_table1(tmp_path / "table1.csv")}
    for obj in ("cube", "rod"):
        n = sum(1 for s in plan if s.object == obj and s.policy == "heftkit")
        n_forced = sum(1 for r in forced if r.object == obj)
        assert rows[(obj, "heftkit")].runs == n - n_forced  # forced slips left out
    md = (tmp_path / "table1.md").read_text()
    assert "## Targets on physics (issue 10 §4)" in md and "never as successes" in md
    assert "set for the statics simulator" in md  # the issue-9 targets are labelled
    names = [row["name"] for row in csv.DictReader(open(tmp_path / "targets.csv"))]
    assert names[-3:] == ["physics_failures", "physics_load_shared", "forced_slip_reported"]
    assert [c.name for c in report.targets][-3:] == names[-3:]
    # the statics report is unchanged: every trial in Table I, no physics targets
    write_report(tmp_path, plan, run.results, sweep_fakes.FAKE, figures=False)
    rows = {(r.object, r.policy): r for r in read_table1(tmp_path / "table1.csv")}
    assert rows[("cube", "heftkit")].runs == 3
    assert "physics" not in (tmp_path / "targets.csv").read_text()
    assert "set for the statics simulator" not in (tmp_path / "table1.md").read_text()


class _CountingExecutor:
    """Runs each submitted call at once in this process, counting them."""

    def __init__(self) -> None:
        self.calls: list[str] = []

    def submit(self, fn, *args):  # type: ignore[no-untyped-def]
        from concurrent.futures import Future

        self.calls.append(getattr(fn, "__name__", repr(fn)))
        future: Future[object] = Future()
        future.set_result(fn(*args))
        return future


def test_the_figures_simulator_runs_go_to_the_executor_with_the_same_figures(
    tmp_path: Path,
) -> None:
    # On MuJoCo the true meshes and COM probes take seconds each: the report sends them to
    # the sweep's workers while it draws, and the figures stay byte for byte the same.
    import dataclasses

    plan = plan_trials([ObjectSource("cube", 2), ObjectSource("rod", 2)], seed=0)
    run = run_sweep(plan, tmp_path, sweep_fakes.run_trial)
    write_report(tmp_path, plan, run.results, sweep_fakes.FAKE)
    serial = {name: (tmp_path / name).read_bytes() for name in FIGURES}
    pool = _CountingExecutor()
    write_report(tmp_path, plan, run.results, sweep_fakes.FAKE, executor=pool)
    assert {name: (tmp_path / name).read_bytes() for name in FIGURES} == serial
    probes = [c for c in pool.calls if c == sweep_fakes.FAKE.com_probe.__name__]
    assert len(probes) == 2 and len(pool.calls) == 2 + 2  # clean + kicked, a mesh per object
    # a backend without a kick model (MuJoCo) runs its probe once
    pool = _CountingExecutor()
    no_kick = dataclasses.replace(sweep_fakes.FAKE, kick_model=False)
    write_report(tmp_path, plan, run.results, no_kick, executor=pool)
    assert pool.calls.count(sweep_fakes.FAKE.com_probe.__name__) == 1
