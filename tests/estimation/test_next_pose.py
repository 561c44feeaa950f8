import numpy as np
import pytest

from heftkit import ConfigError
from heftkit.estimation import JointPayloadEstimator, NextPoseConfig, propose_from_estimate
from heftkit.sim.logs import PoseSchedule, SensorNoise, simulate_log


def test_after_one_pose_it_asks_for_the_largest_tilt(payload) -> None:
    log = simulate_log(payload, PoseSchedule(n_poses=1), SensorNoise(), seed=0)
    est = JointPayloadEstimator().fit(log.samples).estimate_
    props = propose_from_estimate(est, NextPoseConfig(max_tilt_deg=30))
    best = props[0]
    assert best.tilt_deg == pytest.approx(30.0)
    repeat = next(p for p in props if p.tilt_deg == 0.0)
    assert best.expected_info_gain_nats > repeat.expected_info_gain_nats + 1.0
    assert all(p.tilt_deg <= 30.0 + 1e-9 for p in props)
    # The predicted std along gravity falls from ~prior to cm level or better.
    assert best.com_std_after_m[2] < 0.05 < np.sqrt(est.com_cov_m2[2, 2])


def test_gain_shrinks_once_the_com_is_known(payload) -> None:
    one = simulate_log(payload, PoseSchedule(n_poses=1), SensorNoise(), seed=0)
    six = simulate_log(payload, PoseSchedule(n_poses=6), SensorNoise(), seed=0)
    g1 = propose_from_estimate(JointPayloadEstimator().fit(one.samples).estimate_)[0]
    g6 = propose_from_estimate(JointPayloadEstimator().fit(six.samples).estimate_)[0]
    assert g6.expected_info_gain_nats < 0.2 * g1.expected_info_gain_nats


def test_config_validation() -> None:
    with pytest.raises(ConfigError, match="max_tilt_deg"):
        NextPoseConfig(max_tilt_deg=120)
