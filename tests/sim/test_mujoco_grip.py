"""Tests of the EE1 hand's pads for line grips (grip search, scene) and of their hold."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from heftkit.sim.mujoco.config import MujocoConfig
from heftkit.sim.mujoco.grip import LINE_PATCH_SHARE, hand_grasp, hand_grasps
from heftkit.sim.mujoco.hands import (
    FINE_PAD_COLS,
    FINE_PAD_ROWS,
    PAD_COLS,
    PAD_HALF_LENGTH_M,
    PAD_HALF_WIDTH_M,
    PAD_ROWS,
    pad_sphere_positions,
)
from heftkit.sim.mujoco.scene import SceneSpec, build_mjcf
from heftkit.sim.objects import get_object
from heftkit.spatial import Transform

#: The probe's wrist turns replayed (EE1 frame, rad, each relative), as
#: ``benchmarks/bench_mujoco_creep.py``.
PROBE_TURNS_RAD = ((0.5236, 0.0, 0.0), (0.0, 0.7330, 0.0), (-0.5236, 0.0, 0.0))


def _pad_geoms(model: mujoco.MjModel) -> int:
    names = (
        mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or "" for g in range(model.ngeom)
    )
    return sum("_pad" in n and not n.endswith("_backing") for n in names)  # the spheres


def test_fine_pad_spheres_cover_the_same_pad_more_densely() -> None:
    coarse = pad_sphere_positions(None)
    fine = pad_sphere_positions(None, fine=True)
    assert coarse.shape == (PAD_ROWS * PAD_COLS, 3)
    assert fine.shape == (FINE_PAD_ROWS * FINE_PAD_COLS, 3)
    # the same pad plane and extent
    np.testing.assert_allclose(fine[:, 0], coarse[0, 0])
    for k, half in ((1, PAD_HALF_WIDTH_M), (2, PAD_HALF_LENGTH_M)):
        assert fine[:, k].min() == pytest.approx(-half) and fine[:, k].max() == pytest.approx(half)
    # rows close enough that a 10 mm rod across the pad cannot sink between two of them:
    # it touches within 25° of the jaw axis (the coarse rows let it reach the flanks)
    rows = np.unique(np.round(fine[:, 2], 9))
    gap = float(np.diff(rows).max())
    reach = 0.010 + coarse[0, 0]  # rod radius + sphere radius
    assert np.degrees(np.arcsin(0.5 * gap / reach)) < 25.0
    coarse_gap = float(np.diff(np.unique(np.round(coarse[:, 2], 9))).max())
    assert 0.5 * coarse_gap > reach  # the 3 × 3 rows: the rod drops between them


@pytest.mark.parametrize(
    ("name", "grasp", "line"),
    [
        ("truss", 1, True),
        ("hand_truck", 1, True),
        ("stanchion", 0, True),
        ("stanchion", 1, False),  # the ball cap and the post both lie between the pads
        ("chair", 0, False),
        ("pallet", 0, False),
    ],
)
def test_rod_pinches_are_line_grips_and_faces_are_not(name: str, grasp: int, line: bool) -> None:
    grip = hand_grasp(get_object(name), grasp)
    assert grip.line_grip is line
    assert grip.groove is None
    if name in ("chair", "pallet"):  # a face: more than LINE_PATCH_SHARE of the samples
        assert grip.contacts > LINE_PATCH_SHARE * 2 * PAD_ROWS * PAD_COLS


def test_the_scene_gives_a_line_grip_fine_pads_when_the_config_allows() -> None:
    obj = get_object("truss")
    spec = SceneSpec(obj, Transform.identity(), 0.0, fine_pads=True)
    fine = mujoco.MjModel.from_xml_string(build_mjcf(spec, MujocoConfig()))
    assert _pad_geoms(fine) == 2 * FINE_PAD_ROWS * FINE_PAD_COLS
    off = dataclasses.replace(MujocoConfig(), fine_pads=False)
    coarse = mujoco.MjModel.from_xml_string(build_mjcf(spec, off))
    assert _pad_geoms(coarse) == 2 * PAD_ROWS * PAD_COLS
    flat = mujoco.MjModel.from_xml_string(
        build_mjcf(SceneSpec(obj, Transform.identity(), 0.0), MujocoConfig())
    )
    assert _pad_geoms(flat) == 2 * PAD_ROWS * PAD_COLS


def test_no_fine_pads_where_their_spheres_would_lie_among_several_parts() -> None:
    # truss g2's best pinch sits at a node: the fine pads' lines pass the chord and two
    # diagonals, and spheres among them hook the truss (an injected slip moved it 0.7 mm)
    obj = get_object("truss")
    grips = hand_grasps(obj, 2, count=2)
    assert not grips[0].line_grip
    assert grips[1].line_grip  # the next seat along the chord clears the diagonals


@pytest.mark.slow
def test_a_tube_pinch_holds_through_the_probe_turns() -> None:
    # hand_truck g1 (a 12 mm tube pinched across the pads): on the 3 × 3 pads it slipped
    # 26 mm in the first probe turn (no seated grip); on fine pads it stays within ~4 mm
    from heftkit.errors import ReachLimitError
    from heftkit.sim.mujoco import MujocoRobot

    robot = MujocoRobot("hand_truck", 1)
    assert robot.motion.grasp.line_grip
    after = []
    for rv in PROBE_TURNS_RAD:
        try:
            robot.turn_wrist(rv)  # GraspSlipError past 10 mm
        except ReachLimitError:
            continue  # refused before moving (the object would come near the torso)
        robot.read_wrenches(0.5)
        after.append(robot.slip_m())
    assert len(after) >= 2
    assert max(after) < 0.006
    assert [e.cause for e in robot.slip_events] == []


@pytest.mark.slow
def test_a_weakened_line_grip_still_really_slips() -> None:
    from heftkit.sim.mujoco import MujocoRobot

    robot = MujocoRobot("hand_truck", 1, raise_on_slip=False)
    assert robot.motion.grasp.line_grip
    robot.read_wrenches(0.3)
    assert robot.slip_m() < robot.cfg.slip_truth_m
    robot.weaken_grip(0.02)
    robot.read_wrenches(1.0)
    assert robot.slip_m() > 0.02
    assert [e.cause for e in robot.slip_events] == ["grip"]


@pytest.mark.slow
def test_a_ball_pinched_at_the_pads_edge_holds_on_the_backing() -> None:
    # stanchion g1: the ball cap's centre lies 3.7 mm past the pads' outer sphere column;
    # without a backing the squeeze pushed it out between two spheres (contacts 21 -> 50
    # deg off the jaw axis) and it slipped 10.8 mm in the probe turns of the seed-0 sweep
    from heftkit.errors import ReachLimitError
    from heftkit.sim.mujoco import MujocoRobot

    robot = MujocoRobot("stanchion", 1)
    assert not robot.motion.grasp.line_grip  # 3 x 3 pads, with their backing
    after = []
    for rv in PROBE_TURNS_RAD:
        try:
            robot.turn_wrist(rv)  # GraspSlipError past 10 mm
        except ReachLimitError:
            continue
        robot.read_wrenches(0.5)
        after.append(robot.slip_m())
    assert len(after) >= 2
    assert max(after) < 0.006
    assert [e.cause for e in robot.slip_events] == []


def _ee1_torque_swing_nm(robot: object, n: int = 100) -> float:
    eng = robot.motion.engine  # type: ignore[attr-defined]
    norms = []
    for _ in range(n):
        robot.motion.hold(5)  # type: ignore[attr-defined]
        norms.append(float(np.linalg.norm(eng.wrench("a1_")[1])))
    return float(np.ptp(norms))


@pytest.mark.slow
def test_the_closed_jaws_hold_a_thin_bar_without_ringing() -> None:
    # hand_truck g2's bar closes the jaws to 89 of 97 mm; a 10 kg jaw drive on 5000 N·s/m
    # rang against the stiff pad contacts (25 Hz), which the behaviour's estimator read as
    # a sustained disturbance and the session-7 hand as a chattering seat
    from heftkit.sim.mujoco import MujocoRobot

    damped = MujocoRobot("hand_truck", 2, raise_on_slip=False)
    swing = _ee1_torque_swing_nm(damped)
    assert swing < 0.3
    # on the session-8 pads (rolling friction 0.01 m): with session 9's 0.02 m the
    # 5000 N·s/m jaws rang no more than the damped ones (0.047 against 0.034 N·m)
    ringing = MujocoRobot(
        "hand_truck",
        2,
        MujocoConfig(jaw_damping_ns_per_m=5000.0, pad_rolling_friction_m=0.01),
        raise_on_slip=False,
    )
    assert _ee1_torque_swing_nm(ringing) > 2 * swing
