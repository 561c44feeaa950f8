import itertools

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from heftkit import InsufficientDataError, NotFittedError
from heftkit.estimation import JointPayloadEstimator, PayloadConfig, WrenchSamples
from heftkit.sim.logs import (
    KickConfig,
    PayloadTruth,
    PoseSchedule,
    SensorNoise,
    random_payload,
    simulate_log,
)

NOISELESS = SensorNoise(force_std_n=0.0, torque_std_nm=0.0)


def maha2(est, truth: PayloadTruth) -> float:
    e = est.com_m - truth.com_m
    return float(e @ np.linalg.solve(est.com_cov_m2, e))


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000), st.integers(3, 8), st.floats(20.0, 45.0))
@example(1884, 3, 20.0)  # the ill-conditioned case Hypothesis found on a clean run
def test_exact_recovery_without_noise(seed, n_poses, tilt) -> None:
    rng = np.random.default_rng(seed)
    truth = random_payload(rng)
    log = simulate_log(truth, PoseSchedule(n_poses=n_poses, tilt_deg=tilt), NOISELESS, seed=seed)
    est = JointPayloadEstimator().fit(log.samples).estimate_
    assert est.mass_kg == pytest.approx(truth.mass_kg, rel=1e-6)
    np.testing.assert_allclose(est.com_m, truth.com_m, atol=1e-6)
    np.testing.assert_allclose(est.force_bias_n, truth.force_bias_n, atol=1e-5)
    # The torque bias is held to the same 1 µm as the COM, as a moment at the object's weight:
    # the normal equations of an ill-conditioned schedule (3 poses, 20° tilt; Hypothesis found
    # seed 1884) leave a 3e-8 m COM error, i.e. 2.3e-6 N·m of torque bias at 7.8 kg.
    torque_atol_nm = 1e-6 * truth.mass_kg * 9.81
    np.testing.assert_allclose(est.torque_bias_nm, truth.torque_bias_nm, atol=torque_atol_nm)


def test_noisy_log_meets_targets_and_is_calibrated(payload) -> None:
    log = simulate_log(payload, PoseSchedule(n_poses=6, tilt_deg=35), SensorNoise(), seed=3)
    est = JointPayloadEstimator().fit(log.samples).estimate_
    assert abs(est.mass_kg - payload.mass_kg) / payload.mass_kg < 0.002
    assert np.linalg.norm(est.com_m - payload.com_m) < 0.002
    assert maha2(est, payload) < 9.0  # inside the 3σ ellipsoid
    assert est.mass_std_kg > 0 and np.all(np.linalg.eigvalsh(est.com_cov_m2) > 0)
    assert est.diagnostics is not None
    assert est.diagnostics.force_noise_n == pytest.approx(0.3, rel=0.15)
    assert est.diagnostics.torque_noise_nm == pytest.approx(0.02, rel=0.15)


def test_kicks_spikes_and_nan_rows_are_rejected_and_counted(payload) -> None:
    log = simulate_log(
        payload,
        PoseSchedule(n_poses=6),
        SensorNoise(spike_rate=0.005, nan_rate=0.005),
        KickConfig(n_kicks=3),
        seed=11,
    )
    est = JointPayloadEstimator().fit(log.samples).estimate_
    d = est.diagnostics
    assert d is not None
    n_nan = int((~log.samples.valid_mask).sum())
    assert d.n_invalid == n_nan > 0
    assert d.n_outliers > 20  # three kicks of 0.2 s at 100 Hz and the spikes
    assert est.n_rejected == est.n_samples - est.n_used == d.n_invalid + d.n_moving + d.n_outliers
    assert abs(est.mass_kg - payload.mass_kg) / payload.mass_kg < 0.005
    assert np.linalg.norm(est.com_m - payload.com_m) < 0.005
    assert any("gross errors" in w for w in est.warnings)


def test_without_robustness_a_kick_would_hurt(payload) -> None:
    """The same kicked log through plain least squares is far worse: the rejection matters."""
    from heftkit.estimation import LeastSquaresPayloadEstimator

    log = simulate_log(
        payload, PoseSchedule(n_poses=5), SensorNoise(), KickConfig(n_kicks=3), seed=5
    )
    robust = JointPayloadEstimator().fit(log.samples).estimate_
    plain = LeastSquaresPayloadEstimator().fit(log.samples).estimate_
    err_r = np.linalg.norm(robust.com_m - payload.com_m)
    err_p = np.linalg.norm(plain.com_m - payload.com_m)
    assert err_r < 0.2 * err_p


def test_sample_order_does_not_matter(payload) -> None:
    log = simulate_log(payload, PoseSchedule(n_poses=5), SensorNoise(), seed=2)
    s = log.samples
    perm = np.random.default_rng(0).permutation(len(s))
    shuffled = WrenchSamples(
        s.t_s[perm], s.force_n[perm], s.torque_nm[perm], s.quat_world_sensor_wxyz[perm]
    )
    a = JointPayloadEstimator().fit(s).estimate_
    b = JointPayloadEstimator().fit(shuffled).estimate_
    np.testing.assert_allclose(a.com_m, b.com_m, atol=1e-12)
    np.testing.assert_allclose(a.com_cov_m2, b.com_cov_m2, rtol=1e-9, atol=1e-18)
    assert a.mass_kg == pytest.approx(b.mass_kg, rel=1e-12)


