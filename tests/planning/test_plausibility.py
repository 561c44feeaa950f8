"""Review findings (issue 9 §5): implausible payloads, gravity and frames are refused by name."""

from __future__ import annotations

import numpy as np
import pytest
from planning_helpers import SphereSurface, make_estimate
from scipy.spatial.transform import Rotation

from heftkit.errors import PlausibilityError
from heftkit.planning import ForceConfig, HandLimits, PlannerConfig, SupportPlanner, Workspace
from heftkit.planning._plausibility import check_grasp_on_surface
from heftkit.shape import GPIS, GPISConfig
from heftkit.sim.objects import SpherePart, get_object
from heftkit.sim.probe import ProbeConfig, probe_object
from heftkit.spatial import Transform
from surfaces import sphere_contacts

G = np.array([0.0, 0.0, -9.80665])
CENTER = np.array([0.0, 0.0, 0.3])
RADIUS = 0.25


BALL = SpherePart(tuple(CENTER), RADIUS)


def _sphere_contacts(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    pts = sphere_contacts(BALL, n, seed)
    return pts.points_m, pts.normals


def _plan(mass_kg: float, gravity: np.ndarray = G, config: PlannerConfig | None = None):  # type: ignore[no-untyped-def]
    seeds, normals = _sphere_contacts(40, 2)
    surface = SphereSurface(CENTER, RADIUS, seeds, domain_radius=0.6)
    return SupportPlanner(config or PlannerConfig(n_particles=2000)).plan(
        make_estimate(mass_kg=mass_kg, com_m=CENTER, mass_std_kg=0.01 * mass_kg),
        surface,
        gravity,
        Workspace(CENTER - 0.4, CENTER + 0.4),
        seeds_m=seeds,
        seed_normals=normals,
    )


@pytest.mark.parametrize("mass_kg", [200.0, 1e12])
def test_a_payload_beyond_ee1s_limits_is_refused(mass_kg: float) -> None:
    # Phase A planned a grasp with a 1,093 N push for 200 kg, and one for 10¹² kg.
    with pytest.raises(PlausibilityError, match="beyond its limits"):
        _plan(mass_kg)


def test_ee2s_push_stays_within_its_force_limit() -> None:
    limits = ForceConfig(ee2=HandLimits(max_force_n=20.0, max_torque_nm=10.0))
    plan = _plan(10.0, config=PlannerConfig(n_particles=2000, force=limits))
    assert np.linalg.norm(plan.candidate_force_n) <= 20.0 + 1e-9
    assert plan.predicted_wrench_norm_ee2 <= 20.0 + 1e-9


def test_gravity_unlike_the_estimates_is_refused_unless_overridden() -> None:
    # Phase A scaled every force by 1/9.81 for --gravity=0,0,-1 without a word.
    with pytest.raises(PlausibilityError, match="estimate's gravity"):
        _plan(10.0, np.array([0.0, 0.0, -1.0]))
    loose = PlannerConfig(n_particles=2000, gravity_rel_tolerance=0.95)
    plan = _plan(10.0, np.array([0.0, 0.0, -1.0]), loose)
    assert plan.initial_wrench_norm_ee1 > 0


@pytest.mark.parametrize(
    ("center", "radius"),
    [
        (np.array([1.5, 0.0, 0.3]), 0.25),  # EE1's origin outside the model's domain
        (np.array([0.0, 0.0, 0.5]), 0.1),  # inside the domain, 0.4 m off the surface
    ],
)
def test_contacts_that_do_not_pass_near_the_grasp_are_refused(
    center: np.ndarray, radius: float
) -> None:
    # Contacts in the wrong frame: phase A answered grasp at confidence 0.98.
    rng = np.random.default_rng(3)
    d = rng.normal(size=(40, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    seeds = center + radius * d
    surface = SphereSurface(center, radius, seeds, domain_radius=0.6)
    with pytest.raises(PlausibilityError, match="EE1 frame"):
        SupportPlanner(PlannerConfig(n_particles=2000)).plan(
            make_estimate(mass_kg=5.0, com_m=center),
            surface,
            G,
            Workspace(center - 0.4, center + 0.4),
            seeds_m=seeds,
            seed_normals=d,
        )


@pytest.mark.parametrize(("name", "seed"), [("pallet", 2), ("hand_truck", 1)])
def test_sparse_contacts_in_the_ee1_frame_are_not_refused(name: str, seed: int) -> None:
    # bench_planning's default-norm rerun (16 Dec) stopped on a correct input: 10 random
    # contacts, none within 15 cm of the hand, and the GPIS mean extrapolated to 0.17–0.29 m
    # at EE1's origin, beyond the old 0.15 m limit. The check is for far-off frames only.
    obj = get_object(name)
    align = Rotation.align_vectors([-obj.grasp_normal], [[0.0, 0.0, 1.0]])[0]
    T_ee1_object = Transform(align, obj.grasp_point_m).inverse()
    probe = probe_object(obj, ProbeConfig(n_contacts=10), seed=seed, T_frame_object=T_ee1_object)
    gp = GPIS(GPISConfig()).fit(probe.contacts_m, probe.normals, free_m=probe.free_m)
    mu0 = float(np.asarray(gp.predict(np.zeros((1, 3)), return_var=False).mean)[0])
    assert 0.15 < mu0 < PlannerConfig().decision.max_grasp_offset_m
    check_grasp_on_surface(gp, PlannerConfig().decision.max_grasp_offset_m)
    with pytest.raises(PlausibilityError, match="touch nearer the grasp"):
        check_grasp_on_surface(gp, 0.15)
