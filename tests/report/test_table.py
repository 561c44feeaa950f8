"""Table I: per object and policy, max/min/mean of the load figures, failures with reasons,
the paper's row beside; CSV and Markdown written and read back."""

import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "sweep"))

import sweep_fakes

from heftkit.behaviour.events import EventLog
from heftkit.report.table import (
    PAPER_TABLE1,
    read_table1,
    table1,
    table1_markdown,
    write_table1,
)
from heftkit.sweep.spec import ObjectSource, plan_trials


def _results(objects=(("cube", 3), ("rod", 2))):
    plan = plan_trials([ObjectSource(n, g) for n, g in objects], seed=0)
    return [sweep_fakes.run_trial(s, EventLog()).result for s in plan]


def test_rows_per_object_and_policy_with_stats() -> None:
    rows = {(r.object, r.policy): r for r in table1(_results())}
    cube = rows[("cube", "heftkit")]
    assert cube.runs == 3 and cube.failures == 0
    assert (cube.ee1_reduction_max_pct, cube.ee1_reduction_min_pct) == (60.0, 50.0)
    assert cube.ee1_reduction_mean_pct == 55.0
    rod = rows[("rod", "symmetric")]
    assert rod.failures == 1 and rod.failure_reasons == "out_of_reach x1"
    assert rod.ee1_reduction_max_pct == rod.ee1_reduction_min_pct == 20.0  # failed trial left out
    assert math.isnan(cube.paper_runs)


def test_paper_values_sit_beside_the_paper_objects() -> None:
    rows = table1(_results((("pallet", 2), ("stanchion", 2))))
    pallet = next(r for r in rows if r.object == "pallet")
    assert pallet.paper_runs == 4 and pallet.paper_ee1_reduction_min_pct == -8.9
    assert PAPER_TABLE1["hand_truck"].ee1_reduction_max_pct == 64.3
    assert sum(p.failures for p in PAPER_TABLE1.values()) == 7  # the paper: 7 failures in 25
    assert sum(p.runs for p in PAPER_TABLE1.values()) == 25
    md = table1_markdown(rows)
    assert "| pallet | heftkit | 2 |" in md and "15.0 / -8.9" in md and "0/4" in md


def test_csv_round_trip(tmp_path: Path) -> None:
    rows = table1(_results())
    write_table1(tmp_path / "table1.csv", rows)
    back = read_table1(tmp_path / "table1.csv")
    assert len(back) == len(rows)
    for a, b in zip(rows, back, strict=True):
        for name in a.columns():
            x, y = getattr(a, name), getattr(b, name)
            if isinstance(x, float) and math.isnan(x):
                assert math.isnan(y)
            else:
                assert x == y or abs(x - y) <= 1e-5 * abs(x)
