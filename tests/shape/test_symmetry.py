"""Mirror symmetry detected from touches (heftkit.shape._model.symmetry, GPIS symmetry=...)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from heftkit.errors import ConfigError
from heftkit.shape import GPIS, GPISConfig
from heftkit.shape._model.symmetry import (
    MirrorPlane,
    mirror_copies,
    reflect_points,
    reflect_vectors,
)
from heftkit.sim.probe import ProbeConfig, probe_object
from heftkit.sim.shapes import generated_object

DETECT = GPISConfig(symmetry="detect")


def _plane(normal: np.ndarray, offset: float) -> MirrorPlane:
    u = np.asarray(normal, dtype=float)
    return MirrorPlane(u / np.linalg.norm(u), offset, 0.0, 0.0)


@settings(max_examples=30, deadline=None)
@given(
    st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(
        lambda v: float(np.linalg.norm(v)) > 0.1
    ),
    st.floats(-0.5, 0.5),
    st.integers(0, 2**31 - 1),
)
def test_reflection_is_an_involution_that_fixes_the_plane(
    normal: list[float], offset: float, seed: int
) -> None:
    plane = _plane(np.array(normal), offset)
    x = np.random.default_rng(seed).uniform(-1, 1, (7, 3))
    xr = reflect_points(x, plane)
    np.testing.assert_allclose(reflect_points(xr, plane), x, atol=1e-12)
    # the midpoint of a point and its image lies on the plane, the chord is along the normal
    np.testing.assert_allclose(0.5 * (x + xr) @ plane.normal, offset, atol=1e-12)
    chord = xr - x
    np.testing.assert_allclose(np.cross(chord, plane.normal), 0.0, atol=1e-12)
    v = reflect_vectors(x, plane)
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), np.linalg.norm(x, axis=1))


def test_mirror_copies_are_the_group_orbit_originals_first() -> None:
    planes = [_plane(np.array([1.0, 0, 0]), 0.1), _plane(np.array([0, 1.0, 0]), -0.2)]
    x = np.array([[0.3, 0.5, 0.7], [0.0, 0.0, 0.0]])
    n = np.array([[1.0, 0, 0], [0, 1.0, 0]])
    pts, nrm = mirror_copies(x, planes, n)
    assert nrm is not None
    assert pts.shape == (8, 3)
    np.testing.assert_allclose(pts[:2], x)
    np.testing.assert_allclose(pts[2:4], [[-0.1, 0.5, 0.7], [0.2, 0.0, 0.0]])
    np.testing.assert_allclose(pts[4:6], [[0.3, -0.9, 0.7], [0.0, -0.4, 0.0]])
    np.testing.assert_allclose(pts[6:8], [[-0.1, -0.9, 0.7], [0.2, -0.4, 0.0]])
    np.testing.assert_allclose(nrm[2], [-1.0, 0, 0])
    np.testing.assert_allclose(nrm[5], [0, -1.0, 0])


def _probe(index: int, n: int, seed: int = 0):  # type: ignore[no-untyped-def]
    obj = generated_object(index)
    p = probe_object(obj, ProbeConfig(n_contacts=n, approach_free_points=12), seed=seed)
    return obj, p


def test_symmetric_table_gets_its_two_vertical_planes() -> None:
    """A table (four legs, a top) is mirror-symmetric about x = 0 and y = 0."""
    _, p = _probe(24, 40)
    gp = GPIS(DETECT).fit(p.contacts_m, p.normals, free_m=p.free_m)
    planes = gp.symmetry_planes_
    axes = sorted(int(np.argmax(np.abs(row[:3]))) for row in planes)
    assert axes == [0, 1]
    for row in planes:
        assert np.max(np.abs(row[:3])) > 0.999
        assert abs(row[3]) < 0.03  # offset, m (the table is centred on x = y = 0)
    # the mirror copies are model rows, not contacts the user gave
    assert gp.n_contacts_ == 40
    np.testing.assert_allclose(gp.contacts_m_, p.contacts_m)
    assert gp.n_train_ >= 4 * 40 * 6


def test_bracket_gets_only_its_one_plane() -> None:
    """An L-bracket is symmetric about y = 0 only: no plane across x or z is accepted."""
    _, p = _probe(16, 40)
    gp = GPIS(DETECT).fit(p.contacts_m, p.normals, free_m=p.free_m)
    planes = gp.symmetry_planes_
    assert planes.shape == (1, 4)
    assert abs(planes[0, 1]) > 0.999 and abs(planes[0, 3]) < 0.01


def test_symmetry_lowers_chamfer_on_a_table() -> None:
    """15 touches of a table: the mirrored model is closer to the truth than the paper's."""
    from heftkit.shape import MeshConfig, chamfer_distance, extract_mesh

    obj, p = _probe(24, 15)
    cd = {}
    for name, cfg in (("paper", GPISConfig()), ("detect", DETECT)):
        gp = GPIS(cfg).fit(p.contacts_m, p.normals, free_m=p.free_m)
        mesh = extract_mesh(gp, None, MeshConfig(resolution=40, with_sigma=False))
        cd[name] = chamfer_distance(obj.mesh, mesh, n_samples=2000, seed=0)
    assert cd["detect"] < 0.8 * cd["paper"]


