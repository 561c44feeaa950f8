"""Tests of the GPIS core: posterior properties, incremental updates, free space, errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from heftkit.errors import (
    InsufficientDataError,
    InvalidValueError,
    KernelRangeError,
    NotFittedError,
    NumericalError,
    ShapeError,
)
from heftkit.shape import GPIS, GPISConfig, GPISPrediction, ThinPlateKernel
from heftkit.sim.objects import SpherePart
from surfaces import sphere_points

seeds = st.integers(min_value=0, max_value=2**31 - 1)
CENTRE = np.array([0.3, -0.1, 0.2])


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def sphere_contacts(rng: np.random.Generator, n: int, r: float = 0.1) -> tuple[np.ndarray, ...]:
    pts = sphere_points(SpherePart(tuple(CENTRE), r), rng.standard_normal((n, 3)))
    return pts.points_m, pts.normals


def box_contacts(
    rng: np.random.Generator, n: int, half: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Points uniformly on the surface of an axis-aligned box about CENTRE, outward normals."""
    areas = np.array([half[1] * half[2], half[0] * half[2], half[0] * half[1]] * 2)
    face = rng.choice(6, size=n, p=areas / areas.sum())
    axis, sign = face % 3, np.where(face < 3, 1.0, -1.0)
    p = rng.uniform(-1.0, 1.0, (n, 3)) * half
    p[np.arange(n), axis] = sign * half[axis]
    nrm = np.zeros((n, 3))
    nrm[np.arange(n), axis] = sign
    return CENTRE + p, nrm


def box_sdf(x: np.ndarray, half: np.ndarray) -> np.ndarray:
    q = np.abs(x - CENTRE) - half
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
    return outside + np.minimum(q.max(axis=1), 0.0)


HALF = np.array([0.12, 0.08, 0.05])


