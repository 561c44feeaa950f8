"""The statics robot's physics: grip limit, friction cone, slips, reach, sensor noise."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from heftkit.sim.logs import KickConfig, SensorNoise
from heftkit.sim.objects import get_object
from heftkit.sim.statics import (
    GripConfig,
    ReachModel,
    SlipInjection,
    StaticsConfig,
    StaticsRobot,
    WristSensorConfig,
    limb_length_m,
)
from heftkit.sim.statics.grip import grip_utilisation
from sensors import quiet_sensor

QUIET = quiet_sensor()


def _cfg(**kw: object) -> StaticsConfig:
    base: dict[str, object] = {
        "ee1_sensor": QUIET,
        "ee2_sensor": QUIET,
        "contact_point_noise_m": 0.0,
        "contact_normal_noise_rad": 0.0,
    }
    base.update(kw)
    return StaticsConfig(**base)  # type: ignore[arg-type]


def test_a_weak_grip_lets_the_object_turn_to_a_new_equilibrium_on_the_limit() -> None:
    # Box held at its side: 29.43 N·m of gravity torque. A 20 N·m grip cannot hold it.
    grip = GripConfig(max_force_n=500.0, max_torque_nm=20.0)
    robot = StaticsRobot(get_object("box"), 0, _cfg(grip=grip))
    assert robot.lift_slip_rad > 0.1
    w = robot.read_wrenches(0.1)
    util = grip_utilisation(w.ee1.force_n[-1], w.ee1.torque_nm[-1], grip)
    assert util == pytest.approx(1.0, abs=0.02)  # settled on the limit
    # The COM swung toward below the grasp: its horizontal lever shrank.
    g = robot.T_world_ee1().rotation.inv().apply([0.0, 0.0, -1.0])
    c = robot.com_ee1_m()
    assert np.linalg.norm(c - (c @ g) * g) < 0.3 * 0.8
    # A strong grip holds it upright.
    assert StaticsRobot(get_object("box"), 0, _cfg()).lift_slip_rad == 0.0


def test_a_wrist_turn_past_the_grip_limit_starts_a_visible_slip() -> None:
    # Box held on its top face 0.2 m from the COM: 19.6 N·m, within a 21 N·m grip. Tilting
    # the COM outward lengthens the lever (up to 0.25 m): the grip gives.
    grip = GripConfig(max_force_n=500.0, max_torque_nm=21.0)
    robot = StaticsRobot(get_object("box"), 2, _cfg(grip=grip, settle_share=0.0))
    assert robot.lift_slip_rad == 0.0 and len(robot.slip_events) == 0
    for rv in ([0.3, 0.0, 0.0], [-0.6, 0.0, 0.0], [0.3, 0.3, 0.0], [0.0, -0.6, 0.0]):
        robot.turn_wrist(rv)
        if robot.slip_events:
            break
    assert len(robot.slip_events) == 1
    event = robot.slip_events[0]
    assert event.cause == "grip" and event.t_s == pytest.approx(robot.time_s)
    # The stream shows gravity turning in the sensor frame while the wrist is still.
    w = robot.read_wrenches(1.0)
    f = w.ee1.force_n
    angle = np.arccos(np.clip(f[0] @ f[-1] / np.linalg.norm(f[0]) / np.linalg.norm(f[-1]), -1, 1))
    assert angle == pytest.approx(0.0, abs=1e-6)  # the force is gravity: it stays
    tau = w.ee1.torque_nm
    assert np.linalg.norm(tau[-1]) < np.linalg.norm(tau[0]) - 0.1  # the lever shrinks
    assert np.allclose(w.ee1.quat_world_sensor_wxyz, w.ee1.quat_world_sensor_wxyz[0])


def test_an_injected_slip_starts_when_configured_and_is_recorded() -> None:
    slip = SlipInjection(t_s=2.0, angle_rad=0.2, rate_rad_s=0.5)
    robot = StaticsRobot(get_object("chair"), 1, _cfg(slips=(slip,)))
    w = robot.read_wrenches(3.0)
    np.testing.assert_allclose(robot.slip_events_t_s, [2.0])
    assert robot.slip_events[0].cause == "injected"
    tau = np.linalg.norm(w.ee1.torque_nm - w.ee1.torque_nm[0], axis=1)
    before, during = w.t_s < 2.0, (w.t_s > 2.05) & (w.t_s < 2.4)
    assert np.all(tau[before] < 1e-9) and np.all(tau[during] > 1e-3)
    # After it, the object has turned by the injected angle about EE1's origin.
    clean = StaticsRobot(get_object("chair"), 1, _cfg())
    turned = (robot.T_ee1_object().rotation * clean.T_ee1_object().rotation.inv()).magnitude()
    assert turned == pytest.approx(0.2, abs=1e-9)


def test_a_push_outside_the_friction_cone_slides_and_pushes_less() -> None:
    robot = StaticsRobot(get_object("box"), 0, _cfg(support_friction=0.3))
    T = robot.T_ee1_object()
    point = T.apply(np.array([-0.1, 0.0, 0.0]))
    # Inside the cone (15° off the bottom's inward normal, tan 15° = 0.27 < 0.3): sticks.
    for tilt_deg, slides in ((15.0, False), (40.0, True)):
        t = np.deg2rad(tilt_deg)
        d = np.asarray(T.rotation.apply([np.sin(t), 0.0, np.cos(t)]))
        out = robot.push(point, d, 40.0)
        assert out.in_contact and out.slid is slides
        if slides:
            assert out.force_n < 40.0
            # Coulomb: the force reached lies on the cone's edge, normal part kept.
            assert out.force_n == pytest.approx(40.0 * np.cos(t) * np.hypot(1.0, 0.3), rel=1e-6)
            assert np.linalg.norm(out.point_m - point) == pytest.approx(0.03, abs=1e-6)
        else:
            assert out.force_n == pytest.approx(40.0)
            np.testing.assert_allclose(out.point_m, point, atol=1e-9)
        robot.retract()


def test_reach_is_a_shell_from_the_limb_lengths() -> None:
    links = [(0.28650, -0.11700), (0.28650, -0.11700), (0.19250, -0.11700)]
    arm = sum(np.hypot(x, y) for x, y in links) + np.hypot(0.20739, -0.121) + 0.0263755
    assert limb_length_m() == pytest.approx(arm + 0.12)
    reach = ReachModel.robosimian()
    shoulder = np.asarray(reach.support_shoulder_world_m)
    assert shoulder[1] == pytest.approx(0.20940)
    far = 1.0 * reach.max_radius_m
    u = np.array([0.6, 0.0, -0.8])
    pts = shoulder + np.outer([0.5 * reach.min_radius_m, 0.5, far - 1e-3, far + 1e-3], u)
    holding = np.array([10.0, 0.0, 0.0])
    assert reach.support_reaches(pts, holding).tolist() == [False, True, True, False]
    # Not a box: the same x, y, z extents reached along an axis fail on the diagonal.
    r = 0.95 * reach.max_radius_m
    assert reach.support_reaches((shoulder + np.array([r, 0.0, 0.0]))[None], holding)[0]
    assert not reach.support_reaches((shoulder + np.array([r, 0.0, -r]))[None], holding)[0]
    # The holding hand's clearance ball is excluded.
    near = shoulder + 0.5 * u
    assert not reach.support_reaches(near[None], near + np.array([0.05, 0.0, 0.0]))[0]


def test_noise_statistics_follow_the_sensor_model() -> None:
    sensor = WristSensorConfig(
        noise=SensorNoise(force_std_n=0.2, torque_std_nm=0.01),
        force_drift_max_n_s=0.0,
        torque_drift_max_nm_s=0.0,
    )
    robot = StaticsRobot(get_object("stanchion"), 1, _cfg(ee1_sensor=sensor), seed=3)
    w = robot.read_wrenches(40.0)
    y = np.hstack([w.ee1.force_n, w.ee1.torque_nm])
    std = y.std(axis=0)
    np.testing.assert_allclose(std, sensor.std, rtol=0.05)
    assert std[2] > 2.0 * std[0]  # Fz noisier than Fx
    bias_f, _ = robot.sensor_bias()
    truth = robot.object.mass_kg * robot.T_world_ee1().rotation.inv().apply([0.0, 0.0, -9.81])
    np.testing.assert_allclose(y[:, :3].mean(axis=0) - truth, bias_f[:3], atol=0.01)


def test_drift_and_kicks_show_in_the_stream() -> None:
    sensor = WristSensorConfig(
        noise=SensorNoise(force_std_n=0.0, torque_std_nm=0.0),
        force_bias_max_n=0.0,
        force_drift_max_n_s=0.01,
    )
    robot = StaticsRobot(
        get_object("box"),
        0,
        _cfg(ee1_sensor=sensor, kicks=KickConfig(n_kicks=1), kick_window_s=5.0),
        seed=4,
    )
    w = robot.read_wrenches(20.0)
    f = w.ee1.force_n
    late = w.t_s > 15.0
    # Linear drift between t = 15 s and 20 s, no kick there.
    slope = np.polyfit(w.t_s[late], f[late, 0], 1)[0]
    assert slope == pytest.approx(robot._ee1.drift_per_s[0], abs=1e-9)
    jump = np.abs(np.diff(f, axis=0)).max()
    assert jump > 1.0  # the kick's pulse


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_same_seed_same_trial(seed: int) -> None:
    def trial() -> np.ndarray:
        r = StaticsRobot(get_object("pallet"), 0, seed=seed)
        r.turn_wrist([0.1, 0.0, 0.05])
        a = r.read_wrenches(0.3)
        return np.hstack([a.ee1.force_n, a.ee2.torque_nm])

    np.testing.assert_array_equal(trial(), trial())