def test_updates_mirror_new_contacts_and_free_points() -> None:
    _, p = _probe(24, 40)
    gp = GPIS(DETECT).fit(p.contacts_m[:30], p.normals[:30])
    copies = 2 ** gp.symmetry_planes_.shape[0]
    assert copies >= 2
    rows = gp.n_train_
    gp.add_contacts(p.contacts_m[30:32], p.normals[30:32])
    assert gp.n_contacts_ == 32
    assert gp.n_train_ - rows == copies * 2 * 6
    np.testing.assert_allclose(gp.contacts_m_, p.contacts_m[:32])
    # removing the added contacts and adding them again gives the same posterior
    before = gp.predict(p.contacts_m[32:40])
    gp.remove_contact(31)
    gp.remove_contact(30)
    assert gp.n_contacts_ == 30 and gp.n_train_ == rows
    np.testing.assert_allclose(gp.contacts_m_, p.contacts_m[:30])
    gp.add_contacts(p.contacts_m[30:32], p.normals[30:32])
    after = gp.predict(p.contacts_m[32:40])
    np.testing.assert_allclose(after.mean, before.mean, atol=1e-8)
    noise = gp.training_noise_
    gp.downweight_contact(0, 1e6)  # the real contact and all its copies
    assert np.count_nonzero(gp.training_noise_ > 1e5 * noise) == copies * 6


def test_paper_form_has_no_planes_and_bad_choice_is_refused() -> None:
    _, p = _probe(24, 15)
    gp = GPIS(GPISConfig()).fit(p.contacts_m, p.normals)
    assert gp.symmetry_planes_.shape == (0, 4)
    with pytest.raises(ConfigError, match="none, detect"):
        GPISConfig(symmetry="mirror")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="symmetry_max_outliers"):
        GPISConfig(symmetry_max_outliers=1.5)
    with pytest.raises(ConfigError, match="normals, normals\\+extent"):
        GPISConfig(symmetry_candidates="all")  # type: ignore[arg-type]


def test_extent_candidates_give_orthogonal_planes() -> None:
    """With the contacts' principal axes as extra candidates the accepted planes stay
    mutually orthogonal (their reflections commute)."""
    _, p = _probe(24, 40)
    cfg = GPISConfig(symmetry="detect", symmetry_candidates="normals+extent")
    planes = GPIS(cfg).fit(p.contacts_m, p.normals, free_m=p.free_m).symmetry_planes_
    assert planes.shape[0] >= 2
    gram = planes[:, :3] @ planes[:, :3].T
    np.testing.assert_allclose(gram, np.eye(planes.shape[0]), atol=1e-12)


def test_mirror_copies_are_trusted_less_and_sigma_not_narrower_than_the_touches() -> None:
    _, p = _probe(24, 40)
    cfg = GPISConfig(symmetry="detect", variance_scale="evidence")
    gp = GPIS(cfg).fit(p.contacts_m, p.normals, free_m=p.free_m)
    noise = gp.training_noise_[48 : 48 + 6 * 40 * 2]  # after the 48 boundary rows
    real, copy = noise[: 6 * 40], noise[6 * 40 :]
    np.testing.assert_allclose(copy, cfg.symmetry_noise_scale * real, rtol=1e-3)  # + jitter
    paper = GPIS(GPISConfig(variance_scale="evidence")).fit(
        p.contacts_m, p.normals, free_m=p.free_m
    )
    assert gp.variance_scale_ >= paper.variance_scale_ * (1 - 1e-9)