# ---------------------------------------------------------------- posterior properties
@settings(max_examples=15, deadline=None)
@given(seed=seeds, n=st.integers(min_value=4, max_value=40))
def test_zero_mean_and_small_variance_at_contacts(seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    x, nrm = box_contacts(rng, n, HALF)
    gp = GPIS().fit(x, nrm)
    pred = gp.predict(x)
    assert pred.var is not None
    cfg = gp.config
    assert np.all(np.abs(pred.mean) < 5 * np.sqrt(cfg.noise_contact))
    assert np.all(pred.var < 2 * cfg.noise_contact)
    # the normal points carry their ±ε values
    out = gp.predict(x + cfg.epsilon_m * nrm, return_var=False).mean
    assert np.all(np.abs(out - cfg.epsilon_m) < 5 * np.sqrt(cfg.noise_normal))


@settings(max_examples=10, deadline=None)
@given(seed=seeds, prior=st.sampled_from(["sphere", "zero"]))
def test_positive_at_boundary_points_and_variance_nonnegative(seed: int, prior: str) -> None:
    rng = np.random.default_rng(seed)
    x, nrm = box_contacts(rng, 12, HALF)
    gp = GPIS(GPISConfig(prior_mean=prior)).fit(x, nrm)  # type: ignore[arg-type]
    S = gp.training_points_m_[: gp.config.n_boundary]
    np.testing.assert_allclose(np.linalg.norm(S - gp.center_m_, axis=1), gp.domain_radius_m_ / 1.02)
    assert np.all(gp.predict(S, return_var=False).mean > 0.0)
    q = gp.center_m_ + unit(rng.standard_normal((500, 3))) * gp.domain_radius_m_ * rng.uniform(
        0, 1, (500, 1)
    )
    var = gp.predict(q).var
    assert var is not None and np.all(var >= 0.0) and np.all(np.isfinite(var))
    assert np.all(var <= gp.R_**3 / 12 * (1 + 1e-12))


@settings(max_examples=10, deadline=None)
@given(seed=seeds)
def test_mean_gradient_matches_finite_differences(seed: int) -> None:
    rng = np.random.default_rng(seed)
    x, nrm = box_contacts(rng, 15, HALF)
    gp = GPIS().fit(x, nrm)
    q = CENTRE + rng.uniform(-1.3, 1.3, (20, 3)) * HALF
    q = q[gp.in_domain(q)]
    pred = gp.predict(q, return_var=False, return_grad=True)
    assert pred.grad is not None and pred.var is None
    h = 1e-6
    for axis in range(3):
        e = np.zeros(3)
        e[axis] = h
        fd = gp.predict(q + e, return_var=False).mean - gp.predict(q - e, return_var=False).mean
        np.testing.assert_allclose(pred.grad[:, axis], fd / (2 * h), rtol=1e-4, atol=1e-5)


def test_gradient_at_contacts_follows_normals() -> None:
    rng = np.random.default_rng(5)
    x, nrm = box_contacts(rng, 30, HALF)
    cos = {}
    for tangents in (False, True):
        gp = GPIS(GPISConfig(tangent_points=tangents)).fit(x, nrm)
        g = gp.predict(x, return_var=False, return_grad=True).grad
        assert g is not None
        cos[tangents] = np.einsum("ij,ij->i", unit(g), nrm)
    assert np.median(cos[True]) > 0.98 and np.mean(cos[True]) > 0.95
    # the tangent points pin the tangential slope the paper's x ± εn leave free
    assert np.mean(1 - cos[True]) < 0.6 * np.mean(1 - cos[False])


# ---------------------------------------------------------------- recovery
def test_sphere_recovered() -> None:
    rng = np.random.default_rng(0)
    x, nrm = sphere_contacts(rng, 40, r=0.1)
    # zero prior mean: the sphere must come from the data, not from the sphere prior
    gp = GPIS(GPISConfig(prior_mean="zero")).fit(x, nrm)
    dirs = unit(rng.standard_normal((400, 3)))
    # march along rays from the centre to the zero crossing
    t = np.linspace(0.05, 0.16, 221)
    pts = CENTRE + dirs[:, None, :] * t[None, :, None]
    mu = gp.predict(pts.reshape(-1, 3), return_var=False).mean.reshape(400, -1)
    radius = np.array([t[np.argmax(m > 0)] for m in mu])
    assert np.all(mu[:, 0] < 0) and np.all(mu[:, -1] > 0)
    assert np.max(np.abs(radius - 0.1)) < 0.005  # within 5 mm everywhere
    assert np.mean(np.abs(radius - 0.1)) < 0.0025  # tangent points at 2 cm bias it ~ +2 mm


def test_box_recovered_sign_and_distance() -> None:
    rng = np.random.default_rng(1)
    x, nrm = box_contacts(rng, 40, HALF)
    gp = GPIS().fit(x, nrm)
    q = CENTRE + rng.uniform(-1.5, 1.5, (20000, 3)) * HALF
    q = q[gp.in_domain(q)]
    sdf = box_sdf(q, HALF)
    mu = gp.predict(q, return_var=False).mean
    far = np.abs(sdf) > 0.015
    assert np.mean(np.sign(mu[far]) == np.sign(sdf[far])) > 0.995
    near = np.abs(sdf) < 0.01
    assert np.median(np.abs(mu[near] - sdf[near])) < 0.004


def _box_probe(rng: np.random.Generator, n_contacts: int, n_free_rays: int):
    """Contacts on the box plus free points along rays that miss it."""
    x, nrm = box_contacts(rng, n_contacts, HALF)
    free = []
    while len(free) < n_free_rays:
        o = CENTRE + unit(rng.standard_normal(3)) * 0.4
        target = CENTRE + rng.uniform(-1.6, 1.6, 3) * HALF
        d = unit(target - o)
        t = np.linspace(0.0, 0.8, 161)
        pts = o + t[:, None] * d
        if np.any(box_sdf(pts, HALF) <= 0):
            continue  # it hits: not a free ray
        pts = pts[np.all(np.abs(pts - CENTRE) < 1.8 * HALF, axis=1)]
        if len(pts):
            free.append(pts[:: max(1, len(pts) // 6)])
    return x, nrm, np.vstack(free)


def test_free_space_lowers_error_on_sparse_box() -> None:
    """8 contacts on a box plus 25 rays that missed it: the misclassified volume shrinks."""
    wrong = {True: [], False: []}
    false_inside = {True: [], False: []}
    for seed in range(4):
        rng = np.random.default_rng(seed)
        x, nrm, free = _box_probe(rng, 8, 25)
        q = CENTRE + rng.uniform(-1.5, 1.5, (20000, 3)) * HALF
        for use_free in (False, True):
            gp = GPIS().fit(x, nrm, free_m=free if use_free else None)
            q = q[gp.in_domain(q)]  # the same domain with and without free space
            sdf = box_sdf(q, HALF)
            mu = gp.predict(q, return_var=False).mean
            wrong[use_free].append(np.mean(np.sign(mu) != np.sign(sdf)))
            false_inside[use_free].append(np.mean((mu < 0) & (sdf > 0)))
            if use_free:
                assert 0 < gp.n_free_sites_ < len(free)  # only the points the GP got wrong
                held = free[gp.in_domain(free)]
                assert np.mean(gp.predict(held, return_var=False).mean > 0) > 0.97
    assert np.mean(false_inside[True]) < 0.85 * np.mean(false_inside[False])
    assert np.all(np.array(wrong[True]) < np.array(wrong[False]))  # better for every seed


def test_free_points_already_satisfied_add_no_rows() -> None:
    rng = np.random.default_rng(2)
    x, nrm = box_contacts(rng, 30, HALF)
    gp = GPIS().fit(x, nrm)
    n0 = gp.n_train_
    far_out = CENTRE + np.array([[0.0, 0.0, 0.12], [0.2, 0.0, 0.0]])  # clearly outside
    gp.add_free(far_out)
    assert gp.n_train_ == n0 and gp.n_free_pending_ == 2
    gp.add_free(CENTRE[None, :] + 10.0)  # beyond S: carries nothing, dropped
    assert gp.n_free_pending_ == 2


# ---------------------------------------------------------------- incremental updates
def _assert_same(a: GPISPrediction, b: GPISPrediction, tol: float = 1e-8) -> None:
    np.testing.assert_allclose(a.mean, b.mean, rtol=0, atol=tol)
    assert a.var is not None and b.var is not None
    np.testing.assert_allclose(a.var, b.var, rtol=0, atol=tol)


@settings(max_examples=8, deadline=None)
@given(seed=seeds, n_add=st.integers(min_value=1, max_value=12))
def test_incremental_matches_batch(seed: int, n_add: int) -> None:
    rng = np.random.default_rng(seed)
    x, nrm, free = _box_probe(rng, 10 + n_add, 6)
    gp = GPIS(GPISConfig()).fit(x[:10], nrm[:10], free_m=free)
    q = CENTRE + rng.uniform(-1.4, 1.4, (300, 3)) * HALF
    q = q[gp.in_domain(q)]
    gp.watch(q)
    added = 0
    for i in range(10, 10 + n_add):  # one at a time; the domain is fixed by the first fit
        if gp.in_domain(x[i : i + 1])[0]:
            gp.add_contacts(x[i : i + 1], nrm[i : i + 1])
            added += 1
    inc = gp.predict(q)
    watched = gp.watched_prediction()
    lml_inc = gp.log_marginal_likelihood_  # from diag(L) and z of the incremental factor
    gp.refactor()  # the same rows, one LAPACK factorisation
    assert gp.log_marginal_likelihood_ == pytest.approx(lml_inc, rel=1e-9, abs=1e-6)
    _assert_same(inc, gp.predict(q))
    _assert_same(watched, gp.predict(q))
    assert gp.n_contacts_ == 10 + added


def test_add_contacts_batch_equals_one_by_one() -> None:
    rng = np.random.default_rng(9)
    x, nrm = box_contacts(rng, 20, HALF)
    a = GPIS().fit(x[:8], nrm[:8]).add_contacts(x[8:], nrm[8:])
    b = GPIS().fit(x[:8], nrm[:8])
    for i in range(8, 20):
        b.add_contacts(x[i : i + 1], nrm[i : i + 1])
    q = CENTRE + rng.uniform(-1.4, 1.4, (200, 3)) * HALF
    q = q[a.in_domain(q)]
    _assert_same(a.predict(q), b.predict(q))


def test_watch_follows_free_space_and_removal() -> None:
    rng = np.random.default_rng(4)
    x, nrm, free = _box_probe(rng, 12, 10)
    gp = GPIS(GPISConfig()).fit(x[:10], nrm[:10])
    q = CENTRE + rng.uniform(-1.4, 1.4, (400, 3)) * HALF
    q = q[gp.in_domain(q)]
    gp.watch(q)
    gp.add_free(free)
    _assert_same(gp.watched_prediction(), gp.predict(q))
    before = gp.predict(q)
    gp.add_contacts(x[10:], nrm[10:])
    gp.remove_contact(11)
    gp.remove_contact(10)
    _assert_same(gp.watched_prediction(), gp.predict(q))
    assert gp.n_contacts_ == 10
    # removing what was added restores the model (same free sites: they came before)
    _assert_same(gp.predict(q), before)


def test_downweighting_a_wrong_contact_approaches_removal() -> None:
    rng = np.random.default_rng(14)
    x, nrm = box_contacts(rng, 25, HALF)
    bad = np.vstack([x, CENTRE + np.array([[0.0, 0.0, HALF[2] + 0.03]])])  # 3 cm off the top
    bad_n = np.vstack([nrm, [[0.0, 0.0, 1.0]]])
    q = CENTRE + rng.uniform(-1.3, 1.3, (3000, 3)) * HALF
    clean = GPIS().fit(x, nrm)
    gp = GPIS().fit(bad, bad_n)
    q = q[clean.in_domain(q) & gp.in_domain(q)]
    ref = GPIS().fit(bad, bad_n).remove_contact(25).predict(q, return_var=False).mean
    before = np.max(np.abs(gp.predict(q, return_var=False).mean - ref))
    gp.downweight_contact(25, 1e6)
    after = np.max(np.abs(gp.predict(q, return_var=False).mean - ref))
    assert after < 0.01 * before
    with pytest.raises(InvalidValueError, match="noise_scale"):
        gp.downweight_contact(0, -1.0)


def test_remove_contact_errors() -> None:
    rng = np.random.default_rng(4)
    x, nrm = box_contacts(rng, 5, HALF)
    gp = GPIS().fit(x, nrm)
    with pytest.raises(InvalidValueError, match="index"):
        gp.remove_contact(5)
    gp.remove_contact(0)
    with pytest.raises(InsufficientDataError, match="3 contacts"):
        gp.remove_contact(0)


def test_log_marginal_likelihood_matches_dense_formula() -> None:
    rng = np.random.default_rng(12)
    x, nrm = box_contacts(rng, 12, HALF)
    gp = GPIS().fit(x[:8], nrm[:8]).add_contacts(x[8:], nrm[8:])
    X, y = gp.training_points_m_, gp.training_values_
    K = ThinPlateKernel(gp.R_)(X) + np.diag(gp.training_noise_)
    sign, logdet = np.linalg.slogdet(K)
    expected = -0.5 * y @ np.linalg.solve(K, y) - 0.5 * logdet - 0.5 * len(y) * np.log(2 * np.pi)
    assert sign > 0
    assert gp.log_marginal_likelihood_ == pytest.approx(expected, rel=1e-6)


# ---------------------------------------------------------------- point clouds
def test_point_cloud_is_subsampled_and_fitted() -> None:
    rng = np.random.default_rng(6)
    x, nrm = box_contacts(rng, 6, HALF)
    cloud, _ = box_contacts(rng, 20000, HALF)
    cfg = GPISConfig(cloud_max_points=150)
    gp = GPIS(cfg).fit(x, nrm, cloud_m=cloud)
    assert gp.n_train_ <= cfg.n_boundary + 6 * 6 + 150
    mu = gp.predict(cloud[:2000], return_var=False).mean
    assert np.median(np.abs(mu)) < 0.004  # a dense cloud pins the surface


# ---------------------------------------------------------------- the R rule
def test_range_rule_and_domain() -> None:
    rng = np.random.default_rng(7)
    x, nrm = box_contacts(rng, 10, HALF)
    gp = GPIS().fit(x, nrm)
    assert gp.R_ == pytest.approx(2 * gp.domain_radius_m_ * gp.config.R_factor)
    far = gp.center_m_ + np.array([[gp.domain_radius_m_ * 1.01, 0.0, 0.0]])
    assert not gp.in_domain(far)[0] and gp.in_domain(gp.center_m_[None])[0]
    with pytest.raises(KernelRangeError, match=r"outside the valid domain radius .* R = "):
        gp.predict(far)
    with pytest.raises(KernelRangeError):
        gp.watch(far)
    with pytest.raises(KernelRangeError):
        gp.add_contacts(far, np.array([[1.0, 0.0, 0.0]]))
    # the meshing box lies in the domain
    lo, hi = gp.bounds_m_
    corners = np.array(
        [[a, b, c] for a in (lo[0], hi[0]) for b in (lo[1], hi[1]) for c in (lo[2], hi[2])]
    )
    assert np.all(gp.in_domain(corners))
    assert np.all(lo <= x.min(axis=0)) and np.all(hi >= x.max(axis=0))
    with pytest.raises(KernelRangeError, match=r"R_m = 0\.1 m is too small"):
        GPIS(GPISConfig(R_m=0.1)).fit(x, nrm)


# ---------------------------------------------------------------- bad input
def test_bad_inputs_raise_named_errors() -> None:
    rng = np.random.default_rng(8)
    x, nrm = box_contacts(rng, 6, HALF)
    with pytest.raises(InsufficientDataError, match="at least 4 contacts, got 3"):
        GPIS().fit(x[:3], nrm[:3])
    with pytest.raises(ShapeError, match=r"\(n, 3\)"):
        GPIS().fit(x[:, :2], nrm)
    with pytest.raises(ShapeError, match="normals"):
        GPIS().fit(x, nrm[:5])
    bad = x.copy()
    bad[2, 1] = np.nan
    with pytest.raises(InvalidValueError, match="non-finite"):
        GPIS().fit(bad, nrm)
    with pytest.raises(InvalidValueError, match=r"normals must be unit vectors.*got length 2"):
        GPIS().fit(x, nrm * np.array([1, 2, 1, 1, 1, 1])[:, None])
    with pytest.raises(ShapeError):
        GPIS().fit(x, nrm, free_m=np.zeros((3, 4)))
    with pytest.raises(NotFittedError):
        GPIS().predict(x)
    with pytest.raises(NotFittedError):
        _ = GPIS().R_
    gp = GPIS().fit(x, nrm)
    with pytest.raises(NotFittedError, match="watch"):
        gp.watched_prediction()
    with pytest.raises(ShapeError):
        gp.predict(np.zeros(3))


def test_empty_queries_and_updates() -> None:
    rng = np.random.default_rng(13)
    x, nrm = box_contacts(rng, 6, HALF)
    gp = GPIS().fit(x, nrm)
    n0 = gp.n_train_
    for var in (True, False):
        for grad in (True, False):
            p = gp.predict(np.zeros((0, 3)), return_var=var, return_grad=grad)
            assert p.mean.shape == (0,)
            assert (p.var is not None) == var and (p.grad is not None) == grad
    gp.add_contacts(np.zeros((0, 3)), np.zeros((0, 3))).add_free(np.zeros((0, 3)))
    assert gp.n_train_ == n0


def test_lost_factor_raises_numerical_error() -> None:
    rng = np.random.default_rng(3)
    x, nrm = box_contacts(rng, 6, HALF)
    cfg = GPISConfig(noise_contact=1e-22, noise_normal=1e-22, jitter=0.0)
    gp = GPIS(cfg).fit(x, nrm)
    with pytest.raises(NumericalError, match="Cholesky"):
        gp.add_contacts(x[:1], nrm[:1])  # an exact duplicate with (almost) no noise
