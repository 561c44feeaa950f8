"""Full trials on the statics simulator (issue 9 §7 targets), one per paper object, seed 0."""

from __future__ import annotations

import pytest

from heftkit.behaviour import EventLog, run_behaviour, to_trial_result
from heftkit.sim.objects import get_object
from heftkit.sim.statics import StaticsRobot

#: Objects whose first grasp does not yet meet the targets (see docs/behaviour.md).
_KNOWN_GAPS = {
    "hand_truck": "no reachable contact on the frame's underside within the touch cap",
}


@pytest.mark.slow
@pytest.mark.parametrize("name", ["chair", "hand_truck", "pallet", "stanchion", "truss"])
def test_full_trial_meets_targets(name: str) -> None:
    if name in _KNOWN_GAPS:
        pytest.xfail(_KNOWN_GAPS[name])
    robot = StaticsRobot(get_object(name), 0, seed=0)
    log = EventLog()
    rep = run_behaviour(robot, events=log, seed=0)
    row = to_trial_result(rep, object_name=name, grasp=0, seed=0, slip_injected=False)
    assert rep.outcome == "success", rep.failure_detail
    assert row.ee1_reduction_pct >= 40.0
    assert 0.8 <= row.ee2_ee1_ratio <= 1.25
    assert row.touches <= 12
    assert log.events[-1]["kind"] == "outcome"
