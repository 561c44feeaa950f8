import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from heftkit import ConfigError
from heftkit.sim.logs import KickConfig, PayloadTruth, PoseSchedule, SensorNoise, simulate_log

TRUTH = PayloadTruth(
    mass_kg=10.0,
    com_m=np.array([0.2, 0.0, -0.3]),
    force_bias_n=np.array([1.0, 2.0, 3.0]),
    torque_bias_nm=np.array([0.1, 0.2, 0.3]),
)
NOISELESS = SensorNoise(force_std_n=0.0, torque_std_nm=0.0)


def test_static_samples_follow_the_contract() -> None:
    """At rest: f = Rᵀ(0, 0, −m g) + b_f and τ = c × (f − b_f) + b_τ."""
    log = simulate_log(TRUTH, PoseSchedule(n_poses=4), NOISELESS, gravity_mps2=9.81, seed=0)
    s, st = log.samples, log.truth.static_mask
    rot = Rotation.from_quat(s.quat_world_sensor_wxyz[st], scalar_first=True)
    f_pay = rot.inv().apply([0.0, 0.0, -10.0 * 9.81])
    np.testing.assert_allclose(s.force_n[st], f_pay + TRUTH.force_bias_n, atol=1e-9)
    np.testing.assert_allclose(
        s.torque_nm[st], np.cross(TRUTH.com_m, f_pay) + TRUTH.torque_bias_nm, atol=1e-9
    )
    # Four poses: the start and three tilted by 35 degrees.
    tilts = np.degrees(np.arccos(np.clip(-rot.inv().apply([0, 0, -1.0])[:, 2], -1, 1)))
    assert tilts.max() == pytest.approx(35.0, abs=1e-6)


def test_motion_adds_inertial_forces() -> None:
    log = simulate_log(TRUTH, PoseSchedule(n_poses=2, move_s=0.5), NOISELESS, seed=0)
    s, st = log.samples, log.truth.static_mask
    rot = Rotation.from_quat(s.quat_world_sensor_wxyz, scalar_first=True)
    f_static = rot.inv().apply([0.0, 0.0, -10.0 * 9.80665]) + TRUTH.force_bias_n
    moving_err = np.linalg.norm(s.force_n[~st] - f_static[~st], axis=1).max()
    assert moving_err > 0.5  # a fast move: centripetal and tangential terms of several N


def test_kicks_spikes_and_nans_are_marked_non_static() -> None:
    log = simulate_log(
        TRUTH,
        PoseSchedule(n_poses=3),
        SensorNoise(spike_rate=0.01, nan_rate=0.01),
        KickConfig(n_kicks=2),
        seed=3,
    )
    assert len(log.truth.kick_intervals_s) == 2
    assert not np.any(log.truth.static_mask & ~log.samples.valid_mask)
    t0, t1 = log.truth.kick_intervals_s[0]
    inside = (log.samples.t_s >= t0) & (log.samples.t_s <= t1)
    assert not np.any(log.truth.static_mask[inside])


def test_config_errors_name_the_field() -> None:
    with pytest.raises(ConfigError, match="tilt_deg"):
        PoseSchedule(tilt_deg=120)
    with pytest.raises(ConfigError, match="nan_rate"):
        SensorNoise(nan_rate=1.5)
