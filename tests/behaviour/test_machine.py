"""The Fig. 8 state machine on scripted robot doubles: each transition, each failure end."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from doubles import DoubleRobot, Slip, box_robot, box_solid

from heftkit.behaviour import (
    FAILURE_REASONS,
    BalanceConfig,
    BehaviourConfig,
    BehaviourReport,
    EventLog,
    GuardedMove,
    SlipConfig,
    read_events,
    run_behaviour,
    to_trial_result,
)
from heftkit.errors import ConfigError, ReachLimitError
from heftkit.planning import DecisionConfig, PlannerConfig


def _states(log: EventLog) -> list[str]:
    return [e["state"] for e in log.of_kind("state")]


def _run(
    robot: DoubleRobot, config: BehaviourConfig | None = None, **kw: Any
) -> tuple[BehaviourReport, EventLog]:
    log = EventLog()
    return run_behaviour(robot, config, events=log, **kw), log


@pytest.fixture(scope="module")
def confident() -> tuple[BehaviourReport, EventLog, DoubleRobot]:
    robot = box_robot()
    rep, log = _run(robot)
    return rep, log, robot


def test_confident_grasp_succeeds_with_shared_load(
    confident: tuple[BehaviourReport, EventLog, DoubleRobot],
) -> None:
    rep, log, robot = confident
    assert rep.outcome == "success" and rep.failure_reason is None
    assert rep.ee1_reduction_pct >= 40.0
    assert 0.8 <= rep.ee2_ee1_ratio <= 1.25
    assert rep.touches <= 12 and rep.touches == robot.touches
    states = _states(log)
    for s in ("lift", "com_probe", "shape_probe", "plan", "support", "verify", "done"):
        assert s in states
    assert (
        states.index("lift")
        < states.index("com_probe")
        < states.index("plan")
        < states.index("support")
    )
    assert log.of_kind("plan")[-1]["decision"] == "grasp"
    assert log.events[-1]["kind"] == "outcome"


def test_com_probe_learns_the_payload(
    confident: tuple[BehaviourReport, EventLog, DoubleRobot],
) -> None:
    rep, log, robot = confident
    assert rep.wrist_turns >= 1 and log.of_kind("com_probe")
    assert rep.estimate is not None
    assert abs(rep.estimate.mass_kg - robot.mass_kg) < 0.05
    np.testing.assert_allclose(rep.estimate.com_m, robot.com_ee1_m, atol=0.01)
    # every probe pose came from the information-gain ranking
    assert all(e["expected_info_gain_nats"] > 0 for e in log.of_kind("com_probe"))


def test_report_fields_and_trial_row(
    confident: tuple[BehaviourReport, EventLog, DoubleRobot],
) -> None:
    rep, _, _ = confident
    assert rep.initial_norm_ee1 > rep.final_norm_ee1 > 0
    assert len(rep.series_t_s) == len(rep.series_ee1) == len(rep.series_ee2) > 0
    assert np.all(np.diff(rep.series_t_s) > 0)
    assert rep.contacts_m.shape == rep.normals.shape and len(rep.contacts_m) >= 4
    assert math.isnan(rep.slip_detected_t_s)
    row = to_trial_result(rep, object_name="box", grasp=0, seed=0, slip_injected=False)
    assert row.outcome == "success" and row.touches == rep.touches
    assert row.ee1_reduction_pct == pytest.approx(rep.ee1_reduction_pct)
    assert math.isnan(row.slip_detected_s)


def test_not_confident_probes_shape_then_commits_at_cap() -> None:
    # A cap above the initial probes' share (up to 10 touches), so the α rule gets a turn.
    never = BehaviourConfig(
        max_touches=14, planner=PlannerConfig(decision=DecisionConfig(h_threshold=1.0))
    )
    rep, log = _run(box_robot(), never)
    phases = [
        e.get("phase") for e in log.of_kind("state") if e["state"] in ("shape_probe", "com_probe")
    ]
    assert "alpha" in phases  # the α rule sent the robot to probe again
    assert rep.touches == 14
    assert log.of_kind("decision")[-1]["action"] == "commit_at_cap"
    assert rep.outcome == "success"


def test_not_confident_commits_when_only_the_support_reserve_is_left() -> None:
    # MuJoCo seed-0 truss g2 probed without a confident plan until its 360 s were spent
    # and ended time_limit; with less than support_reserve_s left it supports instead.
    never = PlannerConfig(decision=DecisionConfig(h_threshold=1.0))
    rep, log = _run(box_robot(), BehaviourConfig(max_touches=14, planner=never))
    assert rep.touches == 14  # the double's clock leaves time: the touch cap comes first
    late = BehaviourConfig(max_touches=14, support_reserve_s=359.0, planner=never)
    rep, log = _run(box_robot(), late)
    assert log.of_kind("decision")[-1]["action"] == "commit_at_time"
    assert not any(e.get("phase") == "alpha" for e in log.of_kind("state"))
    assert rep.touches < 14
    assert rep.outcome == "success", rep.failure_detail


def test_a_zero_support_reserve_keeps_no_reserve() -> None:
    """``support_reserve_s=0`` is valid (sessions 14-15 noted it was refused): no commit
    for time, the touch cap ends the probing; a negative reserve names its value."""
    never = PlannerConfig(decision=DecisionConfig(h_threshold=1.0))
    rep, log = _run(
        box_robot(), BehaviourConfig(max_touches=14, support_reserve_s=0.0, planner=never)
    )
    assert rep.touches == 14
    assert log.of_kind("decision")[-1]["action"] == "commit_at_cap"
    with pytest.raises(ConfigError, match=r"support_reserve_s.*-1"):
        BehaviourConfig(support_reserve_s=-1.0)


def test_not_confident_without_commit_fails_with_reason() -> None:
    cfg = BehaviourConfig(
        max_touches=6,
        max_wrist_turns=3,
        commit_at_cap=False,
        planner=PlannerConfig(decision=DecisionConfig(h_threshold=1.0)),
    )
    rep, _ = _run(box_robot(), cfg)
    assert rep.outcome == "failure"
    assert rep.failure_reason in ("shape_not_confident", "com_not_confident")
    assert "touches" in rep.failure_detail


class _MissFirst(DoubleRobot):
    """The first two guarded moves find nothing (the object is not where they aim)."""

    def guarded_move(
        self, start_ee1_m: Any, direction_ee1: Any, max_distance_m: float, contact_force_n: float
    ) -> Any:
        if self.touches < 2:
            self.touches += 1
            start = np.asarray(start_ee1_m, dtype=float)
            return GuardedMove(
                "free", start, start + max_distance_m * np.asarray(direction_ee1), None
            )
        return super().guarded_move(start_ee1_m, direction_ee1, max_distance_m, contact_force_n)


def test_a_miss_records_free_space_and_tries_elsewhere() -> None:
    robot = _MissFirst(
        solid=box_solid([0.0, 0.0, 0.3], [0.3, 0.3, 0.6]),
        mass_kg=10.0,
        com_ee1_m=np.array([0.0, 0.0, 0.3]),
    )
    rep, log = _run(robot)
    outcomes = [e["outcome"] for e in log.of_kind("touch")]
    assert outcomes[:2] == ["free", "free"] and "contact" in outcomes[2:]
    assert len(rep.free_m) >= 2 * BehaviourConfig().free_points_per_move
    assert len(rep.contacts_m) == outcomes.count("contact")  # a miss adds no contact
    assert rep.outcome == "success"


def test_a_touch_from_inside_is_a_collision_and_moves_out() -> None:
    # a 1.6 m box: probes start 0.7 m from the COM, inside it
    robot = DoubleRobot(
        solid=box_solid([0.0, 0.0, 0.8], [1.6, 1.6, 1.6]),
        mass_kg=10.0,
        com_ee1_m=np.array([0.0, 0.0, 0.8]),
    )
    rep, log = _run(robot, BehaviourConfig(max_touches=8))
    assert log.of_kind("touch_collision")
    # no contact came from a start inside the solid
    for e in log.of_kind("touch"):
        assert not robot.solid.contains(np.asarray(e["start_m"]))
    assert rep.failure_reason != "internal_error"


def test_slip_is_detected_and_reestimated() -> None:
    # lift dwell 0-1.5 s, first turn 1.5-2.5 s, its dwell 2.5-3.5 s: the slip starts in it
    robot = box_robot(slip=Slip(2.7, 0.2, np.array([np.deg2rad(8.0), 0.0, 0.0])))
    rep, log = _run(robot)
    slips = log.of_kind("slip")
    assert slips and 0.0 < slips[0]["detected_t_s"] - 2.7 <= 0.5
    assert slips[0]["source"] == "stream"
    assert rep.slip_detected_t_s == pytest.approx(slips[0]["detected_t_s"])
    states = _states(log)
    assert states[states.index("slip") + 1] == "lift"  # starts again from the lift reading
    row = to_trial_result(
        rep, object_name="box", grasp=0, seed=0, slip_injected=True, slip_start_t_s=2.7
    )
    assert 0.0 < row.slip_detected_s <= 0.5
    assert rep.outcome == "success"  # re-estimated and supported the slipped object


def test_slip_during_a_turn_is_caught_by_the_prediction() -> None:
    robot = box_robot(slip=Slip(1.8, 0.2, np.array([np.deg2rad(8.0), 0.0, 0.0])))
    _, log = _run(robot)
    slips = log.of_kind("slip")
    assert slips and slips[0]["source"] == "prediction"
    # the first reading after the turn (from 2.5 s) shows it: its first samples and its
    # median (a kick's pulse in the first samples alone is none), at the reading's end
    cfg = BehaviourConfig()
    assert 2.5 < slips[0]["detected_t_s"] <= 2.5 + cfg.turn_settle_s + 0.05


def test_slip_during_the_first_lift_is_handled_by_the_machine() -> None:
    # the lift dwell is 0-1.5 s: the object turns in the hand during the very first reading
    robot = box_robot(slip=Slip(0.6, 0.2, np.array([np.deg2rad(8.0), 0.0, 0.0])))
    rep, log = _run(robot)  # a report, not a SlipDetected escaping run_behaviour
    slips = log.of_kind("slip")
    assert slips and slips[0]["state"] == "slip" and 0.6 < slips[0]["detected_t_s"] <= 1.1
    states = _states(log)
    assert states[:3] == ["lift", "slip", "lift"]  # re-read the settled hold, then go on
    assert rep.slip_detected_t_s == pytest.approx(slips[0]["detected_t_s"])
    assert rep.outcome == "success"
    # the Table-I reference is the reading after the object settled, not the slipping one
    assert log.of_kind("reference")[0]["t_s"] > slips[0]["detected_t_s"]


def test_slip_during_the_first_lift_with_stop_action_is_a_slip_failure() -> None:
    robot = box_robot(slip=Slip(0.6, 0.2, np.array([np.deg2rad(8.0), 0.0, 0.0])))
    rep, _ = _run(robot, BehaviourConfig(slip=SlipConfig(action="stop")))
    assert rep.outcome == "failure" and rep.failure_reason == "slip"


def test_slip_stop_action_fails_with_slip() -> None:
    robot = box_robot(slip=Slip(2.0, 0.2, np.array([np.deg2rad(8.0), 0.0, 0.0])))
    rep, _ = _run(robot, BehaviourConfig(slip=SlipConfig(action="stop")))
    assert rep.outcome == "failure" and rep.failure_reason == "slip"
    assert "slipped" in rep.failure_detail


def test_out_of_reach() -> None:
    robot = box_robot(reach_center_ee1_m=np.array([5.0, 5.0, 5.0]), reach_radius_m=0.5)
    rep, _ = _run(robot)
    assert rep.outcome == "failure" and rep.failure_reason in (
        "out_of_reach",
        "shape_not_confident",
    )
    assert rep.failure_detail
    assert robot.touches == 0  # nothing was tried where the arm cannot reach


def test_wrist_limit_is_worked_around() -> None:
    robot = box_robot(max_tilt_rad=np.deg2rad(12.0))
    rep, log = _run(robot)
    assert log.of_kind("turn_refused")
    assert rep.outcome == "success"


def test_force_limit() -> None:
    robot = box_robot(ee2_max_force_n=15.0)
    rep, _ = _run(robot)
    assert rep.outcome == "failure"
    assert rep.failure_reason == "no_support_within_force_limits"
    assert "N" in rep.failure_detail


def test_grip_limit_at_lift() -> None:
    robot = box_robot(mass_kg=100.0)  # 100 kg at 0.3 m: 294 N·m > the 200 N·m limit
    rep, _ = _run(robot)
    assert rep.failure_reason == "grip_limit"
    assert "grasp" in rep.failure_detail


def test_symmetric_policy_is_one_contact_no_balance() -> None:
    rep, log = _run(box_robot(), policy="symmetric")
    assert rep.policy == "symmetric"
    assert "plan" not in _states(log)
    assert rep.touches <= 4 and rep.pushes == 1
    assert rep.outcome == "success" or rep.failure_reason in FAILURE_REASONS


def test_unknown_policy() -> None:
    with pytest.raises(ConfigError, match="heftkit"):
        run_behaviour(box_robot(), policy="greedy")


class _Crashing(DoubleRobot):
    def guarded_move(self, *a: Any, **k: Any) -> Any:
        raise RuntimeError("driver crashed")


def test_event_log_survives_a_crash(tmp_path: Path) -> None:
    robot = _Crashing(
        solid=box_solid([0.0, 0.0, 0.3], [0.3, 0.3, 0.6]),
        mass_kg=10.0,
        com_ee1_m=np.array([0.0, 0.0, 0.3]),
    )
    path = tmp_path / "trial.jsonl"
    with EventLog(path) as log, pytest.raises(RuntimeError, match="crashed"):
        run_behaviour(robot, events=log)
    events = read_events(path)
    kinds = [e["kind"] for e in events]
    assert kinds[0] == "start" and "estimate" in kinds and "touch_start" in kinds
    assert events[-1]["kind"] == "touch_start"  # the last thing before the crash


def test_event_log_file_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "ok.jsonl"
    with EventLog(path) as log:
        rep = run_behaviour(box_robot(), BehaviourConfig(max_touches=6), events=log)
    events = read_events(path)
    assert events[-1]["kind"] == "outcome" and events[-1]["outcome"] == rep.outcome
    assert len(events) == len(log.events)


def test_config_validation() -> None:
    with pytest.raises(ConfigError, match="max_touches"):
        BehaviourConfig(max_touches=-1)
    with pytest.raises(ConfigError, match="ratio_band"):
        BalanceConfig(ratio_band=(1.2, 1.1))
    with pytest.raises(ConfigError, match="action"):
        SlipConfig(action="ignore")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="min_wrist_turns"):
        BehaviourConfig(min_wrist_turns=5, max_wrist_turns=2)
    with pytest.raises(ConfigError, match=r"SlipConfig\.window_s"):
        SlipConfig(window_s="0.1")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"BehaviourConfig\.dwell_s"):
        BehaviourConfig(dwell_s=0.0)
    with pytest.raises(ConfigError, match="friction_share"):
        BalanceConfig(friction_share=1.5)
    assert replace(BehaviourConfig(), max_touches=3).max_touches == 3


def test_implausible_gpis_normals_support_at_measured_contacts(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # A frame met on its inner sides gives normals pointing at the contacts' centroid; the
    # GPIS refuses them (PlausibilityError). That ended trials internal_error.
    import heftkit.behaviour.policy as policy
    from heftkit.errors import PlausibilityError

    def refuse(trial: object) -> None:
        raise PlausibilityError("4 of 4 contact normals point toward the contacts' centroid")

    monkeypatch.setattr(policy, "fit_surface", refuse)
    rep, log = _run(box_robot())
    assert log.of_kind("plan_failed")
    assert rep.outcome == "success", rep.failure_detail


@dataclass
class _StrainedRobot(DoubleRobot):
    """Refuses its first ``refusals`` guarded moves for reach, as the MuJoCo arm refuses a
    line it cannot follow at the edge of its reach."""

    refusals: int = 0

    def guarded_move(
        self,
        start_ee1_m: Any,
        direction_ee1: Any,
        max_distance_m: float,
        contact_force_n: float,
    ) -> GuardedMove:
        if self.refusals > 0:
            self.refusals -= 1
            raise ReachLimitError("EE2 cannot follow its line (the arm straining)")
        return super().guarded_move(start_ee1_m, direction_ee1, max_distance_m, contact_force_n)


@pytest.mark.parametrize("refusals", [0, 2])
def test_no_shape_model_and_no_shared_load_is_out_of_reach_when_touches_were_refused(
    monkeypatch: pytest.MonkeyPatch, refusals: int
) -> None:
    # MuJoCo seed-0 stanchion g1: the touches toward the base were refused at the edge of
    # EE2's reach, the two contacts it met gave no shape model, and the support at them
    # would change EE1 by -2 %. That is the paper's out of reach, not a failed balance.
    import heftkit.behaviour.policy as policy
    from heftkit.behaviour.trial import TrialStop
    from heftkit.errors import InsufficientDataError

    def too_few(trial: object) -> None:
        raise InsufficientDataError("GPIS needs at least 4 contacts, got 2")

    def not_shared(trial: object, candidates: object) -> None:
        raise TrialStop("load_not_shared", "balanced here EE1 would drop only -2 % (< 40 %)")

    monkeypatch.setattr(policy, "fit_surface", too_few)
    monkeypatch.setattr(policy, "support_at", not_shared)
    solid = box_solid([0.0, 0.0, 0.3], [0.3, 0.3, 0.6])
    robot = _StrainedRobot(solid=solid, mass_kg=10.0, com_ee1_m=np.array([0.0, 0.0, 0.3]))
    robot.refusals = refusals
    rep, log = _run(robot)
    assert log.of_kind("plan_failed")
    assert rep.outcome == "failure"
    if refusals:
        assert rep.failure_reason == "out_of_reach", rep.failure_detail
        assert f"EE2 refused {refusals} touches for its reach" in rep.failure_detail
        assert "-2 %" in rep.failure_detail
    else:
        assert rep.failure_reason == "load_not_shared", rep.failure_detail


def test_the_turn_streams_tail_is_the_steady_load_after_the_turn() -> None:
    from heftkit.behaviour.trial import _settled_tail
    from heftkit.sim.objects import get_object
    from heftkit.sim.statics import StaticsRobot

    robot = StaticsRobot(get_object("pallet"), 0, seed=1)
    robot.read_wrenches(0.5)
    stream = robot.turn_wrist(np.array([0.0, 0.2, 0.0]))
    assert stream is not None
    assert _settled_tail(None) is None
    tail = _settled_tail(stream)
    assert tail is not None
    still = robot.read_wrenches(0.5)
    # the tail's load is the new pose's still load (noise aside)
    assert np.allclose(tail[1], np.median(still.ee1.torque_nm, axis=0), atol=0.1)
    assert np.allclose(tail[0], np.median(still.ee1.force_n, axis=0), atol=0.5)


class _BadFirstReads(DoubleRobot):
    """The first ``bad`` readings are unusable: every EE1 row NaN (``mode="nan"``: the
    reading has no finite sample) or all but one (``mode="dropout"``: it summarises, but
    the payload fit has nothing to fit)."""

    def __init__(self, *, bad: int, mode: str, **kw: Any) -> None:
        solid = box_solid([0.0, 0.0, 0.3], [0.3, 0.3, 0.6])
        super().__init__(solid=solid, mass_kg=10.0, com_ee1_m=np.array([0.0, 0.0, 0.3]), **kw)
        self.bad = bad
        self.mode = mode
        self.reads = 0

    def read_wrenches(self, duration_s: float) -> Any:
        stream = super().read_wrenches(duration_s)
        self.reads += 1
        if self.reads > self.bad:
            return stream
        stream.ee1.force_n[: None if self.mode == "nan" else -1] = np.nan
        return stream


@pytest.mark.parametrize("mode", ["nan", "dropout"])
def test_unusable_lift_readings_are_read_again(mode: str) -> None:
    robot = _BadFirstReads(bad=2, mode=mode)
    rep, log = _run(robot)
    assert len(log.of_kind("lift_reread")) == 2
    # The reference kept is the clean third reading: the weight alone, no swing.
    ref = log.of_kind("reference")[-1]
    assert abs(np.linalg.norm(ref["f1_n"]) - 10.0 * 9.81) < 1.0
    est = log.of_kind("estimate")[0]
    assert abs(est["mass_kg"] - 10.0) < 0.5
    assert rep.outcome == "success", rep.failure_detail


@pytest.mark.parametrize("mode", ["nan", "dropout"])
def test_a_lift_that_never_reads_clean_stops_with_a_reason(mode: str) -> None:
    rep, log = _run(_BadFirstReads(bad=10, mode=mode))
    assert rep.failure_reason == "com_not_confident"
    assert "none of 3 lift readings" in rep.failure_detail
    assert len(log.of_kind("lift_reread")) == 2


class _RefuseEveryApproach(DoubleRobot):
    """Every guarded move is refused before it moves (its start out of reach)."""

    def guarded_move(
        self, start_ee1_m: Any, direction_ee1: Any, max_distance_m: float, contact_force_n: float
    ) -> Any:
        from heftkit.errors import ReachLimitError

        raise ReachLimitError(f"start {np.round(start_ee1_m, 3).tolist()} out of reach")


def test_no_touch_made_says_the_approaches_were_refused() -> None:
    solid = box_solid([0.0, 0.0, 0.3], [0.3, 0.3, 0.6])
    robot = _RefuseEveryApproach(solid=solid, mass_kg=10.0, com_ee1_m=np.array([0.0, 0.0, 0.3]))
    rep, log = _run(robot)
    assert rep.failure_reason == "shape_not_confident"
    assert rep.touches == 0
    assert log.of_kind("touch_refused")  # the probes were tried and refused
    assert "refused by the arm or collided" in rep.failure_detail
    assert "first 0 touches" not in rep.failure_detail


@dataclass
class _ClockedRobot(DoubleRobot):
    """The double telling its own clock (a ``RobotClock``); its motions return no readings
    and its guarded moves take ``touch_s`` each."""

    touch_s: float = 0.5

    @property
    def time_s(self) -> float:
        return self.t

    def guarded_move(self, *args: Any, **kw: Any) -> GuardedMove:
        self.t += self.touch_s - 0.5  # the double's own 0.5 s, made touch_s
        return super().guarded_move(*args, **kw)


def _clocked_box(touch_s: float) -> _ClockedRobot:
    """``box_robot()``'s box on the clocked double."""
    solid = box_solid([0.0, 0.0, 0.3], [0.3, 0.3, 0.6])
    return _ClockedRobot(solid, 10.0, np.array([0.0, 0.0, 0.3]), touch_s=touch_s)


