"""A payload swapped in the middle of a dwell (wrist still): found, and --segment splits there."""

import dataclasses

import numpy as np
import pytest

from heftkit.estimation import JointPayloadEstimator, PayloadConfig, RobustConfig, WrenchSamples
from heftkit.estimation._dwell import compact_labels
from heftkit.estimation._robust import quasi_static_mask, segments
from heftkit.estimation._step import split_dwells_at_steps
from heftkit.sim.logs import (
    KickConfig,
    PayloadTruth,
    PoseSchedule,
    SensorErrors,
    SensorNoise,
    random_payload,
    simulate_log,
)


def mid_dwell_swap(seed: int) -> tuple[WrenchSamples, float, PayloadTruth, PayloadTruth]:
    rng = np.random.default_rng(seed)
    first, second = random_payload(rng), random_payload(rng)
    second = dataclasses.replace(
        second, force_bias_n=first.force_bias_n, torque_bias_nm=first.torque_bias_nm
    )
    sch = PoseSchedule(n_poses=int(rng.integers(4, 8)), tilt_deg=float(rng.uniform(25, 45)))
    a = simulate_log(first, sch, seed=seed)
    b = simulate_log(second, sch, seed=seed + 1)
    lo, hi = a.truth.dwell_intervals_s[int(rng.integers(0, sch.n_poses))]
    t_swap = lo + float(rng.uniform(0.3, 0.7)) * (hi - lo)
    after = (a.samples.t_s >= t_swap)[:, None]
    s = WrenchSamples(
        a.samples.t_s,
        np.where(after, b.samples.force_n, a.samples.force_n),
        np.where(after, b.samples.torque_nm, a.samples.torque_nm),
        a.samples.quat_world_sensor_wxyz,
    )
    return s, t_swap, first, second


@pytest.mark.parametrize("seed", range(6))
def test_a_swap_inside_a_dwell_is_found_where_it_happened(seed: int) -> None:
    s, t_swap, first, second = mid_dwell_swap(seed)
    est = JointPayloadEstimator().fit(s).estimate_
    changes = [e for e in est.events if e.kind == "payload_change"]
    assert len(changes) == 1
    assert abs(changes[0].t_s - t_swap) < 0.1  # a dwell is 3 s; the step is found to ~10 ms
    assert abs(est.mass_kg - second.mass_kg) < 4 * est.mass_std_kg + 1e-3  # last segment
    before = JointPayloadEstimator(PayloadConfig(segment="first")).fit(s).estimate_
    assert abs(before.mass_kg - first.mass_kg) < 4 * before.mass_std_kg + 1e-3


def test_without_the_mid_dwell_test_the_swap_inside_a_dwell_is_not_placed() -> None:
    s, t_swap, _, _ = mid_dwell_swap(0)
    cfg = PayloadConfig(robust=RobustConfig(mid_dwell_change=False))
    events = JointPayloadEstimator(cfg).fit(s).estimate_.events
    assert not any(e.kind == "payload_change" and abs(e.t_s - t_swap) < 0.1 for e in events)


def _steps(samples: WrenchSamples) -> list[int]:
    valid = samples.valid_mask
    s = samples.subset(valid).sorted_by_time()
    st = quasi_static_mask(s.t_s, s.quat_world_sensor_wxyz, PayloadConfig().quasi_static)
    labels, k = compact_labels(segments(st)[st])
    y = np.hstack([s.force_n, s.torque_nm])[st]
    return split_dwells_at_steps(y, labels, k, RobustConfig(), 9.80665)[2]


@pytest.mark.parametrize(
    "kw",
    [
        {},
        {"noise": SensorNoise(spike_rate=0.005), "kicks": KickConfig(n_kicks=3)},
        {"noise": SensorNoise(force_axis_scale=(1.0, 1.0, 6.0))},
        {"errors": SensorErrors(force_bias_drift_n=1.0, torque_bias_drift_nm=0.1)},
        {"errors": SensorErrors(orientation_error_std_deg=0.3)},
    ],
    ids=["clean", "kicks-spikes", "fz-noise-6x", "drift", "orientation-error"],
)
def test_no_step_is_found_in_logs_without_a_swap(kw: dict[str, object]) -> None:
    for seed in range(8):
        rng = np.random.default_rng(100 + seed)
        log = simulate_log(random_payload(rng), PoseSchedule(n_poses=6), seed=seed, **kw)  # type: ignore[arg-type]
        assert _steps(log.samples) == [], seed


def test_the_step_test_can_be_switched_off() -> None:
    s, _, _, _ = mid_dwell_swap(1)
    assert _steps(s)
    valid = s.valid_mask
    st = quasi_static_mask(
        s.t_s[valid], s.quat_world_sensor_wxyz[valid], PayloadConfig().quasi_static
    )
    labels, k = compact_labels(segments(st)[st])
    y = np.hstack([s.force_n, s.torque_nm])[valid][st]
    off = RobustConfig(mid_dwell_change=False)
    out_labels, out_k, steps = split_dwells_at_steps(y, labels, k, off, 9.80665)
    assert steps == [] and out_k == k and np.array_equal(out_labels, labels)


def test_step_min_samples_is_validated() -> None:
    from heftkit.errors import ConfigError

    with pytest.raises(ConfigError, match="step_min_samples"):
        RobustConfig(step_min_samples=0)