def test_a_mirror_image_is_confirmed_only_by_a_touch_of_the_same_face() -> None:
    """Contact 0 at x = 0.3 facing +x; its image about x = 0 is (−0.3, 0, 0) facing −x."""
    from heftkit.shape._model.symmetry import confirmed_images

    u = np.array([1.0, 0.0, 0.0])
    x = np.array([[0.3, 0.0, 0.0], [-0.3, 0.05, 0.0], [0.0, 0.2, 0.0]])
    n = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    conf = confirmed_images(x, n, u, 0.0, 0.01, 0.1)
    # 0 and 1 confirm each other (same face, 5 cm apart); 2 lies on the plane: never
    assert conf.tolist() == [True, True, False]
    # the same touch with its normal turned away does not confirm
    n_bad = n.copy()
    n_bad[1] = [0.0, 0.0, 1.0]
    assert confirmed_images(x, n_bad, u, 0.0, 0.01, 0.1).tolist() == [False, False, False]
    # nor one 2 cm off the image's tangent plane
    x_off = x.copy()
    x_off[1, 0] = -0.32
    assert not confirmed_images(x_off, n, u, 0.0, 0.01, 0.1)[0]


def test_chair_at_thirty_touches_gets_only_its_left_right_plane() -> None:
    """The README flow: 30 touches of the catalogue chair in EE1's frame (10 missed rays).
    The round-3 test also took a front-back and a top-bottom plane, whose mirror images the
    touches contradict and never confirm; the support test refuses them."""
    from heftkit.sim.objects import get_object

    obj = get_object("chair")
    p = probe_object(obj, ProbeConfig(n_contacts=30), seed=0, T_frame_object=obj.T_ee1_object())
    gp = GPIS(DETECT).fit(p.contacts_m, p.normals, free_m=p.free_m)
    planes = gp.symmetry_planes_
    assert planes.shape == (1, 4)
    assert abs(planes[0, 1]) > 0.999  # y: the chair's left-right plane in EE1's frame
    old = GPIS(GPISConfig(symmetry="detect", symmetry_max_contradicted=0.0))
    assert old.fit(p.contacts_m, p.normals, free_m=p.free_m).symmetry_planes_.shape[0] == 3


