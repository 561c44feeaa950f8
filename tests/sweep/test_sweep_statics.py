"""The real wiring: a small sweep (one object, two grasps, both policies) on the statics
simulator through the behaviour, written and read back."""

from pathlib import Path

import pytest

from heftkit.behaviour.result import FAILURE_REASONS
from heftkit.errors import ConfigError
from heftkit.report.writer import load_trace, write_report
from heftkit.sweep.runner import run_sweep
from heftkit.sweep.spec import plan_trials
from heftkit.sweep.statics import PAPER_OBJECTS, STATICS, robot_seed


def test_paper_objects_have_their_grasps() -> None:
    for name in PAPER_OBJECTS:
        assert STATICS.builtin_object(name).n_grasps >= 4
    with pytest.raises(ConfigError, match="unknown object 'sofa'"):
        STATICS.builtin_object("sofa")


def test_both_policies_share_the_robot_seed() -> None:
    a, b = plan_trials([STATICS.builtin_object("pallet")], max_grasps=2)[:2]
    assert a.policy != b.policy and robot_seed(a) == robot_seed(b)
    c = plan_trials([STATICS.builtin_object("pallet")], max_grasps=2)[2]
    assert robot_seed(c) != robot_seed(a)


@pytest.mark.slow
def test_small_real_sweep(tmp_path: Path) -> None:
    plan = plan_trials([STATICS.builtin_object("pallet")], seed=0, max_grasps=2)
    run = run_sweep(plan, tmp_path, STATICS.run_trial)
    assert len(run.results) == 4
    for r in run.results:
        assert r.outcome == "success" or (r.failure_reason in FAILURE_REASONS and r.failure_detail)
        assert r.failure_reason != "internal_error", r.failure_detail
    assert sum(r.slip_injected for r in run.results) == 2  # one grasp, both policies
    trace = load_trace(tmp_path, plan[0])
    assert len(trace.t_s) > 10 and trace.initial_ee1_norm > 0
    report = write_report(tmp_path, plan, run.results, STATICS)
    assert all(p.stat().st_size > 0 for p in report.files)


def test_score_slips_counts_grip_slips_as_true_and_unexplained_detections_as_false() -> None:
    import numpy as np

    from heftkit.sim.statics.slip import SlipEvent
    from heftkit.sweep.statics import SLIP_MATCH_WINDOW_S, score_slips

    axis = np.array([0.0, 1.0, 0.0])
    grip = SlipEvent(2.85, 0.1, axis, 0.6, "grip")
    injected = SlipEvent(3.0, 0.2, axis, 0.6, "injected")
    # A detection of a grip slip is no false alarm; the delay runs from that slip.
    assert score_slips([grip], [3.3]) == (2.85, 0)
    # With an injected slip too, the delay runs from the injected one.
    assert score_slips([grip, injected], [3.3])[0] == 3.0
    # No slip at all: every detection is a false alarm, and so is one long after a slip.
    assert score_slips([], [1.0, 5.0]) == (0.0, 2)
    assert score_slips([grip], [2.85 + SLIP_MATCH_WINDOW_S + 1.0])[1] == 1
