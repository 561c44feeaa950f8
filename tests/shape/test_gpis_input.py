"""GPIS input it must refuse or handle (issue 13 §3): memory, extent, normals, object size."""

from __future__ import annotations

import numpy as np
import pytest

from heftkit.errors import CapacityError, PlausibilityError
from heftkit.shape import GPIS, GPISConfig, MeshConfig, extract_mesh
from heftkit.shape._model.domain import thin_contacts
from heftkit.shape._model.factor import IncrementalCholesky


def fibonacci(n: int) -> np.ndarray:
    """n unit vectors spread evenly over the sphere (n, 3)."""
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    t = np.pi * (3.0 - np.sqrt(5.0)) * i
    return np.column_stack([np.sqrt(1 - z * z) * np.cos(t), np.sqrt(1 - z * z) * np.sin(t), z])


def test_a_large_contact_set_is_thinned_to_max_contacts() -> None:
    """20,000 contacts used to ask for 107 GiB; now the fit keeps at most max_contacts real
    contacts, spread over the surface, and the factor stays proportional to the rows."""
    u = fibonacci(20_000)
    gp = GPIS(GPISConfig(max_contacts=300)).fit(0.2 * u, u)
    assert 150 <= gp.n_contacts_ <= 300
    kept = gp.contacts_m_
    # real contacts, with their own normals
    assert np.allclose(np.linalg.norm(kept, axis=1), 0.2)
    np.testing.assert_allclose(gp.normals_, kept / 0.2, atol=1e-12)
    # spread: every original contact lies near a kept one
    d = np.linalg.norm(0.2 * u[:, None, :][::50] - kept[None], axis=2).min(axis=1)
    assert d.max() < 0.06
    post = gp._posterior
    assert post is not None
    cap = post.factor._buf.shape[0]
    assert gp.n_train_ <= cap <= 1.25 * gp.n_train_ + 256  # no power-of-two round-up
    p = gp.predict(kept[:5])
    assert np.all(np.abs(p.mean) < 5e-3)


def test_thin_contacts_keeps_everything_below_the_bound() -> None:
    pts = np.random.default_rng(0).uniform(-1, 1, (50, 3))
    np.testing.assert_array_equal(thin_contacts(pts, 50), np.arange(50))
    idx = thin_contacts(pts, 20)
    assert 0 < idx.size <= 20 and np.all(np.diff(idx) > 0)


def test_factor_buffers_grow_proportionally_not_to_a_power_of_two() -> None:
    """3,000 contacts (18,048 rows) asked for two 32768² buffers."""
    f = IncrementalCholesky(0.5, 1.0)
    f.reset(np.eye(1000), np.ones(1000))
    assert f._buf.shape[0] == 1000
    for _ in range(3):
        f.append(np.zeros((f.n, 10)), np.eye(10), np.ones(10))
    assert f._buf.shape[0] == 1250 and f.n == 1030


def test_a_factor_beyond_max_factor_bytes_is_refused_with_the_numbers() -> None:
    u = fibonacci(400)
    cfg = GPISConfig(max_factor_bytes=16 * 1000**2)  # 1000 rows
    with pytest.raises(CapacityError, match=r"2\d\d\d training rows.*max_factor_bytes"):
        GPIS(cfg).fit(0.2 * u, u)
    f = IncrementalCholesky(0.5, 1.0, max_bytes=16 * 100**2)
    f.reset(np.eye(90), np.ones(90))
    with pytest.raises(CapacityError, match="110 training rows"):
        f.append(np.zeros((90, 20)), np.eye(20), np.ones(20))


def test_add_contacts_past_max_contacts_is_refused() -> None:
    u = fibonacci(12)
    gp = GPIS(GPISConfig(max_contacts=10)).fit(0.2 * u[:10], u[:10])
    with pytest.raises(CapacityError, match="max_contacts = 10"):
        gp.add_contacts(0.2 * u[10:], u[10:])


@pytest.mark.parametrize(
    ("scale_row", "factor", "match"),
    [
        (3, 1000.0, r"row\(s\) 3 .*millimetres"),  # one row in millimetres
        (None, 500.0, r"span 317 m.*and 4 more"),  # contacts ~100 m apart
        (2, 1e200, r"row\(s\) 2 .*e\+199 m away"),  # overflow-size coordinate, no "R ... inf"
    ],
)
def test_contacts_beyond_the_robots_reach_are_refused_naming_rows(
    scale_row: int | None, factor: float, match: str
) -> None:
    u = fibonacci(12)
    x = 0.2 * u
    if scale_row is None:
        x = x * factor
    else:
        x[scale_row] *= factor
    with pytest.raises(PlausibilityError, match=match) as info:
        GPIS().fit(x, u)
    assert "max_extent_m = 3 m" in str(info.value)
    assert "inf" not in str(info.value)


def test_a_too_small_object_is_refused() -> None:
    u = fibonacci(12)
    with pytest.raises(PlausibilityError, match=r"min_extent_m = 0\.02 m"):
        GPIS().fit(0.002 * u, u)


def test_inward_normals_are_refused_naming_the_rows() -> None:
    """Six flipped normals gave six blobs and next-touch proposals on them."""
    u = fibonacci(12)
    nrm = u.copy()
    nrm[:11] *= -1.0
    with pytest.raises(PlausibilityError, match=r"11 of 12 .*rows 0, 1, 2, .* and 3 more"):
        GPIS().fit(0.2 * u, nrm)
    nrm[:6] *= -1.0  # half inward: allowed (a non-convex object can look like this)
    assert GPIS().fit(0.2 * u, nrm).n_contacts_ == 12


def test_small_objects_are_not_blown_up_by_absolute_lengths() -> None:
    """A 1 cm sphere meshed 2.6× too large in volume with ε = 1 cm, padding 2 cm; the lengths
    now shrink with the object (length_fraction) and large objects are untouched."""
    u = fibonacci(30)
    r = 0.01
    gp = GPIS().fit(r * u, u)
    extent = float(np.linalg.norm(np.ptp(r * u, axis=0)))
    assert gp.epsilon_m_ == pytest.approx(0.05 * extent, rel=1e-12)
    mesh = extract_mesh(gp, None, MeshConfig(resolution=32, with_sigma=False))
    assert mesh.volume / (4 / 3 * np.pi * r**3) == pytest.approx(1.0, abs=0.2)
    assert GPIS().fit(0.3 * u, u).epsilon_m_ == GPISConfig().epsilon_m
