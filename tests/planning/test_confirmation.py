"""Confirming-touch candidates: curvature hypotheses and the proposal rule."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from planning_helpers import SphereSurface, make_estimate

from heftkit.errors import ConfigError
from heftkit.planning import ConfirmationConfig, PlannerConfig, SupportPlanner, Workspace
from heftkit.planning._confirmation import curvature_candidates
from heftkit.sim.objects import SpherePart
from surfaces import sphere_points

G = np.array([0.0, 0.0, -9.81])
CENTER = np.array([0.0, 0.0, 0.3])
RADIUS = 0.25


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


@settings(max_examples=30, deadline=None)
@given(
    st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(lambda v: np.linalg.norm(v) > 0.1),
    st.floats(0.002, 0.05),
)
def test_curvature_candidates_tilt_and_step_as_documented(normal: list[float], r: float) -> None:
    n = _unit(np.asarray(normal))
    cfg = ConfirmationConfig(local_radius_m=r, local_tilts_deg=(10.0, 40.0), local_azimuths=6)
    p0 = np.array([0.1, -0.2, 0.3])
    pts, nrm = curvature_candidates(p0[None], n[None], cfg)
    assert pts.shape == nrm.shape == (2 * 6, 3)
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0, atol=1e-12)
    tilt = np.degrees(np.arccos(np.clip(nrm @ n, -1, 1)))
    np.testing.assert_allclose(np.sort(np.unique(np.round(tilt, 6))), [10.0, 40.0], atol=1e-6)
    step = pts - p0
    # Steps are tangent to the contact, along the side the normal tilts to, and scale with
    # sin(tilt)/sin(max tilt).
    np.testing.assert_allclose(step @ n, 0.0, atol=1e-12)
    expected = r * np.sin(np.radians(tilt)) / np.sin(np.radians(40.0))
    np.testing.assert_allclose(np.linalg.norm(step, axis=1), expected, rtol=1e-9)
    assert np.all(np.einsum("ij,ij->i", step, nrm - (nrm @ n)[:, None] * n) > 0)


def test_config_rejects_bad_tilts() -> None:
    with pytest.raises(ConfigError, match="local_tilts_deg"):
        ConfirmationConfig(local_tilts_deg=(0.0, 30.0))
    with pytest.raises(ConfigError, match="local_tilts_deg"):
        ConfirmationConfig(local_tilts_deg=())
    with pytest.raises(ConfigError, match="max_touches"):
        ConfirmationConfig(max_touches=-1)


def _sphere_contacts(directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    pts = sphere_points(SpherePart(tuple(CENTER), RADIUS), directions)
    return pts.points_m, pts.normals


def _plan(seeds: np.ndarray, normals: np.ndarray, **confirm: object):  # type: ignore[no-untyped-def]
    surface = SphereSurface(CENTER, RADIUS, seeds, var_scale=1.0, domain_radius=0.6)
    cfg = PlannerConfig(
        n_particles=3000,
        confirmation=replace(ConfirmationConfig(), **confirm),  # type: ignore[arg-type]
    )
    ws = Workspace(CENTER - 0.4, CENTER + 0.4)
    est = make_estimate(com_m=CENTER)
    return SupportPlanner(cfg).plan(est, surface, G, ws, seeds_m=seeds, seed_normals=normals)


def test_poor_contacts_ask_for_a_confirming_touch_that_beats_them() -> None:
    # Contacts only on the sides of a ball held at its top: the best support (underneath,
    # pushing up) is far from every touch, so the planner asks to confirm one there.
    dirs = np.array([[1, 0, 0.2], [-1, 0, 0.2], [0, 1, 0.2], [0, -1, 0.2], [1, 1, 0.5]], float)
    seeds, normals = _sphere_contacts(dirs)
    plan = _plan(seeds, normals)
    t = plan.confirm_touch
    assert t is not None
    assert (
        t.predicted_larger_norm < t.best_contact_larger_norm - 0.01 * plan.initial_wrench_norm_ee1
    )
    np.testing.assert_allclose(np.linalg.norm(t.direction), 1.0)
    np.testing.assert_allclose(t.force_n / np.linalg.norm(t.force_n), t.direction, atol=1e-12)
    assert t.point_m[2] < CENTER[2]  # below the centre: a support from underneath
    assert t.direction[2] > 0.5  # pushing up
    np.testing.assert_allclose(t.start_m(0.05), t.point_m - 0.05 * t.direction)
    d = plan.to_json_dict()["confirm_touch"]
    assert d["source"] == t.source and d["point_m"] == t.point_m.tolist()
    # The same target is not proposed again once touched.
    again = _plan(seeds, normals, exclusion_radius_m=0.05)
    excluded = SupportPlanner(
        PlannerConfig(n_particles=3000, confirmation=ConfirmationConfig(exclusion_radius_m=0.05))
    ).plan(
        make_estimate(com_m=CENTER),
        SphereSurface(CENTER, RADIUS, seeds, var_scale=1.0, domain_radius=0.6),
        G,
        Workspace(CENTER - 0.4, CENTER + 0.4),
        seeds_m=seeds,
        seed_normals=normals,
        excluded_m=again.confirm_touch.point_m[None],  # type: ignore[union-attr]
    )
    if excluded.confirm_touch is not None:
        gap = np.linalg.norm(excluded.confirm_touch.point_m - again.confirm_touch.point_m)  # type: ignore[union-attr]
        assert gap > 0.05


def test_a_contact_at_the_best_support_needs_no_confirmation() -> None:
    # A touch right underneath the COM: nothing off the contacts beats it by the margin.
    dirs = np.array([[0, 0, -1], [1, 0, 0.2], [-1, 0, 0.2], [0, 1, 0.2], [0, -1, 0.2]], float)
    seeds, normals = _sphere_contacts(dirs)
    assert _plan(seeds, normals, margin=0.05).confirm_touch is None


def test_without_seed_normals_no_touch_is_proposed() -> None:
    dirs = np.array([[1, 0, 0.2], [-1, 0, 0.2], [0, 1, 0.2], [0, -1, 0.2]], float)
    seeds, _ = _sphere_contacts(dirs)
    surface = SphereSurface(CENTER, RADIUS, seeds, var_scale=1.0, domain_radius=0.6)
    plan = SupportPlanner(PlannerConfig(n_particles=2000)).plan(
        make_estimate(com_m=CENTER),
        surface,
        G,
        Workspace(CENTER - 0.4, CENTER + 0.4),
        seeds_m=seeds,
    )
    assert plan.confirm_touch is None
