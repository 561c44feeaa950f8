"""Touches that decide candidate mirror planes (heftkit.shape._touch_mirror, opt-in
``NextTouchConfig.mirror_every``)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from heftkit.errors import ConfigError
from heftkit.shape import GPIS, GPISConfig, MeshConfig, NextTouchConfig, extract_mesh, next_touches
from heftkit.shape._model.symmetry import reflect_points, reflect_vectors
from heftkit.shape._touch_mirror import mirror_due, mirror_touch, undecided_planes
from heftkit.sim.probe import ProbeConfig, probe_object
from heftkit.sim.shapes import generated_object

#: Symmetry detection on, but no plane can pass the score test (and no best-plane fallback):
#: every candidate is undecided.
NEVER_ACCEPT = GPISConfig(symmetry="detect", symmetry_max_score=1e-9, symmetry_fallback_score=0.0)


@pytest.fixture(scope="module")
def one_sided_table():  # type: ignore[no-untyped-def]
    """A generated table (symmetric about x = 0 and y = 0) touched only where x > 0."""
    obj = generated_object(24)
    p = probe_object(obj, ProbeConfig(n_contacts=120, approach_free_points=0), seed=0)
    side = p.contacts_m[:, 0] > 0.02
    contacts, normals = p.contacts_m[side][:16], p.normals[side][:16]
    gp = GPIS(NEVER_ACCEPT).fit(contacts, normals)
    surface = extract_mesh(gp, None, MeshConfig(resolution=28, with_sigma=False))
    return gp, surface, contacts, normals


def test_the_touch_is_the_mirror_image_of_a_contact_under_an_undecided_plane(
    one_sided_table,  # type: ignore[no-untyped-def]
) -> None:
    gp, _, contacts, normals = one_sided_table
    assert gp.symmetry_planes_.shape == (0, 4)  # nothing accepted
    planes = undecided_planes(gp)
    assert len(planes) >= 3
    cfg = NextTouchConfig(mirror_every=1, standoff_m=0.04)
    touch = mirror_touch(gp, np.zeros((0, 3)), cfg)
    assert touch is not None
    # the target is exactly the image (point and normal) of one contact under one candidate
    found = []
    for k, plane in enumerate(planes):
        images = reflect_points(contacts, plane)
        image_normals = reflect_vectors(normals, plane)
        gap = np.linalg.norm(images - touch.point_m, axis=1)
        i = int(np.argmin(gap))
        if gap[i] < 1e-9:
            found.append(k)
            np.testing.assert_allclose(touch.normal, image_normals[i], atol=1e-9)
            # not the contact itself: the image is a new place
            assert np.linalg.norm(contacts[i] - touch.point_m) > 2 * gp.config.epsilon_m
    assert found, "the touch is no contact's mirror image"
    np.testing.assert_allclose(touch.approach, -touch.normal)
    np.testing.assert_allclose(touch.start_m, touch.point_m + 0.04 * touch.normal)
    assert touch.path_start_m is None
    assert touch.sigma_m > 0
    assert touch.score == pytest.approx(touch.sigma_m**2)


def test_the_chosen_image_is_the_most_uncertain_of_its_plane(one_sided_table) -> None:  # type: ignore[no-untyped-def]
    gp, _, contacts, _ = one_sided_table
    touch = mirror_touch(gp, np.zeros((0, 3)), NextTouchConfig(mirror_every=1))
    assert touch is not None
    for plane in undecided_planes(gp):
        images = reflect_points(contacts, plane)
        hit = np.linalg.norm(images - touch.point_m, axis=1) < 1e-9
        if np.any(hit):
            var = gp.predict(images[gp.in_domain(images)], return_var=True).var
            assert var is not None
            # among the most uncertain images of its plane (the largest σ of the images
            # neither confirmed nor contradicted)
            assert touch.sigma_m**2 >= float(np.median(var))
            assert touch.sigma_m**2 > 10 * float(np.min(var))
            break
    else:
        pytest.fail("the touch is no image under an undecided plane")


def test_keep_out_moves_the_touch_to_another_image(one_sided_table) -> None:  # type: ignore[no-untyped-def]
    gp, _, _, _ = one_sided_table
    cfg = NextTouchConfig(mirror_every=1, keep_out_radius_m=0.05)
    first = mirror_touch(gp, np.zeros((0, 3)), cfg)
    assert first is not None
    second = mirror_touch(gp, first.point_m[None], cfg)
    assert second is not None
    assert np.linalg.norm(second.point_m - first.point_m) >= 0.05


def test_next_touches_mixes_mirror_touches_one_in_k(one_sided_table) -> None:  # type: ignore[no-untyped-def]
    gp, surface, _, _ = one_sided_table
    n = gp.n_contacts_
    base = NextTouchConfig(count=3, seed=4)
    plain = next_touches(gp, surface, base)
    # due: the contact count is a multiple of k -> the first touch is the mirror touch
    due = replace(base, mirror_every=n)
    assert mirror_due(gp, due)
    mixed = next_touches(gp, surface, due)
    expected = mirror_touch(gp, np.zeros((0, 3)), due)
    assert expected is not None
    np.testing.assert_allclose(mixed[0].point_m, expected.point_m)
    assert [t.rank for t in mixed] == [0, 1, 2]
    assert mixed[1].path_start_m is not None  # the rest come from the path rule
    # not due -> exactly the path rule's touches
    not_due = replace(base, mirror_every=n + 1)
    assert not mirror_due(gp, not_due)
    for a, b in zip(next_touches(gp, surface, not_due), plain, strict=True):
        np.testing.assert_allclose(a.point_m, b.point_m)


def test_models_without_symmetry_detection_never_get_mirror_touches() -> None:
    obj = generated_object(24)
    p = probe_object(obj, ProbeConfig(n_contacts=12, approach_free_points=0), seed=1)
    gp = GPIS(GPISConfig()).fit(p.contacts_m, p.normals)
    cfg = NextTouchConfig(mirror_every=1)
    assert not mirror_due(gp, cfg)
    assert undecided_planes(gp) == []
    assert mirror_touch(gp, np.zeros((0, 3)), cfg) is None


def test_accepted_planes_are_not_undecided() -> None:
    """40 touches of the table: both vertical planes accepted, neither offered again."""
    obj = generated_object(24)
    p = probe_object(obj, ProbeConfig(n_contacts=40, approach_free_points=12), seed=0)
    gp = GPIS(GPISConfig(symmetry="detect")).fit(p.contacts_m, p.normals, free_m=p.free_m)
    accepted = gp.symmetry_planes_
    assert accepted.shape[0] == 2
    for plane in undecided_planes(gp):
        for row in accepted:
            assert abs(float(plane.normal @ row[:3])) < 0.985


@pytest.mark.parametrize("bad", [-1, 1.5, True])
def test_mirror_every_is_validated(bad: object) -> None:
    with pytest.raises(ConfigError, match="mirror_every"):
        NextTouchConfig(mirror_every=bad)  # type: ignore[arg-type]
    assert NextTouchConfig().mirror_every == 0  # off by default


def test_an_image_a_probe_missed_is_not_proposed_again(one_sided_table) -> None:  # type: ignore[no-untyped-def]
    """A miss leaves free points through the image: the next mirror touch goes elsewhere."""
    import copy

    gp, _, _, _ = one_sided_table
    cfg = NextTouchConfig(mirror_every=1)
    first = mirror_touch(gp, np.zeros((0, 3)), cfg)
    assert first is not None
    missed = copy.deepcopy(gp)
    ray = first.start_m + np.arange(0.0, 0.2, 0.03)[:, None] * first.approach  # through it
    missed.add_free(ray)
    second = mirror_touch(missed, np.zeros((0, 3)), cfg)
    assert second is not None
    assert np.min(np.linalg.norm(ray - second.point_m, axis=1)) >= cfg.mirror_free_radius_m
    # with the check off the same image may come back
    off = replace(cfg, mirror_free_radius_m=0.0)
    again = mirror_touch(missed, np.zeros((0, 3)), off)
    assert again is not None
    with pytest.raises(ConfigError, match="mirror_free_radius_m"):
        NextTouchConfig(mirror_free_radius_m=-0.01)
