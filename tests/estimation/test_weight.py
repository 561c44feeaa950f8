import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from heftkit import InvalidValueError, NotFittedError
from heftkit.estimation import NormalGammaConfig, NormalGammaWeightEstimator


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(50.0, 150.0), min_size=2, max_size=60),
    st.floats(0.01, 5.0),
    st.floats(80, 120),
)
def test_posterior_matches_closed_form_and_online_equals_batch(ws, kappa0, mu0) -> None:
    cfg = NormalGammaConfig(mu0_n=mu0, kappa0=kappa0, alpha0=2.0, beta0_n2=3.0)
    w = np.array(ws)
    n, wbar = len(w), w.mean()
    batch = NormalGammaWeightEstimator(cfg).fit(np.column_stack([w, np.zeros(n), np.zeros(n)]))
    online = NormalGammaWeightEstimator(cfg)
    for x in w:
        online.update_weight(x)
    beta = 3.0 + 0.5 * ((w - wbar) ** 2).sum() + kappa0 * n * (wbar - mu0) ** 2 / (2 * (kappa0 + n))
    for est in (batch, online):
        assert est.mu_n_ == pytest.approx((kappa0 * mu0 + n * wbar) / (kappa0 + n))
        assert est.kappa_n_ == pytest.approx(kappa0 + n)
        assert est.alpha_n_ == pytest.approx(2.0 + n / 2)
        assert est.beta_n_ == pytest.approx(beta, rel=1e-9)


def test_std_is_student_t_marginal_and_tightens() -> None:
    rng = np.random.default_rng(0)
    est = NormalGammaWeightEstimator(NormalGammaConfig(gravity_mps2=10.0))
    stds = []
    for _ in range(400):
        est.update(np.array([0.0, 0.0, -120.0]) + rng.normal(scale=0.5, size=3))
        stds.append(est.weight_std_n_)
    a, b, k = est.alpha_n_, est.beta_n_, est.kappa_n_
    assert est.weight_std_n_ == pytest.approx(np.sqrt(b / (a - 1) / k))
    assert stds[-1] < stds[50] < stds[5]
    assert est.mass_kg_ == pytest.approx(12.0, rel=1e-3)
    assert est.noise_std_n_ == pytest.approx(0.5, rel=0.15)


def test_bad_input_and_unfitted() -> None:
    est = NormalGammaWeightEstimator()
    with pytest.raises(NotFittedError):
        _ = est.mass_kg_
    with pytest.raises(InvalidValueError):
        est.update_weight(float("nan"))
