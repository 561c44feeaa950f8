"""Issue 11 §1: the estimator under real sensors' errors. Each test failed on the main
before the dwell model (orientation error per dwell, per-axis noise, drift, clipping,
payload change, implausible logs, the paper model's along-gravity COM, online quaternions).

Seeds here are not those the estimator was tuned on (benchmarks/bench_estimation_robustness.py
tuned on --seed 1; these use 7000+).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from heftkit.errors import ImplausibleEstimateError, InvalidValueError
from heftkit.estimation import (
    HeteroscedasticCOMEstimator,
    JointPayloadEstimator,
    PayloadConfig,
    PayloadEstimate,
    PlausibilityConfig,
    WrenchSamples,
)
from heftkit.io._estimate import parse_estimate
from heftkit.sim.logs import (
    PayloadSwap,
    PayloadTruth,
    PoseSchedule,
    SensorErrors,
    SensorNoise,
    random_payload,
    simulate_log,
)

SEEDS = range(7000, 7012)
#: Inside the reported 3σ: |Δm| ≤ 3σ for the mass, Mahalanobis ≤ 3 for the COM.
THREE = 3.0


def inside(est: PayloadEstimate, truth: PayloadTruth) -> tuple[bool, bool]:
    d = est.com_m - truth.com_m
    com_ok = float(np.sqrt(d @ np.linalg.solve(est.com_cov_m2, d))) <= THREE
    return abs(est.mass_kg - truth.mass_kg) <= THREE * est.mass_std_kg, com_ok


def run(seed: int, noise: SensorNoise | None = None, **kw: object):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    truth = random_payload(rng)
    schedule = PoseSchedule(n_poses=int(rng.integers(4, 9)), tilt_deg=float(rng.uniform(25, 45)))
    log = simulate_log(truth, schedule, noise or SensorNoise(), seed=rng, **kw)  # type: ignore[arg-type]
    return log, JointPayloadEstimator().fit(log.samples).estimate_


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "errors"),
    [
        ("orientation 0.2° per dwell", SensorErrors(orientation_error_std_deg=0.2)),
        ("1 N bias drift", SensorErrors(force_bias_drift_n=1.0)),
    ],
)
def test_systematic_errors_per_dwell_keep_coverage_and_clean_dwells(
    name: str, errors: SensorErrors
) -> None:
    mass_in = com_in = 0
    for seed in SEEDS:
        log, est = run(seed, errors=errors)
        m, c = inside(est, log.truth.estimand)
        mass_in += m
        com_in += c
        assert est.diagnostics is not None
        # No clean dwell is thrown away as "kicks, spikes" (was 1,396 of 1,642 samples).
        assert est.diagnostics.n_outliers < 0.01 * int(log.truth.static_mask.sum()), name
    # Was 7 % (COM) and 35 % (mass) for the orientation error, 70 % mass for the drift.
    assert mass_in >= len(SEEDS) - 1 and com_in >= len(SEEDS) - 1, (name, mass_in, com_in)


def test_dwell_disagreement_is_reported_as_an_event() -> None:
    _, est = run(7100, errors=SensorErrors(orientation_error_std_deg=0.2))
    kinds = [e.kind for e in est.events]
    assert "dwell_disagreement" in kinds
    ev = est.events[kinds.index("dwell_disagreement")]
    assert ev.values["orientation_std_rad"] > 0
    assert any("dwells disagree" in w for w in est.warnings)
    assert est.to_json_dict()["events"][kinds.index("dwell_disagreement")]["kind"] == (
        "dwell_disagreement"
    )
    # Clean dwells: nothing to report.
    _, clean = run(7100)
    assert not clean.events


@pytest.mark.parametrize("ratio", [4.0, 6.0])
def test_per_axis_noise_rejects_no_clean_sample(ratio: float) -> None:
    noise = SensorNoise(force_axis_scale=(1.0, 1.0, ratio))
    log, est = run(7200, noise=noise)  # at 6x this raised "only 0 samples remain"
    assert est.diagnostics is not None
    assert est.diagnostics.n_outliers == 0  # was 885 of 1,643 at 4x
    per_axis = est.diagnostics.noise_std_per_axis
    assert per_axis is not None
    assert per_axis[2] == pytest.approx(0.3 * ratio, rel=0.15)
    assert per_axis[0] == pytest.approx(0.3, rel=0.15)
    assert all(inside(est, log.truth.estimand))


def test_clipping_excludes_only_the_clipped_samples() -> None:
    rng = np.random.default_rng(7300)
    truth = PayloadTruth(mass_kg=12.0, com_m=np.array([0.1, -0.05, 0.2]))
    schedule = PoseSchedule(n_poses=6, tilt_deg=35.0)
    clean = simulate_log(truth, schedule, SensorNoise(), seed=7300)
    # The range sits just inside the largest |Fz| (the untilted dwell): that dwell clips.
    limit = float(np.abs(clean.samples.force_n[:, 2]).max()) - 0.5
    log = simulate_log(
        truth, schedule, SensorNoise(), seed=7300, errors=SensorErrors(force_range_n=limit)
    )
    est = JointPayloadEstimator().fit(log.samples).estimate_
    d = est.diagnostics
    assert d is not None and log.truth.saturated_mask is not None
    clipped_static = int((log.truth.saturated_mask & log.truth.static_mask).sum())
    assert d.n_saturated == pytest.approx(clipped_static, abs=5)
    assert d.n_outliers == 0  # the other dwells are kept (four were dropped before)
    assert [e.kind for e in est.events].count("saturation") == 1
    assert all(inside(est, truth))
    # Given the range instead of inferring it: the same.
    given = JointPayloadEstimator(PayloadConfig(force_range_n=limit)).fit(log.samples).estimate_
    assert given.diagnostics is not None and given.diagnostics.n_saturated >= d.n_saturated
    del rng


@pytest.mark.parametrize("segment", ["first", "last", "longest"])
def test_payload_change_is_detected_and_the_chosen_segment_estimated(segment: str) -> None:
    first = PayloadTruth(mass_kg=12.0, com_m=np.array([0.1, 0.0, -0.2]))
    second = PayloadTruth(mass_kg=7.0, com_m=np.array([-0.1, 0.15, 0.1]))
    log = simulate_log(
        first,
        PoseSchedule(n_poses=7),
        SensorNoise(),
        seed=7400,
        swap=PayloadSwap(second, after_dwell=3),
    )
    est = JointPayloadEstimator(PayloadConfig(segment=segment)).fit(log.samples).estimate_
    changes = [e for e in est.events if e.kind == "payload_change"]
    assert len(changes) == 1
    assert log.truth.swap_time_s is not None
    assert abs(changes[0].t_s - log.truth.swap_time_s) < 3.0  # within one dwell
    target = second if segment == "last" else first  # longest: 4 dwells before, 3 after
    assert all(inside(est, target)), segment
    d = est.diagnostics
    assert d is not None and d.n_other_segment > 0 and d.n_outliers == 0
    # The events survive EST.json.
    back = parse_estimate(est.to_json_dict())
    assert back.events == est.events


def implausible_logs() -> dict[str, tuple[WrenchSamples, str]]:
    truth = PayloadTruth(
        mass_kg=12.0,
        com_m=np.array([0.1, -0.05, 0.2]),
        force_bias_n=np.array([1.0, -2.0, 0.5]),
        torque_bias_nm=np.array([0.05, 0.1, -0.02]),
    )
    s = simulate_log(truth, PoseSchedule(n_poses=6), SensorNoise(), seed=7500).samples
    q = s.quat_world_sensor_wxyz
    empty = simulate_log(
        PayloadTruth(mass_kg=1e-9, com_m=np.zeros(3), force_bias_n=np.array([1.0, -2.0, 0.5])),
        PoseSchedule(n_poses=6),
        SensorNoise(),
        seed=7501,
    ).samples
    return {
        "reaction sign": (WrenchSamples(s.t_s, -s.force_n, -s.torque_nm, q), "reaction sign"),
        "millinewtons": (
            WrenchSamples(s.t_s, 1e3 * s.force_n, 1e3 * s.torque_nm, q),
            "millinewtons",
        ),
        "N·mm torques": (WrenchSamples(s.t_s, s.force_n, 1e3 * s.torque_nm, q), "N·mm"),
        "world-in-sensor": (
            WrenchSamples(s.t_s, s.force_n, s.torque_nm, q * [1.0, -1.0, -1.0, -1.0]),
            "world-in-sensor",
        ),
        "xyzw order": (
            WrenchSamples(s.t_s, s.force_n, s.torque_nm, np.roll(q, -1, axis=1)),
            "(x, y, z, w) order",
        ),
        "empty gripper": (empty, "empty gripper"),
    }


@pytest.mark.parametrize("case", sorted(implausible_logs()))
def test_implausible_logs_are_refused_naming_the_likely_cause(case: str) -> None:
    samples, cause = implausible_logs()[case]
    est = JointPayloadEstimator()
    with pytest.raises(ImplausibleEstimateError, match="implausible estimate") as info:
        est.fit(samples)
    message = str(info.value)
    assert cause in message and "\n" not in message
    # ... unless the user overrides the limits.
    lenient = JointPayloadEstimator(PayloadConfig(plausibility=PlausibilityConfig(check=False)))
    assert isinstance(lenient.fit(samples).estimate_, PayloadEstimate)


def test_paper_com_model_keeps_the_along_gravity_com_at_prior_size() -> None:
    rng = np.random.default_rng(7600)
    com = np.array([0.1, -0.05, -0.3])
    f0 = np.array([0.0, 0.0, -12.0 * 9.80665])
    est = HeteroscedasticCOMEstimator()
    for _ in range(600):
        est.update(
            f0 + rng.normal(scale=0.3, size=3), np.cross(com, f0) + rng.normal(scale=0.02, size=3)
        )
    std_z = float(np.sqrt(est.com_cov_m2_[2, 2]))
    assert std_z > 0.5 * est.config.prior_std_m  # was 0.002 m (166σ from the truth)
    d = est.com_m_ - com
    assert float(d @ np.linalg.solve(est.com_cov_m2_, d)) < 9.0


@pytest.mark.slow
def test_paper_com_model_is_calibrated_with_three_orientations_5_deg_apart() -> None:
    rots = [
        Rotation.identity(),
        Rotation.from_euler("x", 5, degrees=True),
        Rotation.from_euler("y", 5, degrees=True),
    ]
    n_in = 0
    trials = 60
    for seed in range(7700, 7700 + trials):
        rng = np.random.default_rng(seed)
        com = np.array([0.1, -0.05, -0.3]) + rng.normal(scale=0.05, size=3)
        est = HeteroscedasticCOMEstimator()
        for rot in rots:
            f0 = rot.inv().apply([0.0, 0.0, -12.0 * 9.80665])
            for _ in range(200):
                est.update(
                    f0 + rng.normal(scale=0.3, size=3),
                    np.cross(com, f0) + rng.normal(scale=0.02, size=3),
                )
        d = est.com_m_ - com
        n_in += float(d @ np.linalg.solve(est.com_cov_m2_, d)) <= 9.0
    assert n_in >= 0.9 * trials  # was 23 %


@pytest.mark.parametrize("quat", [[1.3, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]])
def test_online_update_rejects_a_non_unit_quaternion(quat: list[float]) -> None:
    est = JointPayloadEstimator()
    with pytest.raises(InvalidValueError, match="unit quaternion") as info:
        est.update([0.0, 0.0, -117.7], [0.0, 0.0, 0.0], quat)
    assert str(quat[0]) in str(info.value)