def test_detected_planes_are_the_accepted_candidates() -> None:
    """candidate_planes + plane_accepted (what a next-touch rule reads) agree with the fit."""
    from heftkit.shape._model.symmetry import candidate_planes, plane_accepted

    _, p = _probe(24, 40)
    gp = GPIS(DETECT).fit(p.contacts_m, p.normals, free_m=p.free_m)

    def predict(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pred = gp.predict(q, return_var=True)
        assert pred.var is not None
        return pred.mean, pred.var

    planes = candidate_planes(p.contacts_m, p.normals, predict, gp.in_domain, DETECT)
    assert len(planes) >= 3  # one per candidate normal, accepted or not
    for plane in planes:
        assert plane.normal.shape == (3,)
        assert 0.0 <= plane.outlier_fraction <= 1.0
        assert plane.confirmed >= 0 and plane.contradicted >= 0
    strict = replace(DETECT, symmetry_max_score=1e-9)
    assert not any(plane_accepted(pl, strict) for pl in planes)
    loose = replace(DETECT, symmetry_max_score=1e9, symmetry_max_outliers=1.0)
    loose = replace(loose, symmetry_max_contradicted=0.0)
    assert all(plane_accepted(pl, loose) for pl in planes)


def test_fallback_takes_the_best_plane_when_none_passes_the_tests() -> None:
    """A chair probed 15 times: its left-right plane (y = 0) fails the score test (session 8)
    but scores best of the candidates, so the fallback accepts it, and only it."""
    _, p = _probe(34, 15)
    off = GPIS(replace(DETECT, symmetry_fallback_score=0.0))
    assert off.fit(p.contacts_m, p.normals, free_m=p.free_m).symmetry_planes_.shape == (0, 4)
    planes = GPIS(DETECT).fit(p.contacts_m, p.normals, free_m=p.free_m).symmetry_planes_
    assert planes.shape == (1, 4)
    assert abs(planes[0, 1]) > 0.999 and abs(planes[0, 3]) < 0.01  # y = 0: the true plane
    # below the best candidate's score the fallback takes nothing
    strict = GPIS(replace(DETECT, symmetry_fallback_score=1.0))
    assert strict.fit(p.contacts_m, p.normals, free_m=p.free_m).symmetry_planes_.shape == (0, 4)


def test_fallback_takes_one_plane_only_when_on_and_nothing_passes() -> None:
    from heftkit.shape._model.symmetry import detect_planes

    x = np.array([[0.3, 0.0, 0.0], [-0.3, 0.05, 0.0], [0.0, 0.2, 0.1], [0.0, -0.2, -0.1]])
    n = np.array([[1.0, 0, 0], [-1.0, 0, 0], [0, 1.0, 0], [0, -1.0, 0]])

    def predict(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # mean 0 everywhere, tiny σ: every mirrored normal point (target ±ε) is an outlier
        return np.zeros(len(q)), np.full(len(q), 1e-12)

    def everywhere(q: np.ndarray) -> np.ndarray:
        return np.ones(len(q), dtype=bool)

    cfg = replace(DETECT, symmetry_max_score=1e-9)  # nothing passes the tests
    on = replace(cfg, symmetry_fallback_score=9.0, symmetry_fallback_max_outliers=1.0)
    assert len(detect_planes(x, n, predict, everywhere, on)) == 1
    # two thirds of every candidate's mirrored rows are outliers: more than half, so the
    # default outlier bound refuses the fallback
    half = replace(on, symmetry_fallback_max_outliers=0.5)
    assert detect_planes(x, n, predict, everywhere, half) == []
    assert detect_planes(x, n, predict, everywhere, replace(cfg, symmetry_fallback_score=0.0)) == []
    loose = replace(DETECT, symmetry_max_score=1e9, symmetry_max_outliers=1.0)
    loose = replace(loose, symmetry_max_contradicted=0.0)
    assert len(detect_planes(x, n, predict, everywhere, loose)) == 3  # no fallback needed


def test_negative_fallback_score_is_refused() -> None:
    with pytest.raises(ConfigError, match="symmetry_fallback_score"):
        GPISConfig(symmetry_fallback_score=-1.0)
    with pytest.raises(ConfigError, match="symmetry_fallback_max_outliers"):
        GPISConfig(symmetry_fallback_max_outliers=1.5)


def test_fit_keeps_its_scored_candidates_and_accepts_what_choose_planes_does() -> None:
    """symmetry_candidates_ (input frame) are the planes the fit chose from: with
    ``symmetry_acceptance="at_once"``, choose_planes on them gives the accepted planes;
    "none" keeps no candidates."""
    from heftkit.shape._model.symmetry import choose_planes

    _, p = _probe(34, 15)
    at_once = replace(DETECT, symmetry_acceptance="at_once")  # greedy may add planes
    gp = GPIS(at_once).fit(p.contacts_m, p.normals, free_m=p.free_m)
    cands = gp.symmetry_candidates_
    assert len(cands) >= 3
    chosen = choose_planes(cands, at_once)
    got = np.array([[*pl.normal, pl.offset_m] for pl in chosen]).reshape(-1, 4)
    np.testing.assert_allclose(got, gp.symmetry_planes_, atol=1e-12)
    # the chair's left-right plane y = 0 is a candidate in the input frame
    assert any(abs(pl.normal[1]) > 0.999 and abs(pl.offset_m) < 0.01 for pl in cands)
    plain = GPIS().fit(p.contacts_m, p.normals, free_m=p.free_m)
    assert plain.symmetry_candidates_ == []


def test_planes_are_scored_on_at_most_symmetry_score_max_contacts(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Scoring predicts 3 rows per contact per offset per candidate normal: with 120 touches
    and a cap of 40 every predict call holds at most 3 · 40 · (2 · steps + 1) rows, and the
    table still gets its two vertical planes."""
    from heftkit.shape._model import symmetry as sym

    _, p = _probe(24, 120)
    cfg = replace(DETECT, symmetry_score_max_contacts=40)
    sizes: list[int] = []
    real = sym.candidate_planes

    def counting(contacts, normals, predict, in_domain, c):  # type: ignore[no-untyped-def]
        def wrapped(q):  # type: ignore[no-untyped-def]
            sizes.append(len(q))
            return predict(q)

        return real(contacts, normals, wrapped, in_domain, c)

    monkeypatch.setattr("heftkit.shape._model.build.candidate_planes", counting)
    gp = GPIS(cfg).fit(p.contacts_m, p.normals, free_m=p.free_m)
    assert sizes and max(sizes) <= 3 * 40 * (2 * cfg.symmetry_offset_steps + 1)
    axes = sorted(int(np.argmax(np.abs(row[:3]))) for row in gp.symmetry_planes_)
    assert axes == [0, 1]
    with pytest.raises(ConfigError, match="symmetry_score_max_contacts"):
        GPISConfig(symmetry_score_max_contacts=0)
