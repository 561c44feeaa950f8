"""The statics robot: equilibrium against hand-computed cases, contacts, limits, seeds."""

from __future__ import annotations

import numpy as np
import pytest

from heftkit.behaviour.robot import Robot
from heftkit.errors import CollisionError, ForceLimitError, InvalidValueError, ReachLimitError
from heftkit.sim.objects import get_object
from heftkit.sim.statics import StaticsConfig, StaticsRobot
from sensors import quiet_sensor

QUIET = quiet_sensor()
EXACT = StaticsConfig(
    ee1_sensor=QUIET, ee2_sensor=QUIET, contact_point_noise_m=0.0, contact_normal_noise_rad=0.0
)


def _box_robot(config: StaticsConfig = EXACT, seed: int = 0) -> StaticsRobot:
    # 10 kg crate 0.6 x 0.4 x 0.3, held at the middle of its +x side face from outside.
    return StaticsRobot(get_object("box"), 0, config, seed=seed)


def _ee1(robot: StaticsRobot, p_object: list[float]) -> np.ndarray:
    return robot.T_ee1_object().apply(np.array(p_object, dtype=float))


def _dir(robot: StaticsRobot, u_object: list[float]) -> np.ndarray:
    return np.asarray(robot.T_ee1_object().rotation.apply(np.array(u_object, dtype=float)))


def test_is_a_robot_and_holds_the_box_by_hand_computed_statics() -> None:
    robot = _box_robot()
    assert isinstance(robot, Robot)
    # EE1: z along the approach (−x of the box), x up. COM 0.3 m along z; gravity along −x.
    np.testing.assert_allclose(robot.com_ee1_m(), [0.0, 0.0, 0.3], atol=1e-12)
    w = robot.read_wrenches(0.5)
    assert len(w.t_s) == 50
    np.testing.assert_allclose(w.ee1.force_n, np.tile([-98.1, 0.0, 0.0], (50, 1)), atol=1e-9)
    np.testing.assert_allclose(w.ee1.torque_nm, np.tile([0.0, -29.43, 0.0], (50, 1)), atol=1e-9)
    np.testing.assert_allclose(w.ee2.force_n, 0.0, atol=1e-12)
    # The quaternion (w, x, y, z) maps world gravity to the sensor frame as the force shows.
    from scipy.spatial.transform import Rotation

    R = Rotation.from_quat(w.ee1.quat_world_sensor_wxyz[0], scalar_first=True)
    np.testing.assert_allclose(10.0 * R.inv().apply([0.0, 0.0, -9.81]), w.ee1.force_n[0])


