"""Adding contacts in one compiled call (``_engine/add_contacts.py``, ``Posterior.try_add_contacts``)
against the general path it stands in for: the same numbers bit for bit, the same errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from heftkit.errors import InvalidValueError, KernelRangeError, NumericalError
from heftkit.shape import GPIS, GPISConfig
from heftkit.shape._model.posterior import Posterior

CENTRE = np.array([0.3, -0.1, 0.2])
HALF = np.array([0.12, 0.08, 0.05])


def ellipsoid(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """n >= 6 points on an ellipsoid about CENTRE (m) and their outward unit normals; the
    first six are the ends of its axes, so a fit on them puts every later point in the
    domain (the ball around the padded bounding box)."""
    u = rng.standard_normal((n, 3))
    u[:6] = np.vstack([np.eye(3), -np.eye(3)])
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    nrm = u / HALF
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    return CENTRE + u * HALF, nrm


def general_only(gp: GPIS) -> GPIS:
    """``gp`` with the compiled one-call path switched off (the general path only)."""
    gp._fast_add = lambda *args: False  # type: ignore[method-assign]
    return gp


def assert_identical(a: GPIS, b: GPIS) -> None:
    pa, pb = a._posterior, b._posterior
    assert pa is not None and pb is not None
    assert np.array_equal(pa.factor.L, pb.factor.L)
    assert np.array_equal(pa.factor.inverse(), pb.factor.inverse())
    assert np.array_equal(pa.z, pb.z)
    for field in ("X", "y", "noise", "kind", "contact"):
        assert np.array_equal(getattr(pa.training, field), getattr(pb.training, field)), field
    assert np.array_equal(a.contacts_m_, b.contacts_m_)
    assert np.array_equal(a.normals_, b.normals_)
    assert (a._source, a._is_real, a.n_contacts_) == (b._source, b._is_real, b.n_contacts_)


def spy_on_one_call_path(monkeypatch: pytest.MonkeyPatch) -> list[bool]:
    """What each ``Posterior.try_add_contacts`` call returned, from now on."""
    results: list[bool] = []
    original = Posterior.try_add_contacts

    def spy(self: Posterior, *args: object) -> bool:
        out = original(self, *args)  # type: ignore[arg-type]
        results.append(out)
        return out

    monkeypatch.setattr(Posterior, "try_add_contacts", spy)
    return results


configs = st.sampled_from(
    [
        GPISConfig(),
        GPISConfig(tangent_points=False),
        GPISConfig(prior_mean="sphere"),
        GPISConfig(kernel="thin_plate_local"),
    ]
)


@settings(max_examples=10, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    cfg=configs,
    k=st.integers(1, 3),
    watch=st.booleans(),
    free=st.booleans(),
)
def test_one_call_path_is_bit_identical_to_general_path(
    seed: int, cfg: GPISConfig, k: int, watch: bool, free: bool
) -> None:
    rng = np.random.default_rng(seed)
    x, nrm = ellipsoid(rng, 10 + 4 * k)
    nrm *= 1.0 + 1e-4 * rng.uniform(-1.0, 1.0, (nrm.shape[0], 1))  # renormalised by both
    free_m = CENTRE + rng.uniform(-2.0, 2.0, (40, 3)) * HALF if free else None
    a = GPIS(cfg).fit(x[:10], nrm[:10], free_m=free_m)
    b = general_only(GPIS(cfg).fit(x[:10], nrm[:10], free_m=free_m))
    q = CENTRE + rng.uniform(-1.3, 1.3, (120, 3)) * HALF
    q = q[a.in_domain(q)]
    if watch:
        a.watch(q)
        b.watch(q)
    taken = 0
    for i in range(10, x.shape[0], k):
        n_before = a.n_train_
        a.add_contacts(x[i : i + k], nrm[i : i + k])
        b.add_contacts(x[i : i + k], nrm[i : i + k])
        taken += a.n_train_ > n_before
    assert taken == 4
    assert_identical(a, b)
    pa, pb = a.predict(q), b.predict(q)
    assert np.array_equal(pa.mean, pb.mean) and pa.var is not None and pb.var is not None
    assert np.array_equal(pa.var, pb.var)
    if watch:
        wa, wb = a.watched_prediction(), b.watched_prediction()
        assert np.array_equal(wa.mean, wb.mean)


def test_one_call_path_is_taken_for_plain_arrays(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(1)
    x, nrm = ellipsoid(rng, 15)
    gp = GPIS().fit(x[:10], nrm[:10])
    gp.add_contacts(x[14:15], nrm[14:15])  # the first add after a fit grows the buffers
    results = spy_on_one_call_path(monkeypatch)
    gp.add_contacts(x[10:11], nrm[10:11])
    gp.add_contacts(x[11:13].tolist(), nrm[11:13].tolist())  # lists: the general path
    gp.add_contacts(x[13:14], nrm[13:14])
    assert results == [True, True]
    assert gp.n_contacts_ == 15


def _bad_inputs(x: np.ndarray, nrm: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, type, str]]:
    nan_point = x[:1].copy()
    nan_point[0, 1] = np.nan
    far = x[:1] + 10.0
    return [
        (nan_point, nrm[:1], InvalidValueError, "non-finite"),
        (x[:1], nrm[:1] * 2.0, InvalidValueError, "unit vectors.*got length 2"),
        (x[:1], np.full((1, 3), np.inf), InvalidValueError, "non-finite"),
        (far, nrm[:1], KernelRangeError, "new contact 0 .* outside the valid domain"),
    ]


def test_refused_input_raises_the_general_paths_error_and_changes_nothing(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    rng = np.random.default_rng(2)
    x, nrm = ellipsoid(rng, 13)
    for bad_x, bad_n, error, message in _bad_inputs(x, nrm):
        a = GPIS().fit(x[:10], nrm[:10]).add_contacts(x[12:13], nrm[12:13])  # buffers grown
        b = general_only(GPIS().fit(x[:10], nrm[:10]).add_contacts(x[12:13], nrm[12:13]))
        results = spy_on_one_call_path(monkeypatch)
        with pytest.raises(error, match=message) as got_a:
            a.add_contacts(bad_x, bad_n)
        assert results == [False]  # the one call refused; the general path raised
        with pytest.raises(error) as got_b:
            b.add_contacts(bad_x, bad_n)
        assert str(got_a.value) == str(got_b.value)
        assert_identical(a, b)
        a.add_contacts(x[10:12], nrm[10:12])  # still usable, still in step
        b.add_contacts(x[10:12], nrm[10:12])
        assert_identical(a, b)


def test_lost_pivot_raises_numerical_error_and_changes_nothing(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    rng = np.random.default_rng(3)
    x, nrm = ellipsoid(rng, 9)
    cfg = GPISConfig(noise_contact=1e-22, noise_normal=1e-22, noise_tangent=1e-22, jitter=0.0)
    gp = GPIS(cfg).fit(x[:8], nrm[:8]).add_contacts(x[8:], nrm[8:])  # buffers grown
    n0 = gp.n_train_
    results = spy_on_one_call_path(monkeypatch)
    with pytest.raises(NumericalError, match="Cholesky"):
        gp.add_contacts(x[:1], nrm[:1])  # an exact duplicate with (almost) no noise
    assert results == [False]
    assert gp.n_train_ == n0 and gp.n_contacts_ == 9
    post = gp._posterior
    assert post is not None and post.factor.n == n0 and post.z.shape == (n0,)
