"""Streaming selection and the bounded-memory fit: the same answer in chunks as at once."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from heftkit.estimation import JointPayloadEstimator, QuasiStaticConfig, WrenchSamples
from heftkit.estimation._robust import quasi_static_mask, segments
from heftkit.estimation._select import StaticSelector, select_static
from heftkit.sim.logs import (
    KickConfig,
    PayloadSwap,
    PayloadTruth,
    PoseSchedule,
    SensorErrors,
    SensorNoise,
    random_payload,
    simulate_log,
)


def _chunks(s: WrenchSamples, size: int) -> list[WrenchSamples]:
    return [
        WrenchSamples(
            s.t_s[i : i + size],
            s.force_n[i : i + size],
            s.torque_nm[i : i + size],
            s.quat_world_sensor_wxyz[i : i + size],
        )
        for i in range(0, len(s), size)
    ]


def _log(seed: int, **kw: object) -> WrenchSamples:
    rng = np.random.default_rng(seed)
    return simulate_log(
        random_payload(rng),
        PoseSchedule(n_poses=6),
        seed=seed,
        **kw,  # type: ignore[arg-type]
    ).samples


@pytest.mark.parametrize("size", [1, 7, 150, 1000, 10**6])
def test_selection_in_chunks_matches_the_whole_log(size: int) -> None:
    s = _log(1, noise=SensorNoise(nan_rate=0.01))
    cfg = QuasiStaticConfig()
    sel = select_static(_chunks(s, size), cfg)
    valid = s.valid_mask
    st = quasi_static_mask(s.t_s[valid], s.quat_world_sensor_wxyz[valid], cfg)
    rows = np.flatnonzero(valid)[st]
    np.testing.assert_array_equal(sel.rows, rows)
    np.testing.assert_array_equal(sel.t_s, s.t_s[rows])
    np.testing.assert_array_equal(sel.wrench, np.hstack([s.force_n, s.torque_nm])[rows])
    labels = segments(st)[st]
    np.testing.assert_array_equal(sel.labels, labels - labels[0])
    assert sel.n_total == len(s) and sel.n_valid == int(valid.sum())
    assert sel.n_moving == int((~st).sum())


def test_selector_refuses_a_log_out_of_time_order() -> None:
    from heftkit.estimation._select import UnsortedLogError

    s = _log(2)
    parts = _chunks(s, 500)
    selector = StaticSelector(QuasiStaticConfig())
    selector.push(parts[1])
    with pytest.raises(UnsortedLogError):
        selector.push(parts[0])


def _same_fit(a: JointPayloadEstimator, b: JointPayloadEstimator) -> None:
    ea, eb = a.estimate_, b.estimate_
    np.testing.assert_allclose(ea.theta, eb.theta, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ea.theta_cov, eb.theta_cov, rtol=1e-9, atol=1e-18)
    np.testing.assert_array_equal(a.used_mask_, b.used_mask_)
    assert ea.warnings == eb.warnings
    assert [(e.kind, e.t_s) for e in ea.events] == [(e.kind, e.t_s) for e in eb.events]
    np.testing.assert_allclose(
        ea.diagnostics.dwell_quats_wxyz, eb.diagnostics.dwell_quats_wxyz, atol=1e-12
    )


@pytest.mark.parametrize(
    "kw",
    [
        {"noise": SensorNoise(spike_rate=0.003, nan_rate=0.002), "kicks": KickConfig(n_kicks=3)},
        {"errors": SensorErrors(orientation_error_std_deg=0.2)},
        {"swap": PayloadSwap(PayloadTruth(4.0, np.array([0.0, 0.05, -0.1])), after_dwell=2)},
    ],
    ids=["kicks-spikes-nan", "orientation-error", "swap"],
)
def test_fit_in_chunks_matches_the_fit_in_memory(kw: dict[str, object]) -> None:
    s = _log(3, **kw)
    whole = JointPayloadEstimator().fit(s)
    if "kicks" in kw:
        assert whole.diagnostics_.n_outliers > 0  # the robust rejection did reject
    streamed = JointPayloadEstimator().fit_chunks(lambda: iter(_chunks(s, 333)))
    _same_fit(whole, streamed)


def test_fit_in_chunks_of_a_shuffled_log_sorts_it() -> None:
    s = _log(4)
    order = np.random.default_rng(0).permutation(len(s))
    shuffled = WrenchSamples(
        s.t_s[order], s.force_n[order], s.torque_nm[order], s.quat_world_sensor_wxyz[order]
    )
    whole = JointPayloadEstimator().fit(shuffled)
    streamed = JointPayloadEstimator().fit_chunks(lambda: iter(_chunks(shuffled, 400)))
    _same_fit(whole, streamed)


def test_fit_in_chunks_diagnoses_an_implausible_log() -> None:
    from heftkit.errors import ImplausibleEstimateError

    s = _log(5)
    neg = WrenchSamples(s.t_s, -s.force_n, -s.torque_nm, s.quat_world_sensor_wxyz)
    with pytest.raises(ImplausibleEstimateError, match="reaction sign"):
        JointPayloadEstimator().fit_chunks(lambda: iter(_chunks(neg, 500)))


_LOG = _log(6, noise=SensorNoise(nan_rate=0.02))


@settings(max_examples=30, deadline=None)
@given(cuts=st.lists(st.integers(0, len(_LOG)), max_size=12))
def test_any_chunking_selects_the_same_samples(cuts: list[int]) -> None:
    bounds = [0, *sorted(cuts), len(_LOG)]
    parts = [
        WrenchSamples(
            _LOG.t_s[a:b], _LOG.force_n[a:b], _LOG.torque_nm[a:b], _LOG.quat_world_sensor_wxyz[a:b]
        )
        for a, b in itertools.pairwise(bounds)
    ]
    whole = select_static([_LOG], QuasiStaticConfig())
    chunked = select_static(parts, QuasiStaticConfig())
    np.testing.assert_array_equal(chunked.rows, whole.rows)
    np.testing.assert_array_equal(chunked.labels, whole.labels)
    np.testing.assert_array_equal(chunked.quat_wxyz, whole.quat_wxyz)
    assert chunked.n_total == whole.n_total and chunked.n_valid == whole.n_valid