def test_push_under_the_box_shares_the_load_by_statics() -> None:
    robot = _box_robot()
    up = _dir(robot, [0.0, 0.0, 1.0])
    out = robot.push(_ee1(robot, [-0.1, 0.0, 0.0]), up, 49.05)
    assert out.in_contact and not out.slid
    assert out.force_n == pytest.approx(49.05)
    np.testing.assert_allclose(out.point_m, _ee1(robot, [-0.1, 0.0, 0.0]), atol=1e-9)
    w = robot.read_wrenches(0.2)
    # EE1 carries w_g + w_2: f = (−98.1 + 49.05) x; τ = c × m g + p2 × f2.
    np.testing.assert_allclose(w.ee1.force_n[-1], [-49.05, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(w.ee1.torque_nm[-1], [0.0, -9.81, 0.0], atol=1e-9)
    # EE2 reads the object's reaction along its own z (the push direction).
    np.testing.assert_allclose(w.ee2.force_n[-1], [0.0, 0.0, -49.05], atol=1e-9)
    np.testing.assert_allclose(w.ee2.torque_nm[-1], 0.0, atol=1e-9)
    robot.retract()
    np.testing.assert_allclose(robot.read_wrenches(0.1).ee2.force_n, 0.0, atol=1e-12)


def test_guarded_moves_from_outside_inside_and_through_the_hand() -> None:
    robot = _box_robot()
    down = _dir(robot, [0.0, 0.0, -1.0])
    move = robot.guarded_move(_ee1(robot, [-0.1, 0.05, 0.5]), down, 0.4, 5.0)
    assert move.contact
    np.testing.assert_allclose(move.end_m, _ee1(robot, [-0.1, 0.05, 0.3]), atol=1e-9)
    np.testing.assert_allclose(move.normal, -down, atol=1e-9)
    assert move.travelled_m == pytest.approx(0.2)
    free = robot.guarded_move(_ee1(robot, [-0.1, -0.4, 0.5]), down, 0.4, 5.0)
    assert free.outcome == "free" and free.travelled_m == pytest.approx(0.4)
    t_before = robot.time_s
    with pytest.raises(CollisionError, match="inside the object"):
        robot.guarded_move(_ee1(robot, [-0.1, 0.0, 0.15]), down, 0.4, 5.0)
    with pytest.raises(CollisionError, match="clearance"):
        # Down past the held side face, 0.1 m from the holding hand.
        robot.guarded_move(_ee1(robot, [0.4, 0.0, 0.5]), down, 0.5, 5.0)
    assert robot.time_s == t_before  # nothing moved
    with pytest.raises(InvalidValueError, match="max_guarded_distance_m"):
        robot.guarded_move(_ee1(robot, [-0.1, -0.4, 0.5]), down, 5.0, 5.0)


def test_limits_raise_the_named_errors() -> None:
    robot = _box_robot()
    up = _dir(robot, [0.0, 0.0, 1.0])
    with pytest.raises(ForceLimitError):
        robot.push(_ee1(robot, [-0.1, 0.0, 0.0]), up, robot.limits.ee2_max_force_n + 1.0)
    far = robot.T_world_ee1().inverse().apply(np.array([3.0, 0.0, 0.0]))
    assert not robot.reachable(far[None])[0]
    assert not robot.reachable(np.zeros((1, 3)))[0]  # the holding hand's clearance
    with pytest.raises(ReachLimitError):
        robot.guarded_move(far, np.array([0.0, 0.0, 1.0]), 0.1, 5.0)
    with pytest.raises(InvalidValueError, match="max_wrist_turn_rad"):
        robot.turn_wrist([robot.limits.max_wrist_turn_rad + 0.1, 0.0, 0.0])
    robot.turn_wrist([0.6, 0.0, 0.0])
    robot.turn_wrist([0.6, 0.0, 0.0])
    before = robot.T_world_ee1().quat_wxyz()
    with pytest.raises(ReachLimitError, match="joint limit"):
        robot.turn_wrist([0.6, 0.0, 0.0])
    np.testing.assert_array_equal(robot.T_world_ee1().quat_wxyz(), before)


def test_same_seed_same_readings_other_seed_other_noise() -> None:
    def run(seed: int) -> np.ndarray:
        robot = StaticsRobot(get_object("chair"), 1, seed=seed)
        robot.turn_wrist([0.2, 0.1, 0.0])
        return robot.read_wrenches(1.0).ee1.force_n

    np.testing.assert_array_equal(run(5), run(5))
    assert not np.allclose(run(5), run(6))


def test_limits_report_the_support_friction() -> None:
    robot = StaticsRobot(get_object("box"), 0, StaticsConfig(support_friction=0.3), seed=0)
    assert robot.limits.ee2_friction_coeff == pytest.approx(0.3)


def test_motions_stream_the_wrenches_they_take_on_the_clock() -> None:
    robot = _box_robot()
    up = _dir(robot, [0.0, 0.0, 1.0])
    rate = robot.config.sample_rate_hz
    t0 = robot.time_s
    out = robot.push(_ee1(robot, [-0.1, 0.0, 0.0]), up, 49.05)
    w = out.wrenches
    assert w is not None
    # every sample of the motion, on the stream's clock, up to the moment it returned
    assert w.t_s[0] == pytest.approx(t0 + 1.0 / rate)
    assert robot.time_s - w.t_s[-1] < 1.0 / rate
    assert np.all(np.diff(w.t_s) > 0)
    # free approach (EE1 holds the weight alone), then the push settles (half the weight)
    np.testing.assert_allclose(w.ee1.force_n[0], [-98.1, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(w.ee1.force_n[-1], [-49.05, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(w.ee2.force_n[-1], [0.0, 0.0, -49.05], atol=1e-9)
    after = robot.read_wrenches(0.1)
    assert after.t_s[0] > w.t_s[-1]
    back = robot.retract()
    assert back is not None and back.t_s[0] > after.t_s[-1]
    np.testing.assert_allclose(back.ee2.force_n[-1], 0.0, atol=1e-12)
    move = robot.guarded_move(_ee1(robot, [-0.1, 0.05, 0.5]), _dir(robot, [0, 0, -1]), 0.4, 5.0)
    assert move.wrenches is not None and move.wrenches.t_s[0] > back.t_s[-1]
    # a 0.2 m guarded move at guarded_speed_m_s, after the transit from home
    assert (
        move.wrenches.t_s[-1] - move.wrenches.t_s[0] > 0.2 / robot.config.guarded_speed_m_s - 0.02
    )


def test_a_turn_streams_the_orientation_and_load_along_the_way() -> None:
    from scipy.spatial.transform import Rotation

    from heftkit.sim.logs import KickConfig

    for kicks in (0, 1):  # a kick during the turn too (turned into each sample's frame)
        cfg = StaticsConfig(
            ee1_sensor=QUIET,
            ee2_sensor=QUIET,
            settle_share=0.0,
            kicks=KickConfig(n_kicks=kicks),
            kick_window_s=1.01,
        )
        robot = StaticsRobot(get_object("box"), 0, cfg, seed=0)
        robot.read_wrenches(0.9)
        R0 = robot.T_world_ee1().rotation
        stream = robot.turn_wrist([0.0, 0.3, 0.0])
        assert stream is not None
        R = Rotation.from_quat(stream.ee1.quat_world_sensor_wxyz, scalar_first=True)
        # from the start pose to the end pose, steadily, then held while it settles
        assert (R0.inv() * R[0]).magnitude() < 0.02
        np.testing.assert_allclose((R0.inv() * R[-1]).as_rotvec(), [0.0, 0.3, 0.0], atol=1e-9)
        assert np.all(np.diff((R0.inv() * R).magnitude()) >= -1e-12)
        # the force is the weight in each sample's sensor frame (kick aside)
        g = R.inv().apply([0.0, 0.0, -9.81 * robot.object.mass_kg])
        off = np.linalg.norm(stream.ee1.force_n - g, axis=1)
        if kicks:
            assert 1.0 < off.max() <= max(cfg.kicks.force_range_n)
        else:
            np.testing.assert_allclose(off, 0.0, atol=1e-9)
