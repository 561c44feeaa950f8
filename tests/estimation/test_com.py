import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from heftkit import NotFittedError
from heftkit.estimation import HeteroscedasticCOMConfig, HeteroscedasticCOMEstimator
from heftkit.estimation._com import com_measurement

COM = np.array([0.15, -0.05, -0.3])
MASS_G = 12.0 * 9.80665


def wrench_at(rot: Rotation, com=COM, weight=MASS_G):
    f = rot.inv().apply([0.0, 0.0, -weight])
    return f, np.cross(com, f)


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(-1, 1), min_size=3, max_size=3),
    st.lists(st.floats(-1, 1), min_size=3, max_size=3),
)
def test_measurement_is_projection_orthogonal_to_gravity(c, axis) -> None:
    c = np.array(c)
    rot = Rotation.from_rotvec(np.array(axis))
    f, tau = wrench_at(rot, c)
    g_hat = f / np.linalg.norm(f)
    expected = c - g_hat * (g_hat @ c)
    np.testing.assert_allclose(com_measurement(f, tau), expected, atol=1e-12)


def test_three_orientations_30_deg_apart_localise_the_com() -> None:
    est = HeteroscedasticCOMEstimator()
    rots = [
        Rotation.identity(),
        Rotation.from_euler("x", 30, degrees=True),
        Rotation.from_euler("y", 30, degrees=True),
    ]
    stds = []
    for rot in rots:
        f, tau = wrench_at(rot)
        for _ in range(20):
            est.update(f, tau)
        stds.append(np.sqrt(np.linalg.eigvalsh(est.com_cov_m2_).max()))
    # After one orientation the gravity axis is unknown (std ~ prior); after three it is not.
    assert stds[0] > 0.3
    assert stds[-1] < 0.01
    np.testing.assert_allclose(est.com_m_, COM, atol=1e-3)


def test_information_form_reduces_to_papers_formula_for_equal_covariances() -> None:
    cfg = HeteroscedasticCOMConfig(
        prior_mean_m=(0.1, 0.0, -0.1),
        prior_std_m=0.5,
        stochastic_precision=False,
        orientation_clusters=False,
    )
    rng = np.random.default_rng(0)
    f, _ = wrench_at(Rotation.identity())
    coms = COM + rng.normal(scale=0.003, size=(25, 3))
    taus = np.array([np.cross(c, f) for c in coms])
    est = HeteroscedasticCOMEstimator(cfg).fit(np.tile(f, (25, 1)), taus)
    # Paper: μ_n = (Λ0⁻¹ + nΣ⁻¹)⁻¹ (Λ0⁻¹ μ0 + n Σ⁻¹ μ̄), Λ_n⁻¹ = Λ0⁻¹ + nΣ⁻¹, one Σ for all.
    g = f / np.linalg.norm(f)
    Sigma = cfg.sigma_perp_m**2 * (np.eye(3) - np.outer(g, g)) + cfg.sigma_par_m**2 * np.outer(g, g)
    L0_inv = np.eye(3) / cfg.prior_std_m**2
    mu_bar = com_measurement(np.tile(f, (25, 1)), taus).mean(axis=0)
    S_inv = np.linalg.inv(Sigma)
    prec = L0_inv + 25 * S_inv
    mu_paper = np.linalg.solve(prec, L0_inv @ np.array(cfg.prior_mean_m) + 25 * S_inv @ mu_bar)
    np.testing.assert_allclose(est.com_m_, mu_paper, atol=1e-12)
    np.testing.assert_allclose(est.com_cov_m2_, np.linalg.inv(prec), atol=1e-15)


def test_kick_inflates_the_variance_which_then_settles() -> None:
    """Paper Fig. 4c: the variance of ‖r_s‖ rises during a disturbance and settles after."""
    rng = np.random.default_rng(1)
    rots = [
        Rotation.identity(),
        Rotation.from_euler("x", 30, degrees=True),
        Rotation.from_euler("y", 30, degrees=True),
    ]

    def run(kick: bool) -> list[float]:
        est = HeteroscedasticCOMEstimator()
        traces = []
        for k, rot in enumerate(rots):
            f0, tau0 = wrench_at(rot)
            for i in range(100):
                f = f0 + rng.normal(scale=0.3, size=3)
                tau = tau0 + rng.normal(scale=0.02, size=3)
                if kick and k == 2 and 20 <= i < 40:
                    push = np.array([40.0, 0, 0])
                    f, tau = f + push, tau + np.cross([0.3, 0.2, 0.0], push)
                est.update(f, tau)
                traces.append(float(np.trace(est.com_cov_m2_)))
        return traces

    clean, kicked = run(False), run(True)
    i_kick_end = 200 + 40
    assert kicked[i_kick_end] > 3 * clean[i_kick_end]  # rose during the kick
    assert kicked[-1] < 0.5 * kicked[i_kick_end]  # ... and settled afterwards
    assert max(kicked[200:i_kick_end]) > kicked[199]  # rose, not merely stopped shrinking


def test_unfitted_raises() -> None:
    with pytest.raises(NotFittedError):
        _ = HeteroscedasticCOMEstimator().com_m_
