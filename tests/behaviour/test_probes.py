"""COM-probe safety: the worst-case torque over the COM's unobserved direction, the ceiling
from the hold's own torque, and the dwell after returning to the lift pose."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from heftkit.behaviour import BehaviourConfig, EventLog
from heftkit.behaviour.columns import column_move
from heftkit.behaviour.probes import (
    com_probe,
    later_ceiling_nm,
    return_to_lift,
    torque_ceiling_nm,
    worst_torque_nm,
)
from heftkit.behaviour.shape_probes import initial_shape_probes
from heftkit.behaviour.trial import Trial, TrialStop
from heftkit.estimation import PayloadEstimate
from heftkit.sim.objects import get_object
from heftkit.sim.statics import StaticsConfig, StaticsRobot


def _trial(name: str = "pallet", grasp: int = 0, **cfg: object) -> Trial:
    robot = StaticsRobot(get_object(name), grasp, StaticsConfig(), seed=3)
    return Trial(robot, BehaviourConfig(**cfg), EventLog())  # type: ignore[arg-type]


def _estimate(com: np.ndarray, std: np.ndarray, mass: float = 10.0) -> PayloadEstimate:
    trial = _trial()
    trial.read(1.0, dwell=True)
    est = trial.fit_estimate()
    return PayloadEstimate(
        **{
            **{k: getattr(est, k) for k in est.__dataclass_fields__},
            "mass_kg": mass,
            "com_m": com,
            "com_cov_m2": np.diag(std**2),
        }
    )


def test_worst_torque_takes_the_unobserved_direction_at_com_extent() -> None:
    trial = _trial(com_extent_m=0.5)
    g = np.array([0.0, 0.0, -9.81])
    tilted = np.array([9.81 * np.sin(0.5), 0.0, -9.81 * np.cos(0.5)])
    # COM known in x, y; z (along gravity at lift) never observed: σ = 1 m.
    est = _estimate(np.array([0.2, 0.0, 0.0]), np.array([1e-3, 1e-3, 1.0]))
    # At the lift orientation z does not matter: the torque is ~ m g x.
    assert worst_torque_nm(trial, est, g) == pytest.approx(10 * 9.81 * 0.2, rel=0.05)
    # Tilted, the COM may lie 0.5 m along z (the cap), not 3 m (3σ).
    expected = max(np.linalg.norm(np.cross([0.2, 0.0, z], 10 * tilted)) for z in (-0.5, 0.5))
    assert worst_torque_nm(trial, est, tilted) == pytest.approx(expected, rel=0.05)
    naive = np.linalg.norm(np.cross([0.2, 0.0, 0.0], 10 * tilted))
    assert worst_torque_nm(trial, est, tilted) > 1.5 * naive


def test_torque_ceiling_from_the_hold_and_after_a_slip() -> None:
    trial = _trial(torque_growth=1.25, grip_free_share=0.5)
    limit = trial.limits.ee1_max_torque_nm
    assert torque_ceiling_nm(trial, 100.0, settled=False) == pytest.approx(125.0)
    assert torque_ceiling_nm(trial, 1.0, settled=False) == pytest.approx(0.5 * limit)
    assert torque_ceiling_nm(trial, 30.0, settled=True) == pytest.approx(30.0)


def test_return_to_lift_reads_a_dwell_at_the_lift_pose() -> None:
    trial = _trial()
    trial.read(1.0, dwell=True)
    trial.R_lift = trial.robot.T_world_ee1().rotation
    trial.fit_estimate()
    trial.turn(np.array([0.0, 0.2, 0.0]))
    trial.read(1.0, dwell=True)
    trial.fit_estimate()
    n = len(trial.dwells)
    return_to_lift(trial)
    # Back at the lift pose, with a still reading there (it was skipped before).
    assert len(trial.dwells) == n + 1
    R = trial.robot.T_world_ee1().rotation
    assert (R.inv() * trial.R_lift).magnitude() < np.deg2rad(1.0)


def test_first_touches_meet_a_lattice_whose_com_lies_in_air() -> None:
    trial = _trial("truss", 2)
    trial.read(1.5, dwell=True)
    trial.R_lift = trial.robot.T_world_ee1().rotation
    trial.fit_estimate()
    trial.turn(np.array([0.3, 0.0, 0.0]))
    trial.read(1.0, dwell=True)
    trial.fit_estimate()
    return_to_lift(trial)
    found = initial_shape_probes(trial)
    # The COM of a box truss lies inside the box, in air: aiming at it alone met 1 of 4.
    assert found == trial.config.initial_probes
    assert trial.touches <= trial.config.max_touches


def test_a_turn_after_a_touch_takes_the_second_hand_off_first() -> None:
    trial = _trial()
    trial.read(1.0, dwell=True)
    est = trial.fit_estimate()
    up = -trial.gravity_ee1() / np.linalg.norm(trial.gravity_ee1())
    start = np.asarray(est.com_m) - 0.4 * up
    move = trial.guarded(start, up, 0.6)
    assert move.contact and trial.in_contact
    # The statics robot refuses a turn while EE2 touches (CollisionError): the trial
    # retracts first (this ended a stanchion trial as "collision").
    trial.turn(np.array([0.0, 0.1, 0.0]))
    assert not trial.in_contact
    assert [e["kind"] for e in trial.log.events].count("retract") == 1


def _probed(name: str, grasp: int, seed: int) -> tuple[Trial, np.ndarray]:
    """A trial after the lift, two COM-probe turns and the initial shape probes."""
    robot = StaticsRobot(get_object(name), grasp, StaticsConfig(), seed=seed)
    trial = Trial(robot, BehaviourConfig(), EventLog())
    trial.read(1.5, dwell=True)
    trial.R_lift = trial.robot.T_world_ee1().rotation
    trial.fit_estimate()
    for rv in ([0.2, 0.0, 0.0], [0.0, 0.2, 0.0]):
        trial.turn(np.array(rv))
        trial.read(1.0, dwell=True)
        trial.fit_estimate()
    return_to_lift(trial)
    initial_shape_probes(trial)
    return trial, -trial.gravity_ee1() / np.linalg.norm(trial.gravity_ee1())


def test_column_starts_at_the_lowest_point_the_arm_reaches() -> None:
    trial = _trial("hand_truck", 3)
    trial.read(1.0, dwell=True)
    up = -trial.gravity_ee1() / np.linalg.norm(trial.gravity_ee1())
    aim = np.array([-0.7, 0.35, 0.05])  # the COM's height, 0.7 m below the hand
    back = 0.54
    # The old start, 0.54 m under the aim, is out of reach: that touch was skipped.
    assert not trial.robot.reachable((aim - back * up)[None])[0]
    column = column_move(trial, aim, up, back, back, 0.6)
    assert column is not None
    start, travel = column
    assert trial.robot.reachable(start[None])[0]
    assert not trial.robot.reachable((start - 0.011 * up)[None])[0]  # none lower
    path = start + np.linspace(0.0, travel, 20)[:, None] * up
    assert trial.robot.reachable(path).all()
    assert float((start - aim) @ up) < 0.0  # still from below the aim


@pytest.mark.parametrize(
    ("name", "grasp", "seed"),
    [("hand_truck", 3, 0), ("truss", 3, 0), ("stanchion", 1, 0)],
)
def test_first_touches_find_a_contact_to_push_straight_up_on(
    name: str, grasp: int, seed: int
) -> None:
    # Sweep trials that ended out_of_reach / load_not_shared: the touches from below were
    # skipped (start out of reach), met a chord's flank, or met the stanchion's base at
    # the bottom of the arm's reach with no room to approach it.
    trial, up = _probed(name, grasp, seed)
    pts, nrm = trial.contact_arrays()
    standoff = trial.config.standoff_m
    ok = [
        float(-n @ up) >= np.cos(np.deg2rad(15.0))
        and bool(trial.robot.reachable((p - standoff * up)[None])[0])
        for p, n in zip(pts, nrm, strict=True)
    ]
    assert any(ok)
    assert trial.touches <= trial.config.max_touches


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_lattice_met_only_from_the_side_is_touched_from_below_there(seed: int) -> None:
    # truss grasp 4 (held by a bottom chord near its far end) ended out_of_reach: the
    # columns from below at the balancing places passed between the members, the side
    # touch toward the COM met a member, and the columns next to it were skipped as "met"
    # (by rounding, on these seeds). A column under the side contact meets its underside.
    robot = StaticsRobot(get_object("truss"), 4, StaticsConfig(), seed=seed)
    trial = Trial(robot, BehaviourConfig(), EventLog())
    trial.read(1.5, dwell=True)
    trial.R_lift = trial.robot.T_world_ee1().rotation
    trial.fit_estimate()
    com_probe(trial, 2)  # the grip is at its limit: the behaviour's own (small) turns
    return_to_lift(trial)
    initial_shape_probes(trial)
    up = -trial.gravity_ee1() / np.linalg.norm(trial.gravity_ee1())
    _, nrm = trial.contact_arrays()
    assert any(float(-n @ up) >= 0.5 for n in nrm)  # a contact a push can lift at
    assert trial.touches <= trial.config.max_touches


def test_the_ceiling_after_a_slip_leaves_room_below_what_the_grip_held() -> None:
    trial = _trial(slip_torque_share=0.8)
    trial.held_torque_nm = 50.0
    assert torque_ceiling_nm(trial, 30.0, settled=True) == pytest.approx(40.0)
    # a grip slip settles just inside the grip's limit: no room above the settled torque
    assert torque_ceiling_nm(trial, 45.0, settled=True) == pytest.approx(45.0)


def test_worst_torque_after_a_slip_is_anchored_on_the_measured_torque() -> None:
    trial = _trial()
    trial.read(1.0, dwell=True)
    assert trial.still_load is not None
    f_now, tau_now, g_now = trial.still_load
    mass = float(np.linalg.norm(f_now) / np.linalg.norm(g_now))
    # A one-reading estimate: COM poorly known across gravity too (σ 0.1 m).
    est = _estimate(np.array([0.2, 0.0, 0.0]), np.array([0.1, 0.1, 1.0]), mass=mass)
    box_now = worst_torque_nm(trial, est, g_now)
    # the box puts even the present pose well past the torque measured there
    assert box_now > 1.5 * float(np.linalg.norm(tau_now))
    anchored_now = worst_torque_nm(trial, est, g_now, anchored=True)
    assert anchored_now == pytest.approx(float(np.linalg.norm(tau_now)), rel=1e-6)
    tilted = np.asarray(Rotation.from_rotvec([0.0, 0.03, 0.0]).apply(g_now), dtype=float)
    assert worst_torque_nm(trial, est, tilted, anchored=True) < worst_torque_nm(trial, est, tilted)


def test_later_ceiling_grows_from_what_the_grip_held() -> None:
    trial = _trial(later_torque_growth=1.1, grip_free_share=0.1)
    limit = trial.limits.ee1_max_torque_nm
    trial.held_torque_nm = 50.0
    assert later_ceiling_nm(trial) == pytest.approx(55.0)
    trial.held_torque_nm = 1.0  # the free share of the hand's limit stays allowed
    assert later_ceiling_nm(trial) == pytest.approx(0.1 * limit)


@pytest.mark.parametrize("later", [False, True])
def test_a_later_com_probe_keeps_within_the_torque_the_grip_held(later: bool) -> None:
    # Hand-truck grasp 0 after its first COM probe: the best-ranked later turn is
    # predicted at ~51 N·m, above the ~42 N·m the grip has held, yet under the lift
    # ceiling (on truss grasp 4, seeds 6 and 7, such a turn slipped a grip that held 56.4
    # N·m and gave at 56.5).
    trial = _trial("hand_truck", 0, grip_free_share=0.1)
    trial.read(1.5, dwell=True)
    trial.R_lift = trial.robot.T_world_ee1().rotation
    trial.fit_estimate()
    trial.torque_ceiling_nm = 1e9  # the lift ceiling out of the way
    com_probe(trial, 2)
    return_to_lift(trial)
    held = trial.held_torque_nm
    n0 = len(trial.log.of_kind("com_probe"))
    assert com_probe(trial, 1, later=later) == 1
    (probe,) = trial.log.of_kind("com_probe")[n0:]
    if later:
        assert probe["predicted_torque_nm"] <= held
    else:  # the same turn without the later ceiling goes past what the grip held
        assert probe["predicted_torque_nm"] > 1.1 * held


def _lifted(grip_rating_nm: float = 31.0, **cfg: object) -> Trial:
    """Hand-truck grasp 0 lifted (a 28.4 N·m hold), the grip rated ``grip_rating_nm`` (a 1°
    turn with the COM up to 1 m along gravity may load it with ~34 N·m)."""
    robot = StaticsRobot(
        get_object("hand_truck"), 0, StaticsConfig(ee1_max_torque_nm=grip_rating_nm), seed=3
    )
    trial = Trial(robot, BehaviourConfig(**cfg), EventLog())  # type: ignore[arg-type]
    trial.read(1.5, dwell=True)
    trial.R_lift = trial.robot.T_world_ee1().rotation
    trial.fit_estimate()
    # the grip trusted with barely the hold's own torque: even a 1° turn may pass it
    trial.torque_ceiling_nm = 1.001 * float(np.linalg.norm(trial.last.tau1_nm))  # type: ignore[union-attr]
    return trial


def test_a_grip_that_allows_no_probe_turn_stops_with_grip_limit() -> None:
    """MuJoCo hand_truck grasp 1 (rated 4.1 N·m): no turn fitted the ceiling, the shape
    probes went on with the COM's height unknown and its injected slip was reported only
    by the robot's own stop 112.6 s later."""
    trial = _lifted()
    with pytest.raises(TrialStop) as stop:
        com_probe(trial, 2)
    assert stop.value.reason == "grip_limit"
    assert "no COM-probe turn fits the grip" in stop.value.detail
    assert trial.wrist_turns == 0
    assert trial.log.of_kind("com_probe_exhausted")


def test_no_grip_limit_stop_when_disabled_after_a_slip_or_under_the_rating() -> None:
    trial = _lifted(stop_unprobed_grip=False)
    assert com_probe(trial, 2) == 0
    assert trial.log.of_kind("com_probe_exhausted")
    # after a slip the settled ceiling is a cautious guess: the trial probes on
    trial = _lifted()
    trial.slip_recoveries = 1
    assert com_probe(trial, 2) == 0
    # a turn kept out only by the cautious ceiling, well under the grip's rating, is no
    # grip limit (statics pallet grasps 2 and 4: supported without a turn)
    trial = _lifted(grip_rating_nm=200.0)
    assert com_probe(trial, 2) == 0