def test_single_orientation_reports_honest_uncertainty(payload) -> None:
    log = simulate_log(payload, PoseSchedule(n_poses=1, dwell_s=5.0), SensorNoise(), seed=1)
    est = JointPayloadEstimator().fit(log.samples).estimate_
    g_hat = np.array([0.0, 0.0, -1.0])  # start pose: sensor aligned with the world
    std_along_g = np.sqrt(g_hat @ est.com_cov_m2 @ g_hat)
    assert std_along_g > 0.3  # the prior (1 m) barely moved: cannot see along gravity
    assert abs(est.com_m[2] - payload.com_m[2]) < 3 * std_along_g
    assert any("COM poorly observed" in w for w in est.warnings)
    assert any("force bias poorly separated" in w for w in est.warnings)
    # ... while the in-plane COM is still found (up to the torque bias it cannot tell apart)
    assert maha2(est, payload) < 9.0


def test_bias_none_on_a_tared_sensor() -> None:
    truth = PayloadTruth(mass_kg=9.0, com_m=np.array([0.05, 0.2, -0.1]))
    log = simulate_log(truth, PoseSchedule(n_poses=4), SensorNoise(), seed=4)
    est = JointPayloadEstimator(PayloadConfig(bias="none")).fit(log.samples).estimate_
    assert est.force_bias_n is None and est.torque_bias_nm is None
    assert np.linalg.norm(est.com_m - truth.com_m) < 0.002
    assert est.to_json_dict()["force_bias_n"] is None


def test_online_posterior_tightens_and_agrees_with_batch(payload) -> None:
    log = simulate_log(payload, PoseSchedule(n_poses=5), SensorNoise(), seed=8)
    s = log.samples.subset(log.truth.static_mask)
    online = JointPayloadEstimator()
    covs = []
    for i in range(len(s)):
        online.update(s.force_n[i], s.torque_nm[i], s.quat_world_sensor_wxyz[i])
        if i % 50 == 49:
            covs.append(online.theta_cov_)
    # Each sample adds information: the posterior covariance shrinks in the Loewner order.
    for a, b in itertools.pairwise(covs):
        assert np.linalg.eigvalsh(a - b).min() > -1e-9 * np.abs(a).max()
    assert np.trace(covs[-1][1:4, 1:4]) < 1e-3 * np.trace(covs[0][1:4, 1:4])
    batch = JointPayloadEstimator().fit(s).estimate_
    res = online.estimate_
    assert np.linalg.norm(res.com_m - batch.com_m) < 1e-3
    assert res.mass_kg == pytest.approx(batch.mass_kg, rel=1e-3)


def test_unfitted_and_empty_inputs_raise() -> None:
    est = JointPayloadEstimator()
    with pytest.raises(NotFittedError):
        _ = est.estimate_
    with pytest.raises(NotFittedError, match="theta_"):
        _ = est.theta_
    nan = np.full((5, 3), np.nan)
    samples = WrenchSamples(np.arange(5.0), nan, nan, np.tile([1.0, 0, 0, 0], (5, 1)))
    with pytest.raises(InsufficientDataError, match="none of the 5 samples"):
        est.fit(samples)


def test_used_mask_matches_counts_and_avoids_kicks(payload) -> None:
    log = simulate_log(
        payload, PoseSchedule(n_poses=4), SensorNoise(nan_rate=0.01), KickConfig(n_kicks=2), seed=9
    )
    est = JointPayloadEstimator().fit(log.samples)
    assert int(est.used_mask_.sum()) == est.estimate_.n_used
    assert not np.any(est.used_mask_ & ~log.samples.valid_mask)
    for t0, _t1 in log.truth.kick_intervals_s:
        pulse = (log.samples.t_s >= t0) & (log.samples.t_s <= t0 + 0.2)
        assert not np.any(est.used_mask_ & pulse)


def test_encoder_jitter_at_1khz_does_not_hide_the_dwells(payload) -> None:
    """Orientation noise of 20 µrad per sample at 1 kHz reads as 0.02 rad/s sample to sample;
    the windowed rate still finds the dwells."""
    from scipy.spatial.transform import Rotation

    log = simulate_log(
        payload,
        PoseSchedule(n_poses=4, rate_hz=1000.0, dwell_s=1.0, move_s=1.0),
        SensorNoise(),
        seed=3,
    )
    s = log.samples
    rng = np.random.default_rng(0)
    jitter = Rotation.from_rotvec(rng.normal(scale=20e-6, size=(len(s), 3)))
    q = (Rotation.from_quat(s.quat_world_sensor_wxyz, scalar_first=True) * jitter).as_quat(
        scalar_first=True
    )
    noisy = WrenchSamples(s.t_s, s.force_n, s.torque_nm, q)
    est = JointPayloadEstimator().fit(noisy).estimate_
    assert est.n_used > 0.5 * int(log.truth.static_mask.sum())
    assert np.linalg.norm(est.com_m - payload.com_m) < 0.002
