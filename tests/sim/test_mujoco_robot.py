"""MujocoRobot: holds, reads like statics, implements the Robot protocol, raises with reasons."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from heftkit.behaviour.robot import Robot
from heftkit.errors import CollisionError, ForceLimitError, InvalidValueError
from heftkit.sim.mujoco import GraspSlipError, MujocoRobot
from sensors import quiet_sensor

pytestmark = pytest.mark.slow

QUIET = quiet_sensor(1e-9)


@pytest.fixture(scope="module")
def stanchion() -> MujocoRobot:
    return MujocoRobot("stanchion", 0, ee1_sensor=QUIET, ee2_sensor=QUIET, seed=3)


def test_is_a_robot(stanchion: MujocoRobot) -> None:
    assert isinstance(stanchion, Robot)
    assert stanchion.limits.sample_rate_hz == 100.0


@pytest.mark.parametrize(("name", "grasp"), [("stanchion", 0), ("pallet", 0)])
def test_held_payload_reads_rigid_body_statics(name: str, grasp: int) -> None:
    robot = MujocoRobot(name, grasp, ee1_sensor=QUIET, ee2_sensor=QUIET)
    w = robot.read_wrenches(0.5)
    f, tau = w.ee1.force_n.mean(axis=0), w.ee1.torque_nm.mean(axis=0)
    g_s = robot.T_world_ee1().rotation.inv().apply(robot.limits.gravity_world_mps2)
    m, c = robot.obj.mass_kg, robot.truth_com_ee1_m()
    # Within the default sensor noise of the statics simulator (0.15 N, 0.01 N·m per sample).
    np.testing.assert_allclose(f, m * g_s, atol=0.3)
    np.testing.assert_allclose(tau, np.cross(c, m * g_s), atol=0.15)
    assert np.linalg.norm(w.ee2.force_n.mean(axis=0)) < 0.5  # EE2 touches nothing
    assert robot.slip_m() < robot.cfg.slip_tolerance_m


def test_guarded_move_from_inside_the_object_is_a_collision(stanchion: MujocoRobot) -> None:
    inside = (
        stanchion.truth_com_ee1_m() * 0.0
        + stanchion.T_world_ee1()
        .inverse()
        .apply(stanchion.motion.engine.object_pose().apply(np.array([[0.0, 0.0, 0.3]])))[0]
    )
    with pytest.raises(CollisionError, match="inside the object"):
        stanchion.guarded_move(inside, [1.0, 0.0, 0.0], 0.2, 5.0)


def test_limits_are_enforced(stanchion: MujocoRobot) -> None:
    with pytest.raises(ForceLimitError, match="exceeds ee2_max_force_n"):
        stanchion.push([0.3, 0.0, 0.0], [0.0, 0.0, 1.0], 1e4)
    with pytest.raises(InvalidValueError, match="max_wrist_turn_rad"):
        stanchion.turn_wrist([2.0, 0.0, 0.0])


def test_reachable_masks_points_near_the_holding_hand(stanchion: MujocoRobot) -> None:
    mask = stanchion.reachable(np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.3], [5.0, 0.0, 0.0]]))
    assert mask.tolist()[0] is False and mask.tolist()[2] is False


def test_weakened_grip_slips_and_is_reported() -> None:
    # pallet g0, not the stanchion's disc edge: with its jaw axis near vertical the lower
    # jaw carries the disc's weight by its normal force, and stiff friction holds the rest
    robot = MujocoRobot("pallet", 0, ee1_sensor=QUIET)
    robot.weaken_grip(0.02)
    with pytest.raises(GraspSlipError, match="slip: the object moved"):
        robot.read_wrenches(2.0)
    assert [e.cause for e in robot.slip_events] == ["grip"]  # and it is a true slip


def test_injected_slip_turns_the_object_then_the_grip_holds_again() -> None:
    robot = MujocoRobot("pallet", 0, ee1_sensor=QUIET)
    before = robot.motion.T_sensor_object()
    robot.inject_slip(robot.time_s + 0.1)
    robot.read_wrenches(2.0)  # no GraspSlipError: the injected slip is not a grip failure
    (event,) = robot.slip_events
    assert event.cause == "injected"
    assert event.t_s == pytest.approx(robot.time_s - 2.0 + 0.1, abs=0.02)
    moved, rotvec = robot.motion.in_hand_change(before)
    assert moved > 0.02 and np.linalg.norm(rotvec) > 0.03  # it really moved in the hand
    # the slip truth's per-tick displacement (engine arrays) is the transforms' one
    assert robot.motion.com_moved_m(before) == pytest.approx(moved, rel=1e-12, abs=1e-15)
    assert robot.motion.slip_moved_m() == pytest.approx(robot.slip_m(), rel=1e-9, abs=1e-15)
    assert robot.motion.grip_n == robot.cfg.grip_force_n  # the full grip is back
    assert robot.slip_m() < 1e-3  # and holds it where it went
    moved_late, _ = robot.motion.in_hand_change(before)
    robot.read_wrenches(0.5)
    assert abs(robot.motion.in_hand_change(before)[0] - moved_late) < 1e-3


def test_a_grip_slip_is_a_ground_truth_event() -> None:
    robot = MujocoRobot("pallet", 0, ee1_sensor=QUIET, raise_on_slip=False)
    robot.read_wrenches(0.3)
    assert robot.slip_events == ()  # the held object does not count as slipping
    robot.weaken_grip(0.02)
    robot.read_wrenches(1.0)
    (event,) = robot.slip_events
    assert event.cause == "grip"
    assert robot.slip_m() > robot.cfg.slip_truth_m


def test_a_held_push_keeps_its_torque_without_winding_up(stanchion: MujocoRobot) -> None:
    eng = stanchion.motion.engine
    arm2 = slice(7, 14)
    eng.q_ref[arm2] += 0.01  # a reference the arm lags behind, as against an object
    eng.step(50)
    ctrl_before = eng.data.actuator_force[eng.act[arm2]].copy()
    eng.hold_torque(arm2)
    np.testing.assert_allclose(eng.q_ref[arm2], eng.q[arm2])
    eng.step(1)
    np.testing.assert_allclose(eng.data.actuator_force[eng.act[arm2]], ctrl_before, atol=20.0)


def test_a_guarded_move_that_collides_goes_back_to_its_start(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A collision mid-line (here a scripted one, 60 ticks in) leaves EE2 back at the
    line's start, settled (it used to stay where it hit, pressing on the object)."""
    robot = MujocoRobot("stanchion", 0, ee1_sensor=QUIET, seed=3)
    T = robot.T_world_ee1()
    inv = T.inverse()
    com_w = T.apply(robot.truth_com_ee1_m()[None])[0]
    d_w = np.array([0.0, -1.0, 0.0])
    start_w = com_w - 0.3 * d_w
    motion = robot.motion
    motion.approach(start_w, d_w)
    at_start = motion.engine.site_pose("a2_", "tool_center").translation_m
    calls = {"n": 0}
    check = motion._check_collisions

    def scripted(**kw: object) -> None:
        calls["n"] += kw.get("what") == "the guarded move"
        if calls["n"] == 60:
            raise CollisionError("scripted collision")
        check(**kw)  # type: ignore[arg-type]

    monkeypatch.setattr(motion, "_check_collisions", scripted)
    with pytest.raises(CollisionError, match="scripted"):
        robot.guarded_move(inv.apply(start_w[None])[0], inv.rotation.apply(d_w), 0.4, 5.0)
    back = motion.engine.site_pose("a2_", "tool_center").translation_m
    # 60 ticks of the guarded speed out (30 mm), then back to within 5 mm of the start
    # (26 mm without going back)
    assert np.linalg.norm(back - at_start) < 0.005


