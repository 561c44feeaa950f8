"""The planner end to end: an analytic sphere (a GPIS stand-in) and the real GPIS on a box."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from planning_helpers import SphereSurface, make_estimate

from heftkit.errors import InsufficientDataError, InvalidValueError
from heftkit.planning import (
    ForceConfig,
    HandLimits,
    PlannerConfig,
    RefinementConfig,
    SupportPlanner,
    UncertaintyConfig,
    Workspace,
)
from heftkit.planning._statics import (
    gravity_wrench,
    remainder_wrench_ee1,
    support_wrench,
    wrench_norms,
)
from heftkit.planning._support import choose_support_forces
from heftkit.planning._uncertainty import payload_hypotheses
from heftkit.sim.objects import SpherePart
from surfaces import sphere_contacts

G = np.array([0.0, 0.0, -9.81])
CENTER = np.array([0.0, 0.0, 0.3])  # a 0.25 m ball held at its top-left; COM at its centre
RADIUS = 0.25


BALL = SpherePart(tuple(CENTER), RADIUS)


def _sphere_points(n: int, seed: int) -> np.ndarray:
    return sphere_contacts(BALL, n, seed).points_m


def _oracle(est_mass: float, com: np.ndarray) -> float:
    pts = _sphere_points(20000, 99)
    n_in = (CENTER - pts) / RADIUS
    hyp = payload_hypotheses(
        make_estimate(mass_kg=est_mass, com_m=com), UncertaintyConfig(mode="none")
    )
    out = choose_support_forces(pts, n_in, hyp, G)
    return float(np.min(np.maximum(out.norm_ee1, out.norm_ee2)))


def _planner(**kw: object) -> SupportPlanner:
    return SupportPlanner(replace(PlannerConfig(n_particles=4000), **kw))  # type: ignore[arg-type]


@pytest.fixture
def surface() -> SphereSurface:
    # The whole sphere is "known" (dense known points): variance ~0 on it.
    return SphereSurface(CENTER, RADIUS, _sphere_points(3000, 1), var_scale=1.0, domain_radius=0.6)


def test_plan_on_a_known_sphere_is_near_the_oracle(surface: SphereSurface) -> None:
    est = make_estimate(mass_kg=10.0, com_m=CENTER)
    ws = Workspace(CENTER - 0.4, CENTER + 0.4)
    plan = _planner().plan(est, surface, G, ws)
    # No probed contact: the best support is a candidate, not a place EE2 may push yet.
    assert plan.decision != "grasp" and plan.support_point_m is None
    x, f = plan.candidate_point_m, plan.candidate_force_n
    assert abs(np.linalg.norm(x - CENTER) - RADIUS) < 0.005
    np.testing.assert_allclose(
        plan.candidate_normal, (x - CENTER) / np.linalg.norm(x - CENTER), atol=0.02
    )
    oracle = _oracle(10.0, CENTER)
    initial = plan.initial_wrench_norm_ee1
    larger = max(plan.predicted_wrench_norm_ee1, plan.predicted_wrench_norm_ee2)
    assert larger / initial <= oracle / initial + 0.03
    # The predicted norms are the true statics of the planned push (up to posterior spread).
    n1 = wrench_norms(
        remainder_wrench_ee1(gravity_wrench(10.0, CENTER, G), support_wrench(x[None], f[None])),
        plan.norm_length_m,
    )[0]
    assert plan.predicted_wrench_norm_ee1 == pytest.approx(n1, rel=0.02)
    assert plan.decision == "probe_shape" and plan.next_probe is not None
    assert "probed contact" in plan.decision_reason
    assert plan.n_evaluated == pytest.approx(4000, rel=0.01)


def test_dynamic_set_beats_fixed_set_at_equal_budget(surface: SphereSurface) -> None:
    est = make_estimate(mass_kg=10.0, com_m=CENTER)
    ws = Workspace(CENTER - 0.4, CENTER + 0.4)
    oracle = _oracle(10.0, CENTER)
    gaps = {}
    for mode in ("none", "cross_entropy"):
        values = []
        for seed in range(3):
            planner = _planner(n_particles=1500, seed=seed, refinement=RefinementConfig(mode=mode))  # type: ignore[arg-type]
            surface.calls = 0
            plan = planner.plan(est, surface, G, ws)
            assert surface.calls <= 1500 + 16  # same surface-evaluation budget (+ rounding)
            values.append(max(plan.predicted_wrench_norm_ee1, plan.predicted_wrench_norm_ee2))
        gaps[mode] = (np.mean(values) - oracle) / plan.initial_wrench_norm_ee1
    assert gaps["cross_entropy"] < gaps["none"]
    assert gaps["cross_entropy"] < 0.02


def test_unknown_shape_asks_for_a_shape_probe() -> None:
    # Only the top of the ball is known: the good supports underneath are uncertain.
    top = _sphere_points(4000, 2)
    top = top[top[:, 2] > CENTER[2] + 0.2]
    model = SphereSurface(CENTER, RADIUS, top, var_scale=1.0, domain_radius=0.6)
    est = make_estimate(mass_kg=10.0, com_m=CENTER)
    plan = _planner().plan(est, model, G, Workspace(CENTER - 0.4, CENTER + 0.4))
    assert plan.decision == "probe_shape"
    probe = plan.next_probe
    assert probe is not None and probe.kind == "shape"
    # The probe targets the (mean) surface, below the known cap, pushing inwards.
    assert abs(np.linalg.norm(probe.point_m - CENTER) - RADIUS) < 0.012
    assert probe.point_m[2] < CENTER[2] + 0.2
    np.testing.assert_allclose(np.linalg.norm(probe.direction), 1.0)
    assert np.dot(probe.direction, CENTER - probe.point_m) > 0.9 * RADIUS


def test_uncertain_com_asks_for_a_com_probe(surface: SphereSurface) -> None:
    est = make_estimate(mass_kg=10.0, com_m=CENTER, com_std_m=0.2)
    plan = _planner().plan(est, surface, G, Workspace(CENTER - 0.4, CENTER + 0.4))
    assert plan.decision == "probe_com"
    assert plan.next_probe is not None and plan.next_probe.kind == "com"


def test_force_models_differ_as_documented(surface: SphereSurface) -> None:
    est = make_estimate(mass_kg=10.0, com_m=CENTER)
    ws = Workspace(CENTER - 0.4, CENTER + 0.4)
    half = _planner(force=ForceConfig(model="half_weight")).plan(est, surface, G, ws)
    np.testing.assert_allclose(half.candidate_force_n, [0.0, 0.0, 0.5 * 10.0 * 9.81], atol=1e-9)
    free = _planner(force=ForceConfig(model="internal_free")).plan(est, surface, G, ws)
    # The push is along the inward normal in every model but the paper's.
    assert np.dot(free.candidate_force_n, -free.candidate_normal) == pytest.approx(
        np.linalg.norm(free.candidate_force_n), rel=1e-9
    )


def test_json_contract(surface: SphereSurface) -> None:
    plan = _planner().plan(
        make_estimate(com_m=CENTER), surface, G, Workspace(CENTER - 0.4, CENTER + 0.4)
    )
    d = plan.to_json_dict()
    assert list(d)[:13] == [
        "support_point_m",
        "support_normal",
        "support_force_n",
        "candidate_point_m",
        "candidate_normal",
        "candidate_force_n",
        "initial_wrench_norm_ee1",
        "predicted_wrench_norm_ee1",
        "predicted_wrench_norm_ee2",
        "confidence",
        "decision",
        "decision_reason",
        "next_probe",
    ]
    # Without probed contacts nothing is measured surface: no support point, a candidate.
    assert d["decision"] != "grasp"
    assert d["support_point_m"] is None and d["support_force_n"] is None
    assert d["support_normal"] is None and d["decision_reason"]
    assert all(np.isfinite(v) for v in d["candidate_point_m"] + d["candidate_force_n"])


def test_bad_inputs(surface: SphereSurface) -> None:
    ws = Workspace(CENTER - 0.4, CENTER + 0.4)
    with pytest.raises(InvalidValueError):
        _planner().plan(make_estimate(), surface, [0.0, 0.0, 0.0], ws)
    with pytest.raises(InvalidValueError):
        _planner().plan(make_estimate(mass_kg=-1.0), surface, G, ws)
    with pytest.raises(InsufficientDataError):
        _planner().plan(make_estimate(), surface, G, Workspace(CENTER + 5.0, CENTER + 6.0))


def test_real_gpis_on_a_probed_box() -> None:
    from heftkit.shape import GPIS, GPISConfig
    from heftkit.sim.objects import get_object
    from heftkit.sim.probe import ProbeConfig, probe_object
    from heftkit.spatial import Transform

    obj = get_object("box")
    T = Transform(translation_m=-obj.grasp_point_m)  # EE1 at the grasp, axes as the object's
    probe = probe_object(obj, ProbeConfig(n_contacts=30), seed=4, T_frame_object=T)
    gp = GPIS(GPISConfig()).fit(probe.contacts_m, probe.normals, free_m=probe.free_m)
    com = T.apply(obj.com_m)
    est = make_estimate(mass_kg=obj.mass_kg, com_m=com)
    ws = Workspace.around(probe.contacts_m, 0.25)
    plan = SupportPlanner().plan(
        est, gp, G, ws, seeds_m=probe.contacts_m, seed_normals=probe.normals
    )
    assert plan.domain_fraction < 1.0  # the GPIS ball is smaller than the default box
    x = plan.support_point_m
    # On the true box surface (within 2 cm), underneath (outward normal down), and the
    # load shared: EE1 keeps well under 70 % of its initial norm.
    half = np.array([0.3, 0.2, 0.15])
    local = x - T.apply(np.zeros(3)) - np.array([0.0, 0.0, 0.15])
    outside = np.maximum(np.abs(local) - half, 0.0)
    assert np.linalg.norm(outside) < 0.02 and np.min(np.abs(np.abs(local) - half)) < 0.02
    assert plan.support_normal[2] < -0.9
    assert plan.predicted_wrench_norm_ee1 < 0.7 * plan.initial_wrench_norm_ee1
    assert plan.decision == "grasp"


def test_step_resamples_the_fixed_set(surface: SphereSurface) -> None:
    from heftkit.planning._surface import evaluate_surface

    est = make_estimate(mass_kg=10.0, com_m=CENTER)
    rng = np.random.default_rng(5)
    pts = CENTER + rng.uniform(-0.4, 0.4, (2000, 3))
    planner = _planner()
    hyp = payload_hypotheses(est, planner.config.uncertainty)
    _, h, idx = planner.step(pts, evaluate_surface(surface, pts), hyp, est, G, rng)
    assert idx.shape == (2000,)
    assert np.all((h.combined >= 0) & (h.combined <= 1))
    # Multiplicity in proportion to the combined heuristic (floor/ceil of M·w) ...
    counts = np.bincount(idx, minlength=2000)
    expected = 2000 * h.combined / h.combined.sum()
    assert np.all(np.abs(counts - expected) < 1.0 + 1e-9)
    # ... so the resampled set is better on every heuristic that varies. (With the paper's
    # sum of heuristics the concentration is mild: h_we and h_m keep off-surface particles.)
    assert h.shape[idx].mean() > h.shape.mean()
    assert h.combined[idx].mean() > h.combined.mean()


def test_a_best_particle_next_to_a_probed_contact_is_answered_by_the_contact(
    surface: SphereSurface,
) -> None:
    seeds = _sphere_points(60, 5)
    normals = (seeds - CENTER) / RADIUS
    ws = Workspace(CENTER - 0.4, CENTER + 0.4)
    far = _planner(seed_snap_m=0.2).plan(
        make_estimate(com_m=CENTER), surface, G, ws, seeds_m=seeds, seed_normals=normals
    )
    # Every particle is within 0.2 m of some seed: the answer is a measured contact exactly.
    assert np.min(np.linalg.norm(seeds - far.candidate_point_m, axis=1)) == 0.0
    i = int(np.argmin(np.linalg.norm(seeds - far.candidate_point_m, axis=1)))
    np.testing.assert_allclose(far.candidate_normal, normals[i], atol=1e-12)
    off = _planner(seed_snap_m=0.0).plan(
        make_estimate(com_m=CENTER), surface, G, ws, seeds_m=seeds, seed_normals=normals
    )
    # Without the snap the best particle lies off the contacts, yet the plan's candidate is
    # still a measured contact (EE2 commits only to measured surface).
    assert np.min(np.linalg.norm(seeds - off.candidate_point_m, axis=1)) == 0.0


# Review findings (issue 9 §5): each fails on the phase-A planner.


def test_a_probe_plan_reports_a_candidate_not_a_support(surface: SphereSurface) -> None:
    # Phase A filled support_point_m (documented as where EE2 touches) for probe decisions.
    est = make_estimate(mass_kg=10.0, com_m=CENTER, com_std_m=0.2)
    seeds = _sphere_points(40, 7)
    plan = _planner().plan(
        est,
        surface,
        G,
        Workspace(CENTER - 0.4, CENTER + 0.4),
        seeds_m=seeds,
        seed_normals=(seeds - CENTER) / RADIUS,
    )
    assert plan.decision == "probe_com"
    d = plan.to_json_dict()
    assert d["support_point_m"] is None and d["support_force_n"] is None
    assert len(d["candidate_point_m"]) == 3 and "COM/weight" in d["decision_reason"]


def test_ee2_commits_only_to_a_probed_contact() -> None:
    # Contacts on the sides of a ball held at its top: the best support (underneath) is far
    # from every touch. Phase A reported that unmeasured particle as the support.
    dirs = np.array([[1, 0, 0.2], [-1, 0, 0.2], [0, 1, 0.2], [0, -1, 0.2], [1, 1, 0.5]], float)
    normals = dirs / np.linalg.norm(dirs, axis=1, keepdims=True)
    seeds = CENTER + RADIUS * normals
    surface = SphereSurface(CENTER, RADIUS, seeds, var_scale=1e-4, domain_radius=0.6)
    planner = _planner()
    plan = planner.plan(
        make_estimate(com_m=CENTER),
        surface,
        G,
        Workspace(CENTER - 0.4, CENTER + 0.4),
        seeds_m=seeds,
        seed_normals=normals,
    )
    assert planner.pool_ is not None and planner.heuristics_ is not None
    assert np.min(np.linalg.norm(seeds - planner.pool_.points_m[int(np.argmax(planner.heuristics_.combined))], axis=1)) > 0.05  # fmt: skip
    reported = plan.support_point_m if plan.support_point_m is not None else plan.candidate_point_m
    assert np.min(np.linalg.norm(seeds - reported, axis=1)) <= planner.config.seed_snap_m
    assert plan.confirm_touch is not None  # the better off-contact support is to be touched


def test_weight_confidence_is_scale_free(surface: SphereSurface) -> None:
    # Phase A: 200 kg ± 1 % asked for a COM probe, 0.1 kg ± 50 % grasped.
    strong = ForceConfig(ee1=HandLimits(1e5, 1e5), ee2=HandLimits(1e5, 1e5))
    planner = _planner(force=strong)
    ws = Workspace(CENTER - 0.4, CENTER + 0.4)
    h = [
        planner.plan(make_estimate(mass_kg=m, com_m=CENTER, mass_std_kg=0.01 * m), surface, G, ws)
        for m in (2.0, 200.0)
    ]
    assert h[0].h_mass == pytest.approx(h[1].h_mass, rel=1e-12)
    light = planner.plan(make_estimate(mass_kg=0.1, com_m=CENTER, mass_std_kg=0.05), surface, G, ws)
    assert light.h_mass < 0.55 and light.decision == "probe_com"


def test_the_default_norm_weighs_torque_by_ee1s_limits(surface: SphereSurface) -> None:
    # The paper's ‖f‖ + ‖τ‖ adds N and N·m: the default divides τ by EE1's T_max/F_max, so a
    # plan leaves EE1 a smaller share of its torque than the paper's norm does.
    com = CENTER + np.array([0.15, 0.0, 0.0])  # a lever about EE1's origin
    est = make_estimate(mass_kg=10.0, com_m=com)
    ws = Workspace(CENTER - 0.4, CENTER + 0.4)
    w_g = gravity_wrench(10.0, com, G)
    share = {}
    for norm in ("paper", "limits"):
        plan = _planner(force=ForceConfig(wrench_norm=norm)).plan(est, surface, G, ws)
        x, f = plan.candidate_point_m, plan.candidate_force_n
        rest = remainder_wrench_ee1(w_g, support_wrench(x[None], f[None]))[0]
        share[norm] = np.linalg.norm(rest[3:]) / np.linalg.norm(w_g[3:])
        length = plan.norm_length_m
        assert length == pytest.approx(1.0 if norm == "paper" else 120.0 / 400.0)
    assert share["limits"] < share["paper"]
