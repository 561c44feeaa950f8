"""One plan as a scene: PLAN.json's support, or the view's own plan with its particles, and
the statics of the wrenches."""

from __future__ import annotations

import numpy as np
import pytest

from heftkit.estimation import PayloadEstimate
from heftkit.io._contacts import ContactSet
from heftkit.view.single import plan_scene
from surfaces import sample_surface

G = np.array([0.0, 0.0, -9.81])


def _inputs() -> tuple[ContactSet, PayloadEstimate]:
    pts = sample_surface("box", 40, seed=3)
    # the box in EE1: the hand holds it, so shift it to put a touch at the origin
    shift = pts.points_m[0]
    contacts = ContactSet(pts.points_m - shift, pts.normals, np.zeros((0, 3)))
    com = -shift
    est = PayloadEstimate(
        mass_kg=12.0, mass_std_kg=0.1, com_m=com, com_cov_m2=np.eye(3) * 1e-5,
        force_bias_n=np.zeros(3), torque_bias_nm=np.zeros(3), n_samples=100, n_used=100,
        n_rejected=0, warnings=(), gravity_mps2=9.81,
    )  # fmt: skip
    return contacts, est


def test_plan_json_support_and_statics() -> None:
    contacts, est = _inputs()
    p, f = np.array([0.1, 0.0, -0.2]), np.array([0.0, 0.0, 40.0])
    plan = {"support_point_m": p.tolist(), "support_force_n": f.tolist(), "decision": "grasp",
            "confidence": 0.9}  # fmt: skip
    s = plan_scene(contacts, est, plan, G)
    np.testing.assert_allclose(s.support_point_m, p)
    np.testing.assert_allclose(s.f1_n, est.mass_kg * G + f)  # EE1 carries the rest
    np.testing.assert_allclose(s.tau1_nm, np.cross(est.com_m, est.mass_kg * G) + np.cross(p, f))
    assert np.linalg.norm(s.f2_n) == pytest.approx(40.0)
    np.testing.assert_allclose(s.ee2_position_m, p)
    assert s.particles_m is None and any("not in PLAN.json" in n for n in s.notes)


def test_a_probing_plan_shows_its_candidate_and_says_so() -> None:
    contacts, est = _inputs()
    plan = {"support_point_m": None, "support_force_n": None, "decision": "probe_shape",
            "candidate_point_m": [0.2, 0, 0], "candidate_force_n": [0, 0, 10.0]}  # fmt: skip
    s = plan_scene(contacts, est, plan)
    np.testing.assert_allclose(s.support_point_m, [0.2, 0, 0])
    assert any("candidate, not committed (probe_shape)" in n for n in s.notes)
    assert s.f1_n is None  # no gravity: no statics


@pytest.mark.slow
def test_planning_here_shows_particles_coloured_by_score() -> None:
    contacts, est = _inputs()
    s = plan_scene(contacts, est, None, G)
    assert s.particles_m is not None and s.particle_scores is not None
    assert len(s.particles_m) == len(s.particle_scores) > 10
    assert np.all((s.particle_scores >= 0) & (s.particle_scores <= 1))
    assert s.support_point_m is not None


def test_no_plan_and_no_gravity_says_what_to_give() -> None:
    contacts, est = _inputs()
    s = plan_scene(contacts, est)
    assert s.support_point_m is None and any("--plan PLAN.json" in n for n in s.notes)
