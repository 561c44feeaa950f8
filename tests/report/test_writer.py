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
