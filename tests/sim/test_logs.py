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


def test_real_sensor_effects_are_off_by_default_and_bit_identical() -> None:
    from heftkit.sim.logs import SensorErrors

    a = simulate_log(TRUTH, PoseSchedule(n_poses=3), SensorNoise(), seed=5)
    b = simulate_log(TRUTH, PoseSchedule(n_poses=3), SensorNoise(), seed=5, errors=SensorErrors())
    np.testing.assert_array_equal(a.samples.force_n, b.samples.force_n)
    np.testing.assert_array_equal(
        a.samples.quat_world_sensor_wxyz, b.samples.quat_world_sensor_wxyz
    )
    assert b.truth.saturated_mask is None and b.truth.swap_time_s is None


def test_orientation_error_moves_only_the_reported_pose() -> None:
    from heftkit.sim.logs import SensorErrors

    clean = simulate_log(TRUTH, PoseSchedule(n_poses=4), NOISELESS, seed=1)
    err = simulate_log(
        TRUTH,
        PoseSchedule(n_poses=4),
        NOISELESS,
        seed=1,
        errors=SensorErrors(orientation_error_std_deg=0.2),
    )
    np.testing.assert_allclose(err.samples.force_n, clean.samples.force_n, atol=1e-12)
    st = clean.truth.static_mask
    r_true = Rotation.from_quat(clean.samples.quat_world_sensor_wxyz[st], scalar_first=True)
    r_rep = Rotation.from_quat(err.samples.quat_world_sensor_wxyz[st], scalar_first=True)
    angle = np.degrees((r_true.inv() * r_rep).magnitude())
    assert 0.01 < np.median(angle) < 1.0
    assert err.truth.orientation_errors_rad is not None
    assert err.truth.orientation_errors_rad.shape == (4, 3)


def test_per_axis_noise_drift_clipping_tool_and_swap() -> None:
    from heftkit.sim.logs import PayloadSwap, SensorErrors, combined_payload

    sched = PoseSchedule(n_poses=1, dwell_s=20.0)
    noisy = simulate_log(TRUTH, sched, SensorNoise(force_axis_scale=(1.0, 1.0, 6.0)), seed=2)
    std = noisy.samples.force_n.std(axis=0)
    assert std[2] == pytest.approx(1.8, rel=0.1) and std[0] == pytest.approx(0.3, rel=0.1)
    drift = simulate_log(
        TRUTH, sched, NOISELESS, seed=2, errors=SensorErrors(force_bias_drift_n=1.0)
    )
    f = drift.samples.force_n
    assert np.linalg.norm(f[-1] - f[0]) == pytest.approx(1.0, rel=1e-9)
    limit = float(np.abs(noisy.samples.force_n[:, 2]).min()) + 0.1
    clip = simulate_log(
        TRUTH, sched, SensorNoise(), seed=2, errors=SensorErrors(force_range_n=limit)
    )
    assert clip.truth.saturated_mask is not None and clip.truth.saturated_mask.any()
    assert np.abs(clip.samples.force_n).max() <= limit
    hand = PayloadTruth(mass_kg=1.5, com_m=np.array([0.0, 0.0, 0.05]))
    tool = simulate_log(TRUTH, sched, NOISELESS, seed=2, errors=SensorErrors(tool=hand))
    both = combined_payload(TRUTH, hand)
    assert both.mass_kg == pytest.approx(11.5) and tool.truth.estimand.mass_kg == pytest.approx(
        11.5
    )
    assert np.linalg.norm(tool.samples.force_n[0] - TRUTH.force_bias_n) == pytest.approx(
        11.5 * 9.80665
    )
    other = PayloadTruth(mass_kg=4.0, com_m=np.zeros(3))
    swapped = simulate_log(
        TRUTH, PoseSchedule(n_poses=3), NOISELESS, seed=2, swap=PayloadSwap(other, after_dwell=0)
    )
    t_swap = swapped.truth.swap_time_s
    assert t_swap is not None and swapped.truth.dwell_intervals_s[0][1] < t_swap
    late = swapped.truth.static_mask & (swapped.samples.t_s > t_swap)
    weights = np.linalg.norm(swapped.samples.force_n[late] - TRUTH.force_bias_n, axis=1)
    np.testing.assert_allclose(weights, 4.0 * 9.80665, rtol=1e-9)
    with pytest.raises(ConfigError, match="after_dwell"):
        simulate_log(TRUTH, PoseSchedule(n_poses=2), swap=PayloadSwap(other, after_dwell=1))