def test_a_turn_that_would_bring_the_object_onto_the_robot_is_refused_unmoved(
    stanchion: MujocoRobot, monkeypatch: pytest.MonkeyPatch
) -> None:
    import heftkit.sim.mujoco.motion as motion_module
    from heftkit.errors import ReachLimitError

    motion = stanchion.motion
    q = motion.engine.q_ref.copy()
    assert motion._carry_collisions(q, q) == []  # held at rest it is clear of the robot
    # a clearance no pose meets: every turn would "touch", so it is refused before moving
    monkeypatch.setattr(motion_module, "_CARRY_CLEARANCE_M", 10.0)
    assert motion._carry_collisions(q, q) != []
    t0 = stanchion.time_s
    with pytest.raises(ReachLimitError, match="nothing moved"):
        stanchion.turn_wrist([0.1, 0.0, 0.0])
    assert stanchion.time_s == t0
    np.testing.assert_allclose(motion.engine.q_ref, q)


def test_a_weakened_grip_during_a_turn_still_stops_the_robot() -> None:
    robot = MujocoRobot("pallet", 0, ee1_sensor=QUIET)
    robot.weaken_grip(0.02)
    with pytest.raises(GraspSlipError, match="slip: the object moved"):
        robot.turn_wrist([0.3, 0.0, 0.0])
        robot.read_wrenches(2.0)
    assert robot.slip_m() > robot.cfg.slip_tolerance_m


