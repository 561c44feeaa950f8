"""PLAN.json for a robot: one action, EE2's SE(3) target, EE1's predicted wrench, what it was planned under."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from planning_helpers import SphereSurface, make_estimate

from heftkit.planning import PlannerConfig, SupportPlanner, Workspace
from heftkit.planning._confirmation import ConfirmingTouch
from heftkit.planning._result import ACTIONS, ee2_orientation_wxyz, touch_target_json
from heftkit.planning._statics import gravity_wrench, remainder_wrench_ee1, support_wrench
from heftkit.sim.objects import SpherePart
from heftkit.spatial import rotation_from_quat_wxyz
from surfaces import sphere_contacts

G = np.array([0.0, 0.0, -9.81])
CENTER = np.array([0.0, 0.0, 0.3])
RADIUS = 0.25


@pytest.fixture(scope="module")
def grasp_plan():
    pts = sphere_contacts(SpherePart(tuple(CENTER), RADIUS), 3000, 1).points_m
    surface = SphereSurface(CENTER, RADIUS, pts, var_scale=1.0, domain_radius=0.6)
    seeds = sphere_contacts(SpherePart(tuple(CENTER), RADIUS), 40, 3)
    plan = SupportPlanner(PlannerConfig(n_particles=2000)).plan(
        make_estimate(mass_kg=10.0, com_m=CENTER),
        surface,
        G,
        Workspace(CENTER - 0.4, CENTER + 0.4),
        seeds_m=seeds.points_m,
        seed_normals=seeds.normals,
    )
    # The result's JSON is under test, not the decision: take the candidate as the grasp.
    return replace(
        plan,
        decision="grasp",
        support_point_m=plan.candidate_point_m,
        support_normal=plan.candidate_normal,
        support_force_n=plan.candidate_force_n,
        confirm_touch=None,
    )


def test_grasp_plan_names_ee2_target_and_ee1_wrench(grasp_plan) -> None:
    d = grasp_plan.to_json_dict()
    assert d["action"]["name"] == "grasp" and d["action"]["type"] == "grasp"
    target = d["ee2_target"]
    assert target == d["action"]["ee2_target"] and target["frame_id"] == "EE1"
    x, f = grasp_plan.support_point_m, grasp_plan.support_force_n
    np.testing.assert_allclose(target["position_m"], x)
    approach = np.array(target["approach"])
    np.testing.assert_allclose(approach, -grasp_plan.support_normal, atol=1e-12)
    # EE2's z axis is the approach; the quaternion is (w, x, y, z), w >= 0.
    q = np.array(target["quat_wxyz"])
    assert q[0] >= 0 and np.linalg.norm(q) == pytest.approx(1.0)
    np.testing.assert_allclose(rotation_from_quat_wxyz(q).as_matrix()[:, 2], approach, atol=1e-9)
    # The push: positive into the object, the support force's size.
    assert target["push_force_n"] == pytest.approx(np.linalg.norm(f)) and target["push_force_n"] > 0
    np.testing.assert_allclose(
        target["approach_start_m"], x - target["standoff_m"] * approach, atol=1e-12
    )
    # EE1's reading after = −(EE1's remainder), LOG.csv's convention.
    w_g = gravity_wrench(10.0, CENTER, G)
    w_r = remainder_wrench_ee1(w_g, support_wrench(x[None], f[None]))[0]
    after = d["ee1_wrench_after"]
    np.testing.assert_allclose(after["force_n"] + after["torque_nm"], -w_r, atol=1e-9)
    np.testing.assert_allclose(
        d["ee1_wrench_before"]["force_n"] + d["ee1_wrench_before"]["torque_nm"], w_g
    )
    assert d["planned_under"]["gravity_ee1_mps2"] == G.tolist()
    assert d["planned_under"]["mass_kg"] == 10.0 and d["frame_id"] == "EE1"


def test_a_pending_confirming_touch_is_the_one_action(grasp_plan) -> None:
    touch = ConfirmingTouch(
        point_m=np.array([0.0, 0.0, 0.05]),
        direction=np.array([0.0, 0.0, 1.0]),
        force_n=np.array([0.0, 0.0, 40.0]),
        predicted_larger_norm=30.0,
        best_contact_larger_norm=35.0,
        source="particle",
    )
    plan = replace(grasp_plan, confirm_touch=touch)
    d = plan.to_json_dict()
    assert plan.action == "confirm_touch" and d["action"]["name"] == "confirm_touch"
    assert d["ee2_target"] is None and d["ee1_wrench_after"] is None  # no grasp pending
    assert d["action"] == {"name": "confirm_touch", **touch_target_json(
        "confirm", touch.point_m, touch.direction, plan.standoff_m, d["action"]["reason"])}  # fmt: skip
    np.testing.assert_allclose(d["action"]["start_m"], [0.0, 0.0, 0.0])


def test_every_action_is_one_of_the_documented(grasp_plan) -> None:
    assert grasp_plan.action in ACTIONS
    for decision in ("probe_com", "probe_shape"):
        assert replace(grasp_plan, decision=decision).action == decision


@settings(max_examples=100, deadline=None)
@given(
    st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(lambda v: np.linalg.norm(v) > 1e-3)
)
def test_ee2_orientation_puts_z_on_the_approach(v: list[float]) -> None:
    a = np.array(v) / np.linalg.norm(v)
    q = ee2_orientation_wxyz(a)
    assert q[0] >= 0 and np.linalg.norm(q) == pytest.approx(1.0)
    R = rotation_from_quat_wxyz(q).as_matrix()
    np.testing.assert_allclose(R[:, 2], a, atol=1e-9)
    assert np.linalg.det(R) == pytest.approx(1.0)
