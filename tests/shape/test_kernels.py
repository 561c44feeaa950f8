"""Tests of the thin-plate kernel: values, derivatives, validity range, errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from heftkit.errors import ConfigError, InvalidValueError, KernelRangeError, ShapeError
from heftkit.shape import ThinPlateKernel
from heftkit.shape._model.kernel import sq_distances

radii = st.floats(min_value=0.05, max_value=5.0)
seeds = st.integers(min_value=0, max_value=2**31 - 1)


def ball_points(rng: np.random.Generator, n: int, radius: float) -> np.ndarray:
    v = rng.standard_normal((n, 3))
    v /= np.linalg.norm(v, axis=1)[:, None]
    return v * radius * rng.uniform(0.0, 1.0, (n, 1)) ** (1 / 3)


def test_values_at_zero_and_range() -> None:
    k = ThinPlateKernel(2.0)
    assert k.from_distance(0.0) == pytest.approx(8.0 / 12.0)
    assert k.variance == pytest.approx(8.0 / 12.0)
    assert k.from_distance(2.0) == pytest.approx(0.0, abs=1e-15)
    d = np.linspace(0.0, 2.0, 101)
    assert np.all(np.diff(k.from_distance(d)) < 0.0)  # strictly decreasing on [0, R]


@given(R=radii, frac=st.floats(min_value=0.0, max_value=1.0))
def test_derivative_matches_finite_difference(R: float, frac: float) -> None:
    k = ThinPlateKernel(R)
    d = frac * R * 0.98 + 0.01 * R
    h = 1e-6 * R
    fd = (k.from_distance(d + h) - k.from_distance(d - h)) / (2 * h)
    assert float(k.derivative(d)) == pytest.approx(float(fd), rel=1e-6, abs=1e-9 * R**2)


@given(seed=seeds, R=radii)
def test_gradient_matches_finite_difference(seed: int, R: float) -> None:
    rng = np.random.default_rng(seed)
    k = ThinPlateKernel(R)
    A = ball_points(rng, 4, 0.45 * R)
    B = ball_points(rng, 5, 0.45 * R)
    G = k.gradient(A, B)
    h = 1e-6 * R
    for axis in range(3):
        e = np.zeros(3)
        e[axis] = h
        fd = (k(A + e, B) - k(A - e, B)) / (2 * h)
        np.testing.assert_allclose(G[:, :, axis], fd, rtol=1e-5, atol=1e-8 * R**2)
    w = rng.standard_normal(5)
    d = np.sqrt(sq_distances(A, B))
    np.testing.assert_allclose(
        k.weighted_gradient(A, B, w, d), np.einsum("ijk,j->ik", G, w), rtol=1e-9, atol=1e-12
    )


def shell_points(diameter: float, n_shells: int = 6, per_shell: int = 300) -> np.ndarray:
    """Fibonacci spheres on ``n_shells`` radii spread over the outer 10 % of a ball of the
    given diameter: the point sets on which the thin-plate kernel first loses positive
    semi-definiteness (its degree-0 and degree-1 spherical-harmonic parts; issue 13 §4).
    Random points filling a ball miss it (200 of them pass at 0.85 R)."""
    i = np.arange(per_shell) + 0.5
    z = 1.0 - 2.0 * i / per_shell
    t = np.pi * (3.0 - np.sqrt(5.0)) * i
    u = np.column_stack([np.sqrt(1.0 - z * z) * np.cos(t), np.sqrt(1.0 - z * z) * np.sin(t), z])
    radii = 0.5 * diameter * np.linspace(0.9, 1.0, n_shells)
    return np.vstack([r * u for r in radii])


@pytest.mark.parametrize("R", [0.3, 2.0])
def test_matrix_is_positive_semidefinite_on_the_gpis_domain(R: float) -> None:
    """Shells of diameter R / R_FACTOR_MIN (the widest GPIS domain) give a PSD matrix."""
    from heftkit.shape._config import R_FACTOR_MIN

    k = ThinPlateKernel(R)
    K = k(shell_points(R / R_FACTOR_MIN))
    np.testing.assert_allclose(K, K.T, atol=1e-15 * R**3)
    assert np.linalg.eigvalsh(K).min() > 1e-7 * k.variance  # measured +2.5e-7 k(0)


@pytest.mark.parametrize(("fraction", "below"), [(0.78, -1e-6), (0.80, -3e-5), (1.0, -0.05)])
def test_matrix_is_indefinite_on_shells_beyond_three_quarters_of_R(
    fraction: float, below: float
) -> None:
    """Past diameter 3R/4 the shells give negative eigenvalues (measured −1.3e-6, −3.4e-5 and
    −9 % of k(0)): why GPISConfig refuses R_factor < 1.4."""
    k = ThinPlateKernel(1.0)
    assert np.linalg.eigvalsh(k(shell_points(fraction), check=False)).min() < below * k.variance


def test_not_positive_semidefinite_in_3d_at_full_range() -> None:
    """d <= R alone is not enough in 3-D: random points filling a ball of diameter R."""
    rng = np.random.default_rng(0)
    k = ThinPlateKernel(1.0)
    P = ball_points(rng, 500, 0.5)  # every pair within R
    assert np.linalg.eigvalsh(k(P)).min() < -1e-3 * k.variance


def test_matrix_matches_direct_formula() -> None:
    rng = np.random.default_rng(3)
    k = ThinPlateKernel(1.5)
    A, B = ball_points(rng, 7, 0.7), ball_points(rng, 9, 0.7)
    d = np.linalg.norm(A[:, None] - B[None], axis=2)
    np.testing.assert_allclose(k(A, B), (2 * d**3 - 3 * 1.5 * d**2 + 1.5**3) / 12, atol=1e-13)


def test_range_check_fires_with_numbers() -> None:
    k = ThinPlateKernel(1.0)
    A = np.array([[0.0, 0.0, 0.0]])
    B = np.array([[1.25, 0.0, 0.0]])
    with pytest.raises(KernelRangeError, match=r"1\.25.*R = 1 m"):
        k(A, B)
    with pytest.raises(KernelRangeError):
        k.from_distance(np.array([0.5, 1.01]))
    with pytest.raises(KernelRangeError):
        k.gradient(A, B)
    # allowed without the check (the caller vouches for the geometry)
    assert k(A, B, check=False).shape == (1, 1)


def test_bad_inputs() -> None:
    with pytest.raises(ConfigError, match="R"):
        ThinPlateKernel(0.0)
    with pytest.raises(ConfigError):
        ThinPlateKernel(float("nan"))
    k = ThinPlateKernel(1.0)
    with pytest.raises(ShapeError, match=r"\(n, 3\)"):
        k(np.zeros((3, 2)))
    with pytest.raises(ShapeError):
        k(np.zeros((0, 3)))
    with pytest.raises(InvalidValueError, match="non-finite"):
        k(np.array([[0.0, np.nan, 0.0]]))


def test_compiled_kernel_matches_the_numpy_kernel() -> None:
    """The engine's one compiled copy of the formula (through the kernel's params) gives the
    numpy kernel's matrix, the mean of its rows and their gradient."""
    from heftkit.shape import _engine

    rng = np.random.default_rng(5)
    k = ThinPlateKernel(0.8)
    Q = rng.uniform(-0.2, 0.2, (37, 3))
    X = rng.uniform(-0.2, 0.2, (23, 3))
    Xt = np.ascontiguousarray(X.T)
    out = np.empty((37, 23))
    _engine.kernel_fill(Q, Xt, k.params, out)
    np.testing.assert_allclose(out, k(Q, X), rtol=0, atol=1e-14)
    w = rng.standard_normal(23)
    mean, grad = np.empty(37), np.empty((37, 3))
    _engine.kernel_mean_grad(Q, Xt, w, k.params, mean, grad)
    np.testing.assert_allclose(mean, k(Q, X) @ w, rtol=0, atol=1e-13)
    np.testing.assert_allclose(grad, np.einsum("ijk,j->ik", k.gradient(Q, X), w), atol=1e-13)
    K12, K22 = _engine.kernel_new_rows(X, Q[:4].copy(), k.params, np.full(4, 0.5))
    np.testing.assert_allclose(K12, k(X, Q[:4]), rtol=0, atol=1e-14)
    np.testing.assert_allclose(K22, k(Q[:4]) + 0.5 * np.eye(4), rtol=0, atol=1e-14)
