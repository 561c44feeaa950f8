"""The object catalogue: closed solids with the documented masses, COM and grasps."""

from __future__ import annotations

import numpy as np
import pytest

from heftkit.errors import ConfigError
from heftkit.sim.objects import (
    BoxPart,
    CylinderPart,
    SpherePart,
    catalogue,
    get_object,
    object_names,
)

PAPER_MASSES_KG = {
    "chair": 25.0,
    "hand_truck": 14.6,
    "pallet": 14.2,
    "stanchion": 7.6,
    "truss": 17.2,
}


def test_catalogue_has_the_required_shapes() -> None:
    names = set(object_names())
    required = {"box", "cylinder", "sphere", "stool", "chair", "l_bracket"} | set(PAPER_MASSES_KG)
    assert required <= names
    assert list(catalogue()) == list(object_names())


@pytest.mark.parametrize("name", object_names())
def test_each_object_is_a_closed_solid_with_valid_properties(name: str) -> None:
    obj = get_object(name)
    assert obj.name == name
    assert obj.mesh.is_watertight and obj.mesh.volume > 0
    assert 7.0 <= obj.mass_kg <= 25.0
    extents = obj.mesh.extents
    assert 0.3 <= extents.max() <= 1.05
    # The COM is that of the parts' density field (Σ ρ_i over the parts holding a point):
    # check it against Monte Carlo on the primitives.
    rng = np.random.default_rng(1)
    lo, hi = obj.mesh.bounds
    pts = rng.uniform(lo, hi, size=(400_000, 3))
    inside_mask = obj.contains(pts)
    vol_mc = inside_mask.mean() * np.prod(hi - lo)
    assert vol_mc == pytest.approx(obj.mesh.volume, rel=0.03)
    rho = sum(p.relative_density * p.contains(pts).astype(float) for p in obj.parts)
    com_mc = (rho[:, None] * pts).sum(axis=0) / rho.sum()
    assert np.linalg.norm(com_mc - obj.com_m) < 0.01 * obj.bbox_diagonal_m
    # The grasp point lies on the surface and its normal is a unit vector pointing out.
    assert np.linalg.norm(obj.grasp_normal) == pytest.approx(1.0, abs=1e-9)
    _, dist, _ = obj.mesh.nearest.on_surface(obj.grasp_point_m[None, :])
    assert dist[0] < 1e-6
    out = obj.grasp_point_m + 0.005 * obj.grasp_normal
    into = obj.grasp_point_m - 0.005 * obj.grasp_normal
    assert not obj.contains(out[None, :])[0]
    assert obj.contains(into[None, :])[0]


@pytest.mark.parametrize(("name", "mass"), sorted(PAPER_MASSES_KG.items()))
def test_paper_objects_have_the_fig7_masses(name: str, mass: float) -> None:
    assert get_object(name).mass_kg == mass


def test_unknown_name_lists_the_valid_ones() -> None:
    with pytest.raises(ConfigError, match="valid names: box, cylinder"):
        get_object("piano")


def test_get_object_returns_independent_meshes() -> None:
    a = get_object("box")
    a.mesh.apply_translation([1.0, 0.0, 0.0])
    a.com_m[:] = 99.0
    b = get_object("box")
    assert b.mesh.bounds[0, 0] == pytest.approx(-0.3)
    assert np.allclose(b.com_m, [0.0, 0.0, 0.15])


def test_primitive_membership() -> None:
    box = BoxPart((0.0, 0.0, 0.0), (2.0, 1.0, 1.0))
    cyl = CylinderPart((0.0, 0.0, 0.0), (1.0, 1.0, 0.0), 0.1)
    ball = SpherePart((1.0, 0.0, 0.0), 0.5)
    pts = np.array(
        [[0.9, 0.4, 0.4], [1.1, 0.0, 0.0], [0.5, 0.5, 0.05], [0.5, 0.5, 0.6], [1.4, 0, 0]]
    )
    assert box.contains(pts).tolist() == [True, False, True, False, False]
    assert cyl.contains(pts).tolist() == [False, False, True, False, False]
    assert ball.contains(pts).tolist() == [False, True, False, False, True]
    # Meshes agree with the analytic volumes (up to the polygonal approximation).
    assert box.mesh().volume == pytest.approx(2.0)
    assert cyl.mesh().volume == pytest.approx(np.pi * 0.01 * np.sqrt(2), rel=0.01)
    assert ball.mesh().volume == pytest.approx(4 / 3 * np.pi * 0.125, rel=0.01)


@pytest.mark.parametrize("name", sorted(PAPER_MASSES_KG))
def test_paper_objects_have_operator_grasps_on_the_surface_pointing_in(name: str) -> None:
    obj = get_object(name)
    assert len(obj.grasps) >= 4
    assert len({g.label for g in obj.grasps}) == len(obj.grasps)
    for g in obj.grasps:
        _, dist, tri = obj.mesh.nearest.on_surface(g.point_m[None, :])
        assert dist[0] < 1e-6, g.label
        assert float(obj.mesh.face_normals[tri[0]] @ g.approach) < 0, g.label
        assert obj.contains((g.point_m + 0.004 * g.approach)[None, :])[0], g.label
        assert not obj.contains((g.point_m - 0.004 * g.approach)[None, :])[0], g.label
        T = g.T_object_ee1()
        np.testing.assert_allclose(T.rotation_matrix[:, 2], g.approach, atol=1e-12)
        np.testing.assert_allclose(T.translation_m, g.point_m)


def test_mass_is_carried_where_such_objects_carry_it() -> None:
    # The heavy parts pull the COM: a stanchion's cast base, a hand-truck's wheels and axle.
    stanchion = get_object("stanchion")
    assert stanchion.com_m[2] < 0.6 * stanchion.mesh.center_mass[2]
    truck = get_object("hand_truck")
    assert truck.com_m[2] < truck.mesh.center_mass[2] - 0.05
    chair = get_object("chair")
    assert chair.com_m[2] < chair.mesh.center_mass[2]


@pytest.mark.parametrize("spelling", ["hand-truck", "hand_truck", "Hand-Truck", " hand_truck "])
def test_object_names_accept_hyphens_and_print_underscores(spelling: str) -> None:
    from heftkit.sim.objects import canonical_object_name

    assert canonical_object_name(spelling) == "hand_truck"
    assert get_object(spelling).name == "hand_truck"


def test_unknown_object_lists_the_one_spelling() -> None:
    with pytest.raises(ConfigError, match="hand_truck") as exc:
        get_object("hand truck")
    assert "hand-truck" not in str(exc.value)