def test_a_turn_returns_a_settled_still_stream_at_its_new_orientation() -> None:
    from heftkit.sim.mujoco import MujocoConfig

    cfg = MujocoConfig(turn_stream_s=0.2, stream_turns=False)
    robot = MujocoRobot("stanchion", 0, cfg, ee1_sensor=QUIET, ee2_sensor=QUIET, seed=3)
    t0 = robot.time_s
    stream = robot.turn_wrist([0.2, 0.0, 0.0])
    assert stream is not None
    assert len(stream.t_s) == round(robot.cfg.turn_stream_s * robot.cfg.sample_rate_hz)
    # after the motion: taken at the end, each sample at the final orientation
    assert stream.t_s[0] > t0 and stream.t_s[-1] == pytest.approx(robot.time_s)
    q = stream.ee1.quat_world_sensor_wxyz
    assert np.all(np.abs(q @ q[-1]) > 1.0 - 1e-6)
    g_s = robot.T_world_ee1().rotation.inv().apply(robot.limits.gravity_world_mps2)
    m, c = robot.obj.mass_kg, robot.truth_com_ee1_m()
    np.testing.assert_allclose(stream.ee1.torque_nm.mean(axis=0), np.cross(c, m * g_s), atol=0.3)
    off = MujocoRobot("stanchion", 0, MujocoConfig(stream_turns=False), ee1_sensor=QUIET, seed=3)
    assert off.turn_wrist([0.05, 0.0, 0.0]) is None  # neither stream: nothing


def test_a_turn_streams_its_motion_smoothly_the_rigid_load_plus_the_inertia() -> None:
    """With ``stream_turns`` a turn returns its own readings, from its first step to its settling,
    each with EE1's orientation then. The arm follows a smooth joint path: what the
    readings hold beyond the rigid load ``c × m Δg_s`` is the object's inertia, ``−J α``
    along the turn axis (stanchion g0, 20° about x: 3.8 N·m at the peak acceleration;
    17 N·m when the path's points were joined by straight lines), and a fit of that term
    leaves under 0.6 N·m."""
    from scipy.spatial.transform import Rotation

    from heftkit.behaviour.slip_turn import inertial_regressor
    from heftkit.sim.mujoco import MujocoConfig

    cfg = MujocoConfig(stream_turns=True)
    robot = MujocoRobot("stanchion", 0, cfg, ee1_sensor=QUIET, ee2_sensor=QUIET, seed=0)
    still = robot.read_wrenches(0.5)
    tau0 = np.median(still.ee1.torque_nm, axis=0)
    R0 = robot.T_world_ee1().rotation
    t0 = robot.time_s
    stream = robot.turn_wrist([0.35, 0.0, 0.0])
    assert stream is not None
    t = stream.t_s
    # 100 Hz from the turn's start (a sample falls due at the end of a physics chunk: at
    # most one 2 ms step late)
    assert np.all(np.diff(t) > 0.01 - 1e-9) and np.all(np.diff(t) < 0.01 + 0.002 + 1e-9)
    assert t[0] == pytest.approx(t0 + 0.01) and t[-1] == pytest.approx(robot.time_s)
    R = Rotation.from_quat(stream.ee1.quat_world_sensor_wxyz, scalar_first=True)
    assert (R0.inv() * R[0]).magnitude() < 1e-3  # the first sample at the start pose
    np.testing.assert_allclose((R0.inv() * R[-1]).as_rotvec(), [0.35, 0.0, 0.0], atol=2e-3)
    g = robot.limits.gravity_world_mps2
    m, c = robot.obj.mass_kg, robot.truth_com_ee1_m()
    rigid = tau0 + np.cross(c, m * (R.inv().apply(g) - R0.inv().apply(g)))
    resid = stream.ee1.torque_nm - rigid
    assert 2.0 < float(np.max(np.linalg.norm(resid, axis=1))) < 6.0
    B = inertial_regressor(t, (R0.inv() * R).as_rotvec())
    assert B is not None
    j, *_ = np.linalg.lstsq(B.reshape(-1, 3), resid.reshape(-1), rcond=None)
    assert 1.5 < j[0] < 3.5  # the stanchion's inertia about the turn axis, kg·m²
    left = resid - B @ j
    assert float(np.max(np.linalg.norm(left, axis=1))) < 0.6


