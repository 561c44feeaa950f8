"""Full trials on the statics simulator (issue 9 §7 targets), one per paper object, seed 0."""

from __future__ import annotations

import pytest

from heftkit.behaviour import EventLog, run_behaviour, to_trial_result
from heftkit.sim.objects import get_object
from heftkit.sim.statics import StaticsRobot


def _meets_targets(name: str, grasp: int) -> EventLog:
    robot = StaticsRobot(get_object(name), grasp, seed=0)
    log = EventLog()
    rep = run_behaviour(robot, events=log, seed=0)
    row = to_trial_result(rep, object_name=name, grasp=grasp, seed=0, slip_injected=False)
    assert rep.outcome == "success", rep.failure_detail
    assert row.ee1_reduction_pct >= 40.0
    assert 0.8 <= row.ee2_ee1_ratio <= 1.25
    assert row.touches <= 12
    assert log.events[-1]["kind"] == "outcome"
    if not robot.slip_events:  # no slip in the simulator: none reported (no false alarm)
        assert not log.of_kind("slip")
    return log


@pytest.mark.slow
@pytest.mark.parametrize("name", ["chair", "hand_truck", "pallet", "stanchion", "truss"])
def test_full_trial_meets_targets(name: str) -> None:
    # hand_truck 0 failed (out_of_reach, then load_not_shared) while the dwell after each
    # wrist turn began in the object's wobble: the estimator rejected it and lost the COM's
    # height, and the touches from below started too high (behaviour.turn_settle_s)
    _meets_targets(name, 0)


@pytest.mark.slow
def test_chair_settled_in_the_hand_is_supported_inside_the_friction_cone() -> None:
    # Grasp 5 holds the chair at its grip limit (it settles ~88° at lift): every measured
    # contact's normal is ~40° off up, and a push along it slipped the grip; pushes now keep
    # inside the friction cone the robot reports (RobotLimits.ee2_friction_coeff).
    log = _meets_targets("chair", 5)
    limits_mu = StaticsRobot(get_object("chair"), 5, seed=0).limits.ee2_friction_coeff
    for push in log.of_kind("push"):
        assert not push["slid"]  # never outside the cone
    assert limits_mu > 0


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "grasp", "seed"),
    [
        # the turn watch's reference lay in a kick's pulse: a false alarm on the first turn
        ("chair", 5, 3),
        # a guarded move's first samples lay in a kick: a second, false, detection 11 s
        # after the injected slip ended the trial ``slip``
        ("truss", 2, 2),
        # after its injected slip no wrist turn was admissible, the COM's height stayed
        # unknown and every touch from below missed (``shape_not_confident``)
        ("truss", 1, 1),
        # after its injected slip the columns passed 16-33 mm beside the 24 mm cross bars
        # and the lowest starts lay inside the nose plate: twelve free touches
        # (``shape_not_confident``; the rows beside the first columns)
        ("hand_truck", 1, 0),
        # a later COM probe turned past the grip's real limit (56.5 N·m, under the 64 N·m
        # lift ceiling): a grip slip, then too few touches after the re-lift
        ("truss", 4, 6),
    ],
)
def test_sweep_trials_that_failed_now_meet_the_targets(name: str, grasp: int, seed: int) -> None:
    from heftkit.sweep.spec import TrialSpec, slip_grasp
    from heftkit.sweep.statics import run_trial

    injected = slip_grasp(name, len(get_object(name).grasps), seed) == grasp
    spec = TrialSpec(object=name, grasp=grasp, seed=seed, policy="heftkit", slip_injected=injected)
    log = EventLog()
    row = run_trial(spec, log).result
    assert row.outcome == "success", row.failure_detail
    assert row.ee1_reduction_pct >= 40.0
    assert 0.8 <= row.ee2_ee1_ratio <= 1.25
    assert row.false_alarms == 0
    # detections only of ground-truth slips: the injected one, and a grip-limit slip where
    # the statics robot's grip check is met (chair g5 of seed 3 turns near its grip's
    # limit: on session 13's machine, an AMD EPYC without AVX-512, its first turn slips
    # for real at the same commit that had no slip on session 12's, with numpy, scipy,
    # trimesh and manifold3d versions swapped to no effect; that slip's detection is a
    # true positive)
    # (an injected slip may also trip the grip limit: two true slips, one detection)
    assert (1 if injected else 0) <= len(log.of_kind("slip")) <= row.slips_true
    if injected:
        assert 0.0 < row.slip_detected_s <= 0.5
