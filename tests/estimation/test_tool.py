import numpy as np
import pytest

from heftkit.errors import ConfigError, InvalidValueError
from heftkit.estimation import JointPayloadEstimator, ToolModel, com_in_frame, subtract_tool
from heftkit.sim.logs import PayloadTruth, PoseSchedule, simulate_log
from heftkit.spatial import Transform


def _fit(mass, com, seed):
    log = simulate_log(
        PayloadTruth(mass, np.asarray(com, dtype=float)), PoseSchedule(n_poses=6), seed=seed
    )
    return JointPayloadEstimator().fit(log.samples).estimate_


def test_subtracting_the_hand_is_exact_in_theta_space() -> None:
    hand = ToolModel.from_mass_com(
        2.0, [0.0, 0.0, 0.05], Transform.from_quat_wxyz([1, 0, 0, 0], [0, 0, 0.03])
    )
    np.testing.assert_allclose(hand.com_sensor_m, [0, 0, 0.08])
    m, c = 2.0 + 8.0, (2.0 * np.array([0, 0, 0.08]) + 8.0 * np.array([0.1, 0.05, -0.2])) / 10.0
    total = _fit(m, c, 1)
    payload = subtract_tool(total, hand)
    assert payload.mass_kg == pytest.approx(total.mass_kg - 2.0)
    np.testing.assert_allclose(payload.theta[1:4], total.theta[1:4] - 2.0 * hand.com_sensor_m)
    np.testing.assert_allclose(payload.com_m, [0.1, 0.05, -0.2], atol=3e-3)
    np.testing.assert_array_equal(payload.force_bias_n, total.force_bias_n)


def test_empty_hand_estimate_adds_its_uncertainty() -> None:
    empty = _fit(1.5, [0.0, 0.02, -0.05], 2)
    hand = ToolModel.from_estimate(empty)
    assert hand.source == "empty-hand log" and hand.mass_moment_cov[0, 0] > 0
    total = _fit(9.5, (1.5 * np.array([0, 0.02, -0.05]) + 8 * np.array([0.1, 0, -0.2])) / 9.5, 3)
    payload = subtract_tool(total, hand)
    assert payload.mass_std_kg**2 == pytest.approx(total.mass_std_kg**2 + empty.theta_cov[0, 0])
    assert payload.mass_kg == pytest.approx(8.0, abs=4 * payload.mass_std_kg)


def test_no_payload_left_and_bad_tools_raise() -> None:
    total = _fit(3.0, [0, 0, -0.1], 4)
    with pytest.raises(InvalidValueError, match="no payload"):
        subtract_tool(total, ToolModel.from_mass_com(3.5, [0, 0, 0]))
    with pytest.raises(ConfigError, match="mass_kg"):
        ToolModel(-1.0, np.zeros(3))


def test_com_in_a_rotated_offset_frame() -> None:
    est = _fit(5.0, [0.1, 0.2, -0.3], 5)
    T = Transform.from_quat_wxyz([0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.1])  # half turn about x
    com, cov = com_in_frame(est, T)
    np.testing.assert_allclose(com, [est.com_m[0], -est.com_m[1], -(est.com_m[2] - 0.1)])
    np.testing.assert_allclose(np.trace(cov), np.trace(est.com_cov_m2))