def test_ee2_motions_return_ee1_readings_from_when_ee2_is_off_the_object() -> None:
    """A guarded move, a push and a retract of EE2 return both wrists' readings (100 Hz,
    EE1 still): the holding hand reads the rigid load while EE2 moves free; a guarded
    move's and a push's end where the contact begins; a retract's start only once EE2
    has let go."""
    from heftkit.sim.mujoco import MujocoConfig

    cfg = MujocoConfig(stream_motions=True)
    robot = MujocoRobot("stanchion", 0, cfg, ee1_sensor=QUIET, ee2_sensor=QUIET, seed=3)
    g_s = robot.T_world_ee1().rotation.inv().apply(robot.limits.gravity_world_mps2)
    m, c = robot.obj.mass_kg, robot.truth_com_ee1_m()
    rigid = np.cross(c, m * g_s)
    T = robot.T_world_ee1()
    com_w = T.apply(c[None])[0]
    d_w = np.array([0.0, 0.0, 1.0])  # up, from below the COM
    inv = T.inverse()
    start = inv.apply((com_w - 0.25 * d_w)[None])[0]
    t0 = robot.time_s
    move = robot.guarded_move(start, inv.rotation.apply(d_w), 0.4, 5.0)
    stream = move.wrenches
    assert stream is not None and stream.t_s[0] > t0
    assert np.all(np.diff(stream.t_s) < 0.01 + 0.002 + 1e-9)
    # it ends where the contact begins (the settle pressing on the object, 0.6 s, is out)
    assert move.contact and stream.t_s[-1] < robot.time_s - 0.5
    assert float(np.max(np.linalg.norm(stream.ee2.force_n, axis=1))) < 5.0
    free = np.linalg.norm(stream.ee2.force_n, axis=1) < 1.0
    assert free.sum() > 50
    np.testing.assert_allclose(np.median(stream.ee1.torque_nm[free], axis=0), rigid, atol=0.3)
    res = robot.push(move.end_m, inv.rotation.apply(d_w), 40.0)
    assert res.in_contact and res.wrenches is not None
    # a push's readings end where its contact begins too: the admittance ramp to the 40 N
    # is out (EE2 leaving the guarded contact may bounce: a sample of ~10 N)
    assert float(np.max(np.linalg.norm(res.wrenches.ee2.force_n, axis=1))) < 20.0
    assert res.wrenches.t_s[-1] < robot.time_s - 0.5
    back = robot.retract()
    assert back is not None
    # the retract's readings begin with EE2 off the object: none of the 40 N push is left
    # in them (what EE2 reads then is its own tool accelerating as the gentle unload's
    # back-off starts: 5.4 N here since mjmotion's unload)
    assert float(np.linalg.norm(back.ee2.force_n[0])) < 10.0


def test_a_grip_touching_off_the_jaw_axis_is_reseated_on_the_next_grip() -> None:
    # truss g0 on the 3 × 3 pads (no fine pads: with them every best grip is seated): the
    # best pinch's pads touch the rod only at > 30 deg from the jaw axis
    from heftkit.sim.mujoco.config import MujocoConfig

    # the session-7 pads: no flat backing (on it the rod rests seated)
    coarse = MujocoConfig(fine_pads=False, pad_nub_height_m=0.01)
    plain = MujocoRobot(
        "truss", 0, dataclasses.replace(coarse, reseat_grips=0), raise_on_slip=False
    )
    assert plain.motion.seat_rank == 0
    plain.motion.seated()
    assert min(plain.motion.seat_contacts.values()) < plain.cfg.seat_min_contacts
    robot = MujocoRobot("truss", 0, coarse, raise_on_slip=False)
    assert robot.motion.seat_rank >= 1
    assert robot.motion.grasp == robot.motion.grips[robot.motion.seat_rank]
    robot.motion.seated()
    assert min(robot.motion.seat_contacts.values()) >= robot.cfg.seat_min_contacts
    assert robot.slip_m() < robot.cfg.slip_truth_m


