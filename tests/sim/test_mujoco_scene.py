"""MuJoCo scene generation and the sensor sign convention (fast)."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from heftkit.errors import ConfigError
from heftkit.sim.mujoco.config import MujocoConfig
from heftkit.sim.mujoco.grip import hand_grasps
from heftkit.sim.mujoco.object_body import object_inertia
from heftkit.sim.mujoco.placement import hand_grasp
from heftkit.sim.mujoco.scene import SceneSpec, build_mjcf
from heftkit.sim.mujoco.sensors import to_heftkit_wrench
from heftkit.sim.objects import get_object
from heftkit.spatial import Transform

PAPER_OBJECTS = ("chair", "hand_truck", "pallet", "stanchion", "truss")


@pytest.mark.parametrize("name", PAPER_OBJECTS)
def test_scene_compiles_with_the_catalogue_mass_and_com(name: str) -> None:
    obj = get_object(name)
    T = Transform(Rotation.from_rotvec([0, 0, 0.3]), np.array([1.0, 0.2, 0.1]))
    for mocap in (False, True):
        model = mujoco.MjModel.from_xml_string(
            build_mjcf(SceneSpec(obj, T, 0.0, mocap), MujocoConfig())
        )
        assert model.body("object").id > 0
        if not mocap:
            assert model.nq == 14 + 2 + 7  # two arms, two jaws, the object's free joint
            b = model.body("object").id
            assert model.body_mass[b] == pytest.approx(obj.mass_kg)
            np.testing.assert_allclose(model.body_ipos[b], obj.com_m, atol=1e-9)
        else:
            assert model.nq == 14


@pytest.mark.parametrize("name", PAPER_OBJECTS)
def test_object_inertia_is_positive_definite(name: str) -> None:
    inertia = object_inertia(get_object(name))
    assert np.all(np.linalg.eigvalsh(inertia) > 0)
    np.testing.assert_allclose(inertia, inertia.T)


def test_sign_conversion_gives_the_load_on_the_sensor() -> None:
    # MuJoCo reports +m g upward for a held weight; heftkit wants f = m g_s.
    g_s = np.array([0.0, 0.0, -9.81])
    m, c = 5.0, np.array([0.1, 0.0, 0.2])
    f_mj = -m * g_s
    tau_mj = -np.cross(c, m * g_s)
    f, tau = to_heftkit_wrench(f_mj, tau_mj, g_s, 0.0, np.zeros(3))
    np.testing.assert_allclose(f, m * g_s)
    np.testing.assert_allclose(tau, np.cross(c, m * g_s))
    # A hand of 1 kg at h beyond the sensor is tared off.
    h = np.array([0.0, 0.05, 0.1])
    f, tau = to_heftkit_wrench(f_mj - 1.0 * g_s, tau_mj - np.cross(h, 1.0 * g_s), g_s, 1.0, h)
    np.testing.assert_allclose(f, m * g_s, atol=1e-12)
    np.testing.assert_allclose(tau, np.cross(c, m * g_s), atol=1e-12)


def test_hand_grasp_jaws_close_across_the_thin_side() -> None:
    g = hand_grasp(get_object("stanchion"), 0)
    assert g.thickness_m == pytest.approx(0.06, abs=0.005)  # the 30 mm radius post
    z = g.T_object_sensor.rotation.apply([0.0, 0.0, 1.0])
    np.testing.assert_allclose(np.linalg.norm(z), 1.0)


def test_reach_share_counts_the_underside_within_ee2s_shell() -> None:
    from heftkit.sim.mujoco.placement import EE2_REACH_M, ee2_reach_share

    obj = get_object("pallet")
    shoulder = np.array([0.2, 0.2, 0.84])
    com_at = np.array([0.7, 0.0, 0.6])
    near = Transform(Rotation.identity(), com_at - obj.com_m)
    far = Transform(Rotation.identity(), near.translation_m + np.array([5.0, 0.0, 0.0]))
    share = ee2_reach_share(obj, near, shoulder, 0.1)
    assert 0.0 < share <= 1.0
    assert ee2_reach_share(obj, far, shoulder, 0.1) == 0.0
    # a shoulder that puts all of the underside inside the shell
    size = float(np.ptp(obj.mesh.vertices, axis=0).max())
    if size < EE2_REACH_M[1] - EE2_REACH_M[0]:
        inside = com_at + np.array([0.0, 0.0, -(EE2_REACH_M[0] + size / 2)])
        assert ee2_reach_share(obj, near, inside, 0.0) >= share


def test_a_chord_of_the_truss_gets_grooved_pads_centred_on_it() -> None:
    from heftkit.sim.mujoco.hands import HAND_PAD_DEPTH_M
    from heftkit.sim.objects import CylinderPart

    obj = get_object("truss")
    g = hand_grasp(obj, 1, grooves=True)
    assert g.groove is not None
    assert g.thickness_m == pytest.approx(2 * g.groove.radius_m)
    pad = g.T_object_sensor.apply(np.array([[0.0, 0.0, HAND_PAD_DEPTH_M]]))[0]
    R = g.T_object_sensor.rotation.as_matrix()
    rods = [p for p in obj.parts if isinstance(p, CylinderPart)]
    gaps = []
    for rod in rods:
        a, b = np.asarray(rod.start_m), np.asarray(rod.end_m)
        axis = (b - a) / np.linalg.norm(b - a)
        w = pad - a
        gaps.append((np.linalg.norm(w - (w @ axis) * axis), axis, rod.radius_m))
    gap, axis, radius = min(gaps, key=lambda x: x[0])
    assert gap < 1e-3  # the pads' centre is on the rod's axis
    assert radius == pytest.approx(g.groove.radius_m)
    along = R[:, 2] if g.groove.axis == "z" else R[:, 1]
    assert abs(axis @ along) > 0.99  # the groove runs along the rod
    # without grooves the same grasp is a flat pinch
    assert hand_grasp(obj, 1, grooves=False).groove is None
    T = Transform(Rotation.identity(), np.array([1.0, 0.0, 0.5]))
    model = mujoco.MjModel.from_xml_string(
        build_mjcf(SceneSpec(obj, T, 0.0, groove=g.groove), MujocoConfig())
    )
    from heftkit.sim.mujoco.hands import GROOVE_ANGLES_RAD, GROOVE_LINES

    pads = [model.geom(i).name for i in range(model.ngeom) if "_pad" in model.geom(i).name]
    assert len(pads) == 2 * len(GROOVE_ANGLES_RAD) * GROOVE_LINES


@pytest.mark.parametrize(("name", "grasp"), [("truss", 0), ("hand_truck", 0), ("chair", 5)])
def test_hand_grasps_are_ranked_distinct_seats_led_by_hand_grasp(name: str, grasp: int) -> None:
    obj = get_object(name)
    grips = hand_grasps(obj, grasp, count=4)
    best = hand_grasp(obj, grasp)
    assert len(grips) == 4
    np.testing.assert_array_equal(
        grips[0].T_object_sensor.translation_m, best.T_object_sensor.translation_m
    )
    for i, a in enumerate(grips):
        for b in grips[i + 1 :]:
            near = np.linalg.norm(a.T_object_sensor.translation_m - b.T_object_sensor.translation_m)
            turn = (a.T_object_sensor.rotation.inv() * b.T_object_sensor.rotation).magnitude()
            assert near >= 0.01 or turn >= 0.2
    assert hand_grasps(obj, grasp, count=1)[0].contacts == best.contacts


def test_hand_grasps_rejects_a_count_below_one() -> None:
    with pytest.raises(ConfigError, match="count must be >= 1, got 0"):
        hand_grasps(get_object("truss"), 0, count=0)


@pytest.mark.parametrize("field", ["reseat_grips", "seat_min_contacts"])
def test_seat_check_settings_must_not_be_negative(field: str) -> None:
    with pytest.raises(ConfigError, match=f"{field} must be >= 0, got -1"):
        MujocoConfig(**{field: -1})


def test_flat_pads_have_a_backing_face_under_nubs_of_the_configured_height() -> None:
    from heftkit.sim.mujoco.hands import JAW_HALF_OPEN_M

    obj = get_object("truss")
    spec = SceneSpec(obj, Transform.identity(), 0.0)
    cfg = MujocoConfig()
    model = mujoco.MjModel.from_xml_string(build_mjcf(spec, cfg))
    for side, sign in (("a", 1.0), ("b", -1.0)):
        back = model.geom(f"a1_finger_{side}_pad_backing")
        sphere = model.geom(f"a1_finger_{side}_pad0")
        # the backing's inner face, along the jaw axis (hand x), against the sphere tops
        face = sign * back.pos[0] - back.size[0]
        tops = sign * sphere.pos[0] - sphere.size[0]
        assert face - tops == pytest.approx(cfg.pad_nub_height_m)
        assert tops == pytest.approx(0.0)  # the pad plane of the finger at the open jaw
        assert back.condim[0] == cfg.pad_condim == 6
        np.testing.assert_allclose(
            back.friction,
            [cfg.pad_friction, cfg.pad_torsional_friction_m, cfg.pad_rolling_friction_m],
        )
        assert abs(model.body(f"a1_finger_{side}").pos[0]) == pytest.approx(JAW_HALF_OPEN_M)
    # nubs as tall as the spheres: no backing (the session-7 pads); grooved pads: none
    none = dataclasses.replace(cfg, pad_nub_height_m=0.01)
    plain = mujoco.MjModel.from_xml_string(build_mjcf(spec, none))
    names = [plain.geom(i).name for i in range(plain.ngeom)]
    assert not any(n.endswith("_backing") for n in names)
