"""The MuJoCo hand's grip rating: looked up per grasp for the rated hand, nominal otherwise,
and measured by turning gravity with the arm still."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from heftkit.sim.mujoco.config import MujocoConfig
from heftkit.sim.mujoco.rating import (
    GRIP_RATINGS_NM,
    RATED_CONFIG,
    RATING_SHARE,
    grip_rating_nm,
)


def test_the_rated_config_is_the_default_hand() -> None:
    cfg = MujocoConfig()
    assert {name: getattr(cfg, name) for name in RATED_CONFIG} == RATED_CONFIG


#: A grasp and rating put into the table by the tests (the session-8 hand held every
#: paper grasp through every gravity turn, so the shipped table may be empty).
_WEAK = ("truss", 0)
_WEAK_NM = 66.5


@pytest.fixture
def weak_table(monkeypatch: pytest.MonkeyPatch) -> None:
    from heftkit.sim.mujoco import rating

    monkeypatch.setitem(rating.GRIP_RATINGS_NM, _WEAK, _WEAK_NM)


def test_a_measured_grasp_reports_its_rating_below_the_nominal(weak_table: None) -> None:
    cfg = MujocoConfig()
    for (name, grasp), rating in GRIP_RATINGS_NM.items():
        assert 0 < rating < cfg.ee1_max_torque_nm
        assert grip_rating_nm(name, grasp, cfg) == rating
    assert grip_rating_nm(*_WEAK, cfg) == _WEAK_NM


def test_an_unmeasured_grasp_or_another_hand_gets_the_nominal_rating(weak_table: None) -> None:
    cfg = MujocoConfig()
    assert ("pallet", 0) not in GRIP_RATINGS_NM
    assert grip_rating_nm("pallet", 0, cfg) == cfg.ee1_max_torque_nm
    for change in (
        {"grip_force_n": 3000.0},
        {"pad_friction": 1.0},
        {"impratio": 10.0},
        {"fine_pads": False},
        {"pad_condim": 4},
        {"pad_rolling_friction_m": 0.001},
        {"noslip_iterations": 10},
        {"jaw_damping_ns_per_m": 5000.0},
        {"pad_nub_height_m": 0.01},
    ):
        other = dataclasses.replace(cfg, **change)
        assert grip_rating_nm(*_WEAK, other) == other.ee1_max_torque_nm


def test_the_rating_never_exceeds_the_nominal(weak_table: None) -> None:
    low = dataclasses.replace(MujocoConfig(), ee1_max_torque_nm=0.5 * _WEAK_NM)
    assert grip_rating_nm(*_WEAK, low) == 0.5 * _WEAK_NM


@pytest.mark.slow
def test_a_weak_grip_gives_in_the_gravity_turns_and_the_robot_is_restored() -> None:
    from heftkit.sim.mujoco import MujocoRobot
    from heftkit.sim.mujoco.rating import measure_grip_rating

    # truss g0 (a rod pinch on fine pads) with a twentieth of the squeeze: it gives in
    # the turns (the full hand holds it through every one; with session 9's wider rolling
    # patch a tenth, 600 N, held through every turn too)
    weak = MujocoConfig(grip_force_n=300.0)
    robot = MujocoRobot("truss", 0, weak, raise_on_slip=False)
    assert robot.limits.ee1_max_torque_nm == weak.ee1_max_torque_nm  # not the rated hand
    pose, t0 = robot.motion.T_sensor_object(), robot.time_s
    g0 = robot.motion.engine.gravity.copy()
    res = measure_grip_rating(robot)
    assert len(res.gave_nm) == 8
    assert res.rating_nm is not None
    gave = [v for v in res.gave_nm if v is not None]
    assert res.rating_nm == pytest.approx(RATING_SHARE * min(gave))
    assert min(gave) >= res.hold_nm > 0
    # the robot is back where it was: same time, gravity and object pose in the hand
    assert robot.time_s == t0
    np.testing.assert_array_equal(robot.motion.engine.gravity, g0)
    np.testing.assert_array_equal(robot.motion.engine.model.opt.gravity, g0)
    after = robot.motion.T_sensor_object()
    np.testing.assert_allclose(after.translation_m, pose.translation_m, atol=1e-12)


@pytest.mark.slow
def test_a_firm_grip_holds_through_every_gravity_turn() -> None:
    from heftkit.sim.mujoco import MujocoRobot
    from heftkit.sim.mujoco.rating import measure_grip_rating

    robot = MujocoRobot("stanchion", 0, raise_on_slip=False)
    res = measure_grip_rating(robot)
    assert res.rating_nm is None
    assert all(v is None for v in res.gave_nm)
    assert robot.limits.ee1_max_torque_nm == MujocoConfig().ee1_max_torque_nm


def test_a_reseated_grip_gets_its_own_rating_or_the_nominal(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from heftkit.sim.mujoco import rating

    cfg = MujocoConfig()
    # no paper grasp re-seats with the session-7 hand; the table's lookup is still per seat
    monkeypatch.setitem(rating.RESEATED_GRIP_RATINGS_NM, ("truss", 0, 2), 12.5)
    assert grip_rating_nm("truss", 0, cfg, 2) == 12.5
    # the best grip's table does not hold for another seat
    assert grip_rating_nm("truss", 0, cfg, 3) == cfg.ee1_max_torque_nm
    monkeypatch.setitem(rating.GRIP_RATINGS_NM, ("truss", 0), 40.0)
    assert grip_rating_nm("truss", 0, cfg, 0) == 40.0


def test_the_rest_creep_test_refuses_a_hold_that_is_not_positive() -> None:
    from heftkit.errors import InvalidValueError
    from heftkit.sim.mujoco.rating import measure_rest_creep

    with pytest.raises(InvalidValueError, match=r"-1\.0"):
        measure_rest_creep(None, hold_s=-1.0)  # type: ignore[arg-type]


@pytest.mark.slow
def test_the_rod_pinch_that_crept_at_rest_holds_with_the_wider_rolling_patch() -> None:
    from heftkit.sim.mujoco import MujocoRobot
    from heftkit.sim.mujoco.rating import REST_CREEP_MPS, measure_rest_creep

    # truss g4 (the bottom chord on fine pads, ~80 N·m at rest): the session-8 pads'
    # rolling friction (0.01 m) let the rod roll 0.16 mm/s; the default's does not
    old = MujocoConfig(pad_rolling_friction_m=0.01)
    crept = measure_rest_creep(MujocoRobot("truss", 4, old, raise_on_slip=False), hold_s=3.0)
    assert crept.creeps and crept.rate_mps > 5 * REST_CREEP_MPS
    assert crept.moved_m == pytest.approx(3.0 * crept.rate_mps)
    robot = MujocoRobot("truss", 4, raise_on_slip=False)
    pose, t0 = robot.motion.T_sensor_object(), robot.time_s
    held = measure_rest_creep(robot, hold_s=3.0)
    assert not held.creeps
    assert held.hold_nm > 60.0  # the sustained moment that made the old pads creep
    # the robot is back where it was
    assert robot.time_s == t0
    after = robot.motion.T_sensor_object()
    np.testing.assert_allclose(after.translation_m, pose.translation_m, atol=1e-12)
