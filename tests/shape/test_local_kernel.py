"""Tests of the thin-plate kernel's optional local (Wendland) term and its GPIS option."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from heftkit.errors import ConfigError
from heftkit.shape import GPIS, GPISConfig, ThinPlateKernel, _engine
from heftkit.shape._model.kernel import kernel_for, sq_distances

seeds = st.integers(min_value=0, max_value=2**31 - 1)
SIGMA2, ELL = 0.02**2, 0.1


def ball_points(rng: np.random.Generator, n: int, radius: float) -> np.ndarray:
    v = rng.standard_normal((n, 3))
    v /= np.linalg.norm(v, axis=1)[:, None]
    return v * radius * rng.uniform(0.0, 1.0, (n, 1)) ** (1 / 3)


def test_local_term_values() -> None:
    """k(0) gains σ², the term is Wendland's ψ_{3,1} inside ℓ and exactly 0 beyond."""
    R = 1.5
    k, k0 = ThinPlateKernel(R, SIGMA2, ELL), ThinPlateKernel(R)
    assert k.variance == pytest.approx(R**3 / 12 + SIGMA2)
    d = np.array([0.0, 0.03, 0.07, 0.1, 0.2, 1.0])
    r = np.minimum(d / ELL, 1.0)
    expected = SIGMA2 * (1 - r) ** 4 * (4 * r + 1)
    np.testing.assert_allclose(k.from_distance(d) - k0.from_distance(d), expected, atol=1e-15)
    assert k.params == (R, SIGMA2, 1 / ELL)
    assert k0.params == (R, 0.0, 0.0)  # the paper's kernel: every local constant 0


@given(frac=st.floats(min_value=0.0, max_value=1.0))
def test_derivative_matches_finite_difference(frac: float) -> None:
    k = ThinPlateKernel(1.2, SIGMA2, ELL)
    d = 0.001 + 0.3 * frac
    h = 1e-7
    fd = (k.from_distance(d + h) - k.from_distance(d - h)) / (2 * h)
    assert float(k.derivative(d)) == pytest.approx(float(fd), rel=1e-5, abs=1e-9)


@given(seed=seeds)
def test_gradient_matches_finite_difference(seed: int) -> None:
    rng = np.random.default_rng(seed)
    k = ThinPlateKernel(1.0, SIGMA2, ELL)
    A = ball_points(rng, 4, 0.1)
    B = ball_points(rng, 6, 0.1)
    G = k.gradient(A, B)
    h = 1e-7
    for axis in range(3):
        e = np.zeros(3)
        e[axis] = h
        fd = (k(A + e, B) - k(A - e, B)) / (2 * h)
        np.testing.assert_allclose(G[:, :, axis], fd, rtol=1e-5, atol=1e-9)
    w = rng.standard_normal(6)
    d = np.sqrt(sq_distances(A, B))
    np.testing.assert_allclose(
        k.weighted_gradient(A, B, w, d), np.einsum("ijk,j->ik", G, w), rtol=1e-9, atol=1e-12
    )


@settings(max_examples=20, deadline=None)
@given(seed=seeds)
def test_local_term_alone_is_positive_definite_at_any_spread(seed: int) -> None:
    """Wendland's ψ_{3,1} is positive definite in 3-D for every point set, so adding it can
    not shrink the thin-plate term's valid domain."""
    rng = np.random.default_rng(seed)
    k, k0 = ThinPlateKernel(1.0, SIGMA2, ELL), ThinPlateKernel(1.0)
    P = ball_points(rng, 150, float(rng.uniform(0.05, 0.5)))
    local = k(P) - k0(P)
    assert np.linalg.eigvalsh(local).min() > -1e-12 * SIGMA2
    P = ball_points(rng, 200, 0.375)  # the GPIS domain rule: diameter 0.75 R
    assert np.linalg.eigvalsh(k(P)).min() > -1e-10 * k.variance


def test_compiled_kernel_matches_the_numpy_kernel() -> None:
    rng = np.random.default_rng(6)
    k = ThinPlateKernel(0.8, SIGMA2, ELL)
    Q = rng.uniform(-0.15, 0.15, (37, 3))
    X = rng.uniform(-0.15, 0.15, (23, 3))
    Xt = np.ascontiguousarray(X.T)
    out = np.empty((37, 23))
    _engine.kernel_fill(Q, Xt, k.params, out)
    np.testing.assert_allclose(out, k(Q, X), rtol=0, atol=1e-14)
    w = rng.standard_normal(23)
    mean, grad = np.empty(37), np.empty((37, 3))
    _engine.kernel_mean_grad(Q, Xt, w, k.params, mean, grad)
    np.testing.assert_allclose(mean, k(Q, X) @ w, rtol=0, atol=1e-13)
    np.testing.assert_allclose(grad, np.einsum("ijk,j->ik", k.gradient(Q, X), w), atol=1e-12)


def _sphere_touches(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    nrm = rng.standard_normal((n, 3))
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    return 0.2 * nrm, nrm


def test_gpis_with_the_local_kernel_matches_a_dense_gp() -> None:
    """The fitted GPIS (compiled fills, incremental factor) equals a dense numpy GP on its own
    training rows with the numpy kernel, and the paper's kernel stays the default."""
    pts, nrm = _sphere_touches(12, 1)
    cfg = GPISConfig(kernel="thin_plate_local", local_sigma_m=0.02, local_length_m=0.1)
    gp = GPIS(cfg).fit(pts, nrm)
    k = kernel_for(gp.R_, cfg)
    assert k.local_variance == pytest.approx(4e-4)
    assert kernel_for(1.0, GPISConfig()).local_variance == 0.0
    X = gp.training_points_m_ - gp.center_m_
    K = k(X) + np.diag(gp.training_noise_)
    q = pts[:5] * 1.3 - gp.center_m_
    Ks = k(q, X)
    alpha = np.linalg.solve(K, gp.training_values_)
    pred = gp.predict(q + gp.center_m_, return_var=True)
    np.testing.assert_allclose(pred.mean, Ks @ alpha, atol=1e-9)
    var = k.variance - np.einsum("ij,ji->i", Ks, np.linalg.solve(K, Ks.T))
    np.testing.assert_allclose(pred.var, var, atol=1e-9)


def test_config_names_the_valid_kernels() -> None:
    with pytest.raises(ConfigError, match="thin_plate, thin_plate_local"):
        GPISConfig(kernel="gaussian")  # type: ignore[arg-type]
    with pytest.raises(ConfigError):
        GPISConfig(local_length_m=0.0)
