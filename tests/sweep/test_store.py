"""trials.csv: the TrialResult schema, exact round trip, plan order, bad files named."""

import math
from pathlib import Path

import pytest
import sweep_fakes

from heftkit.behaviour.events import EventLog
from heftkit.behaviour.result import TrialResult
from heftkit.errors import DataFormatError
from heftkit.sweep.spec import ObjectSource, plan_trials
from heftkit.sweep.store import read_trials, write_trials

EXPECTED_COLUMNS = (
    "object",
    "grasp",
    "seed",
    "policy",
    "outcome",
    "failure_reason",
    "failure_detail",
    "ee1_reduction_pct",
    "ee2_increase_pct",
    "ee2_ee1_ratio",
    "touches",
    "wrist_turns",
    "slip_injected",
    "slip_detected_s",
)


def _results() -> tuple[list, list[TrialResult]]:
    plan = plan_trials([ObjectSource("cube", 3), ObjectSource("rod", 2)], seed=3)
    return plan, [sweep_fakes.run_trial(s, EventLog()).result for s in plan]


def test_header_has_the_issue_columns(tmp_path: Path) -> None:
    plan, results = _results()
    write_trials(tmp_path / "t.csv", results, plan)
    header = (tmp_path / "t.csv").read_text().splitlines()[0].split(",")
    assert set(EXPECTED_COLUMNS) <= set(header)
    assert tuple(header) == TrialResult.columns()


def test_round_trip_is_exact_with_nan_and_none(tmp_path: Path) -> None:
    plan, results = _results()
    write_trials(tmp_path / "t.csv", results, plan)
    back = read_trials(tmp_path / "t.csv")
    assert len(back) == len(results)
    failed = [r for r in back if r.outcome == "failure"]
    assert failed and failed[0].failure_reason == "out_of_reach"
    assert math.isnan(failed[0].ee1_reduction_pct)
    for a, b in zip(results, back, strict=True):
        assert a.as_row() == b.as_row()
        assert isinstance(b.slip_injected, bool) and isinstance(b.grasp, int)


def test_rows_follow_the_plan_whatever_the_finish_order(tmp_path: Path) -> None:
    plan, results = _results()
    write_trials(tmp_path / "a.csv", results, plan)
    write_trials(tmp_path / "b.csv", list(reversed(results)), plan)
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()


def test_missing_file_is_empty_and_foreign_file_is_named(tmp_path: Path) -> None:
    assert read_trials(tmp_path / "none.csv") == []
    bad = tmp_path / "trials.csv"
    bad.write_text("a,b\n1,2\n")
    with pytest.raises(DataFormatError, match=r"trials.csv: line 1: not a heftkit trials.csv"):
        read_trials(bad)


def test_bad_cell_names_line_and_column(tmp_path: Path) -> None:
    plan, results = _results()
    p = tmp_path / "t.csv"
    write_trials(p, results[:1], plan)
    lines = p.read_text().splitlines()
    cells = lines[1].split(",")
    cells[1] = "two"
    p.write_text(lines[0] + "\n" + ",".join(cells) + "\n")
    with pytest.raises(DataFormatError, match="line 2: column grasp: not an integer: 'two'"):
        read_trials(p)
