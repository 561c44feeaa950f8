"""The contract every payload estimator meets (as scikit-learn's ``estimator_checks``).

Each check runs over every payload estimator: the joint Bayesian model, the paper's
models and plain least squares. They all take :class:`WrenchSamples`, return ``self`` from
``fit`` and report a :class:`PayloadEstimate` in ``estimate_``. The data are what every
model can represent: quasi-static samples (the truth's static mask, as the accuracy
benchmark feeds the paper model) of a tared sensor (the paper model has no bias).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import fields

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from heftkit import HeftkitError, InsufficientDataError, NotFittedError
from heftkit.estimation import (
    JointPayloadEstimator,
    LeastSquaresPayloadEstimator,
    PaperPayloadEstimator,
    PayloadEstimate,
    WrenchSamples,
)
from heftkit.sim.logs import PayloadTruth, PoseSchedule, SensorNoise, random_payload, simulate_log

Estimator = JointPayloadEstimator | PaperPayloadEstimator | LeastSquaresPayloadEstimator

ESTIMATORS: dict[str, Callable[[], Estimator]] = {
    "joint": JointPayloadEstimator,
    "paper": PaperPayloadEstimator,
    "lstsq": LeastSquaresPayloadEstimator,
}

NOISELESS = SensorNoise(force_std_n=0.0, torque_std_nm=0.0)
#: "Within a few reported σ": |error| / σ for the mass, Mahalanobis distance for the COM.
FEW_SIGMA = 4.0


@pytest.fixture(params=sorted(ESTIMATORS), ids=sorted(ESTIMATORS))
def make(request: pytest.FixtureRequest) -> Callable[[], Estimator]:
    return ESTIMATORS[request.param]


def tared_payload(seed: int) -> PayloadTruth:
    return random_payload(np.random.default_rng(seed), force_bias_max_n=0.0, torque_bias_max_nm=0.0)


def static_samples(
    truth: PayloadTruth, noise: SensorNoise, seed: int, n_poses: int = 6
) -> WrenchSamples:
    log = simulate_log(truth, PoseSchedule(n_poses=n_poses), noise, seed=seed)
    return log.samples.subset(log.truth.static_mask)


def fitted_attributes(est: Estimator) -> list[str]:
    """The public read-only attributes ending in ``_`` (properties of the class)."""
    return sorted(
        name
        for klass in type(est).__mro__
        for name, value in vars(klass).items()
        if isinstance(value, property) and name.endswith("_") and not name.startswith("_")
    )


def test_every_public_payload_estimator_is_under_contract() -> None:
    import heftkit.estimation as estimation

    public = {n for n in estimation.__all__ if n.endswith("PayloadEstimator")}
    assert public == {type(make()).__name__ for make in ESTIMATORS.values()}


def test_unfitted_reads_raise_not_fitted(make: Callable[[], Estimator]) -> None:
    est = make()
    names = fitted_attributes(est)
    assert "estimate_" in names
    for name in names:
        with pytest.raises(NotFittedError, match=name):
            getattr(est, name)


def test_fit_returns_self_and_sets_every_fitted_attribute(
    make: Callable[[], Estimator],
) -> None:
    est = make()
    samples = static_samples(tared_payload(0), SensorNoise(), seed=0)
    assert est.fit(samples) is est
    for name in fitted_attributes(est):
        assert getattr(est, name) is not None


def test_result_shapes_and_units(make: Callable[[], Estimator]) -> None:
    truth = tared_payload(1)
    samples = static_samples(truth, SensorNoise(), seed=1)
    est = make().fit(samples).estimate_
    assert isinstance(est, PayloadEstimate)
    assert isinstance(est.mass_kg, float) and est.mass_kg > 0
    assert isinstance(est.mass_std_kg, float) and 0 < est.mass_std_kg < est.mass_kg
    assert est.com_m.shape == (3,) and est.com_m.dtype == np.float64
    assert est.com_cov_m2.shape == (3, 3)
    np.testing.assert_array_equal(est.com_cov_m2, est.com_cov_m2.T)
    assert np.linalg.eigvalsh(est.com_cov_m2).min() > 0
    # Units: the weight is the force the sensor reads, in N (mass in kg, not N or g).
    assert est.weight_n == pytest.approx(
        float(np.linalg.norm(samples.force_n, axis=1).mean()), rel=1e-3
    )
    assert est.n_used <= est.n_samples == len(samples)
    assert est.n_rejected == est.n_samples - est.n_used
    for bias in (est.force_bias_n, est.torque_bias_nm):
        assert bias is None or bias.shape == (3,)
    if est.theta is not None:
        assert est.theta_cov is not None
        assert est.theta_cov.shape == (est.theta.shape[0],) * 2


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_recovers_a_known_payload_from_a_noiseless_log(
    make: Callable[[], Estimator], seed: int
) -> None:
    truth = tared_payload(seed)
    est = make().fit(static_samples(truth, NOISELESS, seed=seed)).estimate_
    # The paper model keeps a weak prior (κ0, Λ0): its pull is < 1e-6 of the mass.
    assert est.mass_kg == pytest.approx(truth.mass_kg, rel=1e-6)
    np.testing.assert_allclose(est.com_m, truth.com_m, atol=1e-8)
    for bias in (est.force_bias_n, est.torque_bias_nm):
        if bias is not None:
            np.testing.assert_allclose(bias, 0.0, atol=1e-6)


@pytest.mark.parametrize("seed", [3, 4, 5])
def test_noisy_error_is_within_a_few_reported_sigma(
    make: Callable[[], Estimator], seed: int
) -> None:
    truth = tared_payload(seed)
    est = make().fit(static_samples(truth, SensorNoise(), seed=seed)).estimate_
    assert abs(est.mass_kg - truth.mass_kg) < FEW_SIGMA * est.mass_std_kg
    e = est.com_m - truth.com_m
    assert float(np.sqrt(e @ np.linalg.solve(est.com_cov_m2, e))) < FEW_SIGMA
    # ... and the σ is not vacuous: the error bars are those of a useful estimate.
    assert est.mass_std_kg < 1e-2 * truth.mass_kg
    assert np.sqrt(np.trace(est.com_cov_m2)) < 1e-3


@settings(
    max_examples=8,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(seed=st.integers(0, 10_000), n_first=st.integers(2, 4))
def test_more_data_does_not_widen_the_posterior(
    make: Callable[[], Estimator], seed: int, n_first: int
) -> None:
    """The first ``n_first`` dwells, then all six: the posterior may only tighten."""
    truth = tared_payload(seed)
    log = simulate_log(truth, PoseSchedule(n_poses=6), SensorNoise(), seed=seed)
    all_static = log.samples.subset(log.truth.static_mask)
    t_cut = all_static.t_s[0] + n_first * (3.0 + 2.0) - 1.0  # dwell 3 s, move 2 s
    first = all_static.subset(all_static.t_s < t_cut)
    less = make().fit(first).estimate_
    more = make().fit(all_static).estimate_
    assert more.mass_std_kg <= less.mass_std_kg
    assert np.trace(more.com_cov_m2) <= np.trace(less.com_cov_m2)


def nan_samples(n: int = 20) -> WrenchSamples:
    nan = np.full((n, 3), np.nan)
    return WrenchSamples(np.arange(float(n)), nan, nan, np.tile([1.0, 0, 0, 0], (n, 1)))


def test_bad_input_raises_a_named_error(make: Callable[[], Estimator]) -> None:
    est = make()
    with pytest.raises(InsufficientDataError):
        est.fit(nan_samples())
    with pytest.raises(HeftkitError, match="WrenchSamples"):
        est.fit(np.zeros((20, 11)))  # type: ignore[arg-type]
    # Wrong shapes are caught where the samples are built.
    with pytest.raises(HeftkitError, match="force_n"):
        WrenchSamples(np.arange(4.0), np.zeros((4, 2)), np.zeros((4, 3)), np.zeros((4, 4)))
    # A failed fit leaves nothing half-fitted behind.
    with pytest.raises(NotFittedError):
        _ = est.estimate_


def test_a_failed_refit_does_not_leave_the_previous_estimate(
    make: Callable[[], Estimator],
) -> None:
    est = make().fit(static_samples(tared_payload(6), SensorNoise(), seed=6))
    with pytest.raises(InsufficientDataError):
        est.fit(nan_samples())
    with pytest.raises(NotFittedError):
        _ = est.estimate_


def assert_same_estimate(a: PayloadEstimate, b: PayloadEstimate) -> None:
    for f in fields(PayloadEstimate):
        va, vb = getattr(a, f.name), getattr(b, f.name)
        if isinstance(va, np.ndarray):
            np.testing.assert_array_equal(va, vb, err_msg=f.name)
        elif f.name != "diagnostics":
            assert va == vb, f.name
    if a.diagnostics is not None:
        assert b.diagnostics is not None
        np.testing.assert_array_equal(
            a.diagnostics.dwell_quats_wxyz, b.diagnostics.dwell_quats_wxyz
        )
        assert a.diagnostics.to_json_fields() == b.diagnostics.to_json_fields()


def test_refit_is_deterministic_and_forgets_the_previous_data(
    make: Callable[[], Estimator],
) -> None:
    a = static_samples(tared_payload(7), SensorNoise(), seed=7)
    b = static_samples(tared_payload(8), SensorNoise(), seed=8, n_poses=4)
    est = make()
    first = est.fit(a).estimate_
    est.fit(b)
    again = est.fit(a).estimate_
    assert_same_estimate(first, again)
    assert_same_estimate(first, make().fit(a).estimate_)


@pytest.mark.parametrize("name", [n for n, m in ESTIMATORS.items() if hasattr(m, "update")])
def test_online_estimators_keep_estimate_current(name: str) -> None:
    est = ESTIMATORS[name]()
    assert isinstance(est, JointPayloadEstimator)
    s = static_samples(tared_payload(9), SensorNoise(), seed=9)
    est.fit(s.subset(np.arange(len(s)) < len(s) // 2))
    before = est.estimate_
    for i in range(len(s) // 2, len(s)):
        est.update(s.force_n[i], s.torque_nm[i], s.quat_world_sensor_wxyz[i])
        if i % 97 == 0:
            # Read mid-stream: the estimate includes every sample so far.
            assert est.estimate_.theta is not None
            np.testing.assert_array_equal(est.estimate_.theta, est.theta_)
    after = est.estimate_
    assert after is not before
    np.testing.assert_array_equal(after.theta, est.theta_)
    np.testing.assert_array_equal(after.theta_cov, est.theta_cov_)
    assert after.n_used == est.n_updates_ == before.n_used + len(s) - len(s) // 2
    assert np.trace(after.com_cov_m2) < np.trace(before.com_cov_m2)
    with pytest.raises(HeftkitError, match=r"shape"):
        est.update([1.0, 2.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0])
    with pytest.raises(HeftkitError, match="finite"):
        est.update([np.nan, 0.0, 1.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0])