def test_a_reseated_hand_reports_the_nominal_rating_not_the_best_grips(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # truss g0 on the session-7 3 × 3 pads (no backing): its best grip fails the seat
    # check; a rating measured for that grip must not be reported for the re-seated one
    from heftkit.sim.mujoco import rating
    from heftkit.sim.mujoco.config import MujocoConfig

    monkeypatch.setitem(rating.RATED_CONFIG, "fine_pads", False)
    monkeypatch.setitem(rating.RATED_CONFIG, "pad_nub_height_m", 0.01)
    monkeypatch.setitem(rating.GRIP_RATINGS_NM, ("truss", 0), 23.3)
    coarse = MujocoConfig(fine_pads=False, pad_nub_height_m=0.01)
    plain = MujocoRobot(
        "truss", 0, dataclasses.replace(coarse, reseat_grips=0), raise_on_slip=False
    )
    assert plain.limits.ee1_max_torque_nm == 23.3
    robot = MujocoRobot("truss", 0, coarse, raise_on_slip=False)
    assert robot.motion.seat_rank >= 1
    assert robot.limits.ee1_max_torque_nm == robot.cfg.ee1_max_torque_nm


def test_a_push_on_a_slanted_face_yields_sideways_so_the_force_lines_up_with_it() -> None:
    """chair g1, seed 0: the support push from below at the point of the sweep's first
    support candidate, on a face ~28° off the push. Position-held across the push, the
    tool held 50 N sideways, which loaded EE1 (38 % reduction, the trial failed as
    load_not_shared); yielding to it, the contact force lines up with the push."""
    from heftkit.sim.mujoco.cartesian import _LATERAL_MAX_M

    robot = MujocoRobot("chair", 1, ee1_sensor=QUIET, ee2_sensor=QUIET, seed=0)
    d = np.array([-0.003, 0.003, -1.0])
    d /= np.linalg.norm(d)
    res = robot.push([0.28, -0.013, 0.593], d, 123.4)
    assert res.in_contact
    d_w = robot.T_world_ee1().rotation.apply(d)
    f = robot.motion._ee2_force_world()
    along = -float(f @ d_w)
    sideways = float(np.linalg.norm(f + along * d_w))
    assert along == pytest.approx(123.4, rel=0.1)  # the held push, force controlled
    assert sideways < 0.2 * along  # 50 N (0.4 of the push) position-held
    # and the tool did not wander off the point: the yield is capped
    moved = np.asarray(res.point_m) - np.array([0.28, -0.013, 0.593])
    assert float(np.linalg.norm(moved - (moved @ d) * d)) < _LATERAL_MAX_M + 0.02


def _chair_g1_pushed() -> tuple[MujocoRobot, np.ndarray]:
    """chair g1, seed 0: EE2 pressing 123.4 N nearly straight up on the seat's slanted
    face; the robot and the push direction in the world."""
    robot = MujocoRobot("chair", 1, ee1_sensor=QUIET, ee2_sensor=QUIET, seed=0)
    d = np.array([-0.003, 0.003, -1.0])
    d /= np.linalg.norm(d)
    assert robot.push([0.28, -0.013, 0.593], d, 123.4).in_contact
    return robot, robot.T_world_ee1().rotation.apply(d)


def test_a_held_push_yields_sideways_when_the_object_moves_under_it() -> None:
    """The face of the test above: the object moving across the push after the press (a
    compliant grip settling under its lighter load) loads a tool position-held across the
    push sideways, and EE1 carries that (seed-0 MuJoCo sweep, session 10: the force on
    EE1 turned 18-40° off the push in ten supports, chair g4 read EE2/EE1 0.81 → 0.72 on
    verification and ran out of time). Held, the tool yields to it as the press does."""
    robot, d_w = _chair_g1_pushed()
    motion = robot.motion
    assert motion._push_hold is not None
    d_hold, force_n, centre = motion._push_hold
    across = np.cross(d_w, [1.0, 0.0, 0.0])
    # the object 4 mm across the push from where the press left the tool
    motion._push_hold = (d_hold, force_n, centre + 0.004 * across / np.linalg.norm(across))
    robot.read_wrenches(2.0)
    f = motion._ee2_force_world()
    along = -float(f @ d_w)
    sideways = float(np.linalg.norm(f + along * d_w))
    assert along == pytest.approx(123.4, rel=0.1)
    assert sideways < 10.0  # position-held: 34 N and growing


@pytest.mark.parametrize(("tilt_deg", "slides"), [(50.0, False), (75.0, True)])
def test_a_press_that_runs_along_the_surface_reports_the_push_as_slid(
    tilt_deg: float, slides: bool
) -> None:
    """The face of the tests above, the push turned off its line: at 50° it still holds
    its force (the press advances 0.035 m from the hand, the object turning in the grip),
    at 75° the tool runs along the face (seed-0 hand_truck g3 ran 0.21 m up a bar and
    jammed on the frame, which the balance then modelled) and the push is reported slid."""
    from scipy.spatial.transform import Rotation

    robot = MujocoRobot("chair", 1, ee1_sensor=QUIET, ee2_sensor=QUIET, seed=0)
    d = np.array([-0.003, 0.003, -1.0])
    d = Rotation.from_rotvec(np.radians(tilt_deg) * np.array([1.0, 0.0, 0.0])).apply(d)
    res = robot.push([0.28, -0.013, 0.593], d / np.linalg.norm(d), 100.0)
    assert res.slid is slides
    if slides:
        assert res.force_n < 50.0
    else:
        assert res.in_contact and res.force_n == pytest.approx(100.0, rel=0.1)


def test_letting_go_of_a_push_ramps_its_force_down_and_backs_off_out_of_the_contact() -> None:
    """chair g1, seed 0, the slanted face of the test above: the retract first lets the
    held push go gently (the tool follows the object back), then backs off along the
    contact force it measured (out of the face), not along the push."""
    robot, d_w = _chair_g1_pushed()
    motion = robot.motion
    f_before = motion._ee2_force_world()
    away = motion.unload()
    assert away is not None
    assert float(np.linalg.norm(away)) == pytest.approx(1.0)
    np.testing.assert_allclose(away, f_before / np.linalg.norm(f_before), atol=1e-12)
    assert float(away @ d_w) < 0.0  # out of the contact, against the push
    assert motion._push_hold is None
    # the force along the push came down with the ramp (the hold's admittance acts along
    # the push; a sideways friction load may stay until EE2 backs off)
    assert -float(motion._ee2_force_world() @ d_w) < 0.5 * 123.4
    assert motion.unload() is None  # nothing held any more
    robot.retract()  # backs off and goes home clear of the chair
    assert not motion._a2_touching()


def test_the_holding_hand_touching_its_object_is_no_ee2_collision(
    stanchion: MujocoRobot, monkeypatch: pytest.MonkeyPatch
) -> None:
    """After a slip the object may rest on EE1's palm: no EE2 motion caused that, so the
    motion watch lets the holding hand's palm, fingers and pads touch it (seed 1 hand_truck
    grasp 2 failed every approach on 'a1_palm touches obj_2'); any other geom is a
    collision, EE2's own links included."""
    from heftkit.errors import CollisionError

    motion = stanchion.motion
    eng = motion.engine
    obj = next(g for g in range(eng.model.ngeom) if eng.geom_name(g).startswith("obj_"))
    palm = eng.model.geom("a1_palm").id
    link = next(
        g
        for g in range(eng.model.ngeom)
        if eng.geom_name(g).startswith("a2_") and eng.geom_name(g) not in ("a2_tool",)
    )
    monkeypatch.setattr(eng, "object_contacts", lambda: [(palm, obj)])
    motion._check_collisions(allow_ee1_hand=True, allow_ee2=False, what="the EE2 approach")
    with pytest.raises(CollisionError, match="a1_palm"):
        motion._check_collisions(allow_ee1_hand=False, allow_ee2=False, what="the lift")
    monkeypatch.setattr(eng, "object_contacts", lambda: [(link, obj)])
    with pytest.raises(CollisionError, match=eng.geom_name(link)):
        motion._check_collisions(allow_ee1_hand=True, allow_ee2=True, what="the EE2 approach")