def test_the_clock_follows_a_robot_clock_through_motions_without_readings() -> None:
    from heftkit.behaviour import RobotClock

    robot = _clocked_box(7.0)
    assert isinstance(robot, RobotClock) and not isinstance(box_robot(), RobotClock)
    _, log = _run(robot)
    touches = [e["t_s"] for e in log.of_kind("touch")]
    assert len(touches) >= 2
    # each touch's event carries the robot time it ended at: 7 s apart at least
    assert all(b - a >= 7.0 - 1e-9 for a, b in itertools.pairwise(touches))
    times = [e["t_s"] for e in log.events]
    assert times == sorted(times)  # the clock never runs back
    # the plain double (no clock): touches between two readings share one time
    _, plain = _run(box_robot())
    plain_touches = [e["t_s"] for e in plain.of_kind("touch")]
    assert len(set(plain_touches)) < len(plain_touches)


def test_the_time_cap_counts_touches_that_return_no_readings() -> None:
    robot = _clocked_box(40.0)
    config = BehaviourConfig(max_duration_s=100.0)
    rep, _ = _run(robot, config)
    assert rep.outcome == "failure" and rep.failure_reason == "time_limit"
    assert rep.touches <= 3  # stopped at the first action past 100 s, not at a later read
    # its length is the robot clock's, past the cap, not the span of its readings (which
    # end before the touches)
    assert rep.duration_s > 100.0
    assert rep.duration_s > float(rep.series_t_s[-1] - rep.series_t_s[0]) + 40.0
