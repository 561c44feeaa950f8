"""EE2's routes (``sim.mujoco.routes``): approaches around the held object, the back-off
from a contact, the retract home."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from heftkit.errors import ForceLimitError, ReachLimitError
from heftkit.sim.mujoco import MujocoRobot
from heftkit.sim.mujoco.cartesian import frame
from heftkit.sim.mujoco.engine import ARM_DOF
from heftkit.sim.mujoco.hands import TOOL_RADIUS_M
from heftkit.sim.mujoco.joint_planner import END_SLACK_RAD
from heftkit.sim.mujoco.motion import Motion
from sensors import quiet_sensor

QUIET = quiet_sensor(1e-9)

_unit = st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).filter(
    lambda v: float(np.linalg.norm(v)) > 1e-2
)


@given(_unit, _unit)
def test_frame_points_z_along_the_axis_and_x_toward_the_hint(
    z: list[float], x: list[float]
) -> None:
    R = frame(np.array(z), np.array(x)).as_matrix()
    z_u = np.array(z) / np.linalg.norm(z)
    np.testing.assert_allclose(R[:, 2], z_u, atol=1e-9)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-9)
    # x lies in the plane of z and the hint, on the hint's side (unless they are parallel)
    x_perp = np.array(x) - (np.array(x) @ z_u) * z_u
    if np.linalg.norm(x_perp) > 1e-3:
        assert R[:, 0] @ x_perp > 0.0
        assert abs(R[:, 1] @ x_perp) < 1e-6


@pytest.fixture(scope="module")
def stanchion() -> MujocoRobot:
    return MujocoRobot("stanchion", 0, ee1_sensor=QUIET, ee2_sensor=QUIET, seed=3)


@pytest.mark.slow
def test_a_touch_that_ends_in_contact_does_not_block_the_next_approach() -> None:
    robot = MujocoRobot("stanchion", 0, ee1_sensor=QUIET, seed=3)
    T = robot.T_world_ee1()
    inv = T.inverse()
    com_w = _com_world(robot)
    outcomes = []
    for d in ([0.0, -1.0, 0.0], [0.0, 0.0, 1.0]):
        d_w = np.asarray(d)
        start = inv.apply((com_w - 0.3 * d_w)[None])[0]
        outcomes.append(robot.guarded_move(start, inv.rotation.apply(d_w), 0.4, 5.0).outcome)
    # the second approach starts with EE2 against the object: it backs off first and
    # routes around it (it used to start in collision, and every later touch with it)
    assert outcomes == ["contact", "contact"]


@pytest.mark.slow
def test_a_retract_with_no_clear_route_stays_where_it_is_clear(
    stanchion: MujocoRobot, monkeypatch: pytest.MonkeyPatch
) -> None:
    motion = stanchion.motion
    q = motion.engine.q_ref.copy()
    assert not motion._a2_touching()
    monkeypatch.setattr(motion, "_route_clear", lambda q0, route: False)
    monkeypatch.setattr(motion, "_planned", lambda q0, q1: None)
    assert motion._retract_route(q, motion._with_home_ee2(q)) is None
    t0 = stanchion.time_s
    motion.retract(None, 0.1)  # no move: EE2 stays in its clear pose, and settles there
    assert stanchion.time_s >= t0 + stanchion.cfg.settle_s - 1e-9
    np.testing.assert_allclose(motion.engine.q_ref, q)


def _com_world(robot: MujocoRobot) -> np.ndarray:
    """The held object's true COM (3,) in the world, m."""
    T = robot.T_world_ee1()
    com: np.ndarray = T.apply(robot.truth_com_ee1_m()[None])[0]
    return com


def _recording_plans(motion: Motion, monkeypatch: pytest.MonkeyPatch) -> list[list[np.ndarray]]:
    """The planner's returned paths, each with its start first, as they are planned."""
    paths: list[list[np.ndarray]] = []
    plan = motion.planner.plan

    def recorded(q0: np.ndarray, q1: np.ndarray) -> list[np.ndarray]:
        path = plan(q0, q1)
        paths.append([q0, *path])
        return path

    monkeypatch.setattr(motion.planner, "plan", recorded)
    return paths


def _assert_clear_by_geom_distance(motion: Motion, path: list[np.ndarray]) -> None:
    """Every state of ``path`` (0.01 rad apart) free of contact with the object by the IK
    model's ``mj_geomDistance`` (not the planner's ``mj_collision``), and 4 mm clear (the
    planner's 5 mm, less a millimetre for the two distance routines) away from its ends."""
    ends = (path[0], path[-1])
    for a, b in itertools.pairwise(path):
        n = max(int(np.ceil(float(np.max(np.abs(b - a))) / 0.01)), 1)
        for k in range(n + 1):
            q = a + (k / n) * (b - a)
            near = min(float(np.max(np.abs(q - e))) for e in ends) <= END_SLACK_RAD
            assert not motion.ik.collisions(q, motion._a2_geoms, 0.0 if near else 0.004)


@pytest.mark.slow
def test_an_approach_no_hand_made_route_reaches_is_planned(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """With every hand-made route refused, EE2 still reaches a start below the post by
    the joint planner's path, which is clear at every state."""
    robot = MujocoRobot("stanchion", 0, ee1_sensor=QUIET, ee2_sensor=QUIET, seed=3)
    motion = robot.motion
    for family in ("_clear_route", "_line_in_route", "_earlier_line_route", "_roadmap_route"):
        monkeypatch.setattr(motion, family, lambda *args: None)
    paths = _recording_plans(motion, monkeypatch)
    com_w = _com_world(robot)
    d_w = np.array([0.0, 0.0, 1.0])
    start_w = com_w - 0.35 * d_w
    went = motion.approach(start_w, d_w)
    tool_w = motion.engine.site_pose("a2_", "tool_center").translation_m
    np.testing.assert_allclose(tool_w + TOOL_RADIUS_M * d_w, went, atol=0.01)
    assert not motion._a2_touching()
    assert paths and motion.planner.stats[-1].solved
    _assert_clear_by_geom_distance(motion, paths[-1])
    np.testing.assert_allclose(motion.engine.q_ref, paths[-1][-1])


@pytest.mark.slow
def test_a_retract_with_no_hand_made_route_goes_home_by_the_planner(
    stanchion: MujocoRobot, monkeypatch: pytest.MonkeyPatch
) -> None:
    motion = stanchion.motion
    com_w = _com_world(stanchion)
    d_w = np.array([0.0, -1.0, 0.0])
    motion.approach(com_w - 0.3 * d_w, d_w)
    q = motion.engine.q_ref.copy()
    home = motion._with_home_ee2(q)
    assert float(np.max(np.abs(q - home))) > 0.1
    monkeypatch.setattr(motion, "_route_clear", lambda q0, route: False)
    paths = _recording_plans(motion, monkeypatch)
    motion.retract(None, 0.1)
    assert paths, "the retract did not plan"
    _assert_clear_by_geom_distance(motion, paths[-1])
    np.testing.assert_allclose(motion.engine.q_ref[ARM_DOF:], home[ARM_DOF:], atol=1e-9)


@pytest.mark.slow
def test_an_approach_no_joint_line_reaches_comes_in_along_its_line() -> None:
    """stanchion g4, seed 0: the support push from below at a point a touch had found. The
    IK solutions at the push's start (from where EE2 is, from home) sit in configurations
    no clear joint-space line reaches (the push was refused, and the trial ended out of
    reach); coming in along the approach line from a backed-off point reaches it."""
    robot = MujocoRobot("stanchion", 4, ee1_sensor=QUIET, ee2_sensor=QUIET, seed=0)
    motion = robot.motion
    # the touch's point on the object (object frame; (0.021, -0.924, 0.108) m in EE1 on
    # the session-7 hand, which held the post 2 mm further along the jaw axis)
    point = motion.T_sensor_object().apply(np.array([[-0.0466, 0.0188, -0.0722]]))[0]
    d = np.array([-0.004, 1.0, 0.004])
    d /= np.linalg.norm(d)
    T = robot.T_world_ee1()
    start_w, d_w = T.apply((point - 0.06 * d)[None])[0], T.rotation.apply(d)
    motion.approach(start_w, d_w)
    tool_w = motion.engine.site_pose("a2_", "tool_center").translation_m
    np.testing.assert_allclose(tool_w + TOOL_RADIUS_M * d_w, start_w, atol=0.01)
    assert not motion._a2_touching()


def _route_starts(motion: Motion, monkeypatch: pytest.MonkeyPatch) -> list[np.ndarray]:
    """Record where each retract's route home starts (joint references, each (14,))."""
    starts: list[np.ndarray] = []
    route = motion._retract_route

    def recording(q0: np.ndarray, home: np.ndarray) -> list[np.ndarray] | None:
        starts.append(q0.copy())
        return route(q0, home)

    monkeypatch.setattr(motion, "_retract_route", recording)
    return starts


@pytest.mark.slow
def test_a_retract_with_nothing_held_or_touched_starts_its_routes_where_ee2_is(
    stanchion: MujocoRobot, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Nothing to back off from (a line given up at the edge of the reach went back to its
    start): the retract's routes start where EE2 is. Backing off unchecked along the last
    line first ran hand_truck g3's tool into the frame (seed 0, session 13)."""
    motion = stanchion.motion
    starts = _route_starts(motion, monkeypatch)
    q = motion.engine.q_ref.copy()
    assert not motion._a2_touching() and motion._push_hold is None
    motion.retract(np.array([0.0, 0.0, 1.0]), 0.12)
    np.testing.assert_array_equal(starts[0], q)


@pytest.mark.slow
def test_a_retract_with_the_arm_nearer_than_the_clearance_backs_off_first(
    stanchion: MujocoRobot, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Nothing held or touched, but the arm within the routes' clearance of the object (the
    planner says not clear; truss g0 of seed 1 after a guarded line that met the truss with
    its rod): the retract backs off before its routes start (no route home was clear from
    there, and the unchecked way back ran the rod into the truss)."""
    motion = stanchion.motion
    starts = _route_starts(motion, monkeypatch)
    monkeypatch.setattr(motion.planner, "valid", lambda q, clearance_m=None: False)
    q = motion.engine.q_ref.copy()
    assert not motion._a2_touching() and motion._push_hold is None
    motion.retract(np.array([0.0, 0.0, 1.0]), 0.12)
    assert float(np.max(np.abs(starts[0] - q))) > 0.01


@pytest.mark.slow
def test_a_retract_from_a_contact_backs_off_it_first(monkeypatch: pytest.MonkeyPatch) -> None:
    """After a guarded line that met the post, the retract backs off out of the contact
    (0.12 m back along the line) before its routes home start."""
    robot, d_w = _after_a_guarded_line()
    motion = robot.motion
    assert motion._a2_touching()
    starts = _route_starts(motion, monkeypatch)
    before = motion.engine.site_pose("a2_", "tool_center").translation_m
    robot.retract()
    backed = motion.ik.frame_pose(starts[0], "a2_tool_center").translation_m
    assert float((before - backed) @ d_w) > 0.1


@pytest.mark.slow
@pytest.mark.parametrize("clear", [True, False])
def test_an_approach_backs_off_a_free_line_that_ended_near_the_object(
    monkeypatch: pytest.MonkeyPatch, clear: bool
) -> None:
    """A free line may end with the arm nearer the object than the routes' clearance, and
    no route starts clear from there (seed-0 truss g2: every support push after such a
    shape probe was refused as unroutable): the next approach backs EE2 off along that
    line first, as it backs off a contact; an arm that is clear does not move."""
    robot = MujocoRobot("stanchion", 0, ee1_sensor=QUIET, ee2_sensor=QUIET, seed=3)
    T = robot.T_world_ee1()
    inv = T.inverse()
    d_w = np.array([0.0, -1.0, 0.0])
    start = inv.apply((_com_world(robot) - 0.3 * d_w)[None])[0]
    assert robot.guarded_move(start, inv.rotation.apply(d_w), 0.1, 5.0).outcome == "free"
    motion = robot.motion
    assert not motion._a2_touching()
    monkeypatch.setattr(motion, "_arm_clear", lambda: clear)
    before = motion.engine.site_pose("a2_", "tool_center").translation_m
    motion._leave_contact()
    after = motion.engine.site_pose("a2_", "tool_center").translation_m
    backed = float((before - after) @ d_w)
    if clear:
        assert abs(backed) < 1e-9
    else:  # the whole back-off (0.08 m), then 0.04 m more
        assert backed > 0.1


def _after_a_guarded_line() -> tuple[MujocoRobot, np.ndarray]:
    """The stanchion robot after one guarded line of EE2 that met the post (0.3 m out along
    world −y toward the COM); the line's direction (3,) in the world."""
    robot = MujocoRobot("stanchion", 0, ee1_sensor=QUIET, ee2_sensor=QUIET, seed=3)
    T = robot.T_world_ee1()
    inv = T.inverse()
    com_w = _com_world(robot)
    d_w = np.array([0.0, -1.0, 0.0])
    start = inv.apply((com_w - 0.3 * d_w)[None])[0]
    assert robot.guarded_move(start, inv.rotation.apply(d_w), 0.4, 5.0).outcome == "contact"
    return robot, d_w


@pytest.mark.slow
def test_an_approach_can_come_the_way_an_earlier_guarded_line_went() -> None:
    """A guarded line leaves its trace (joint samples 3 cm apart); an approach to a point
    on it is routed along that trace and ends with the sphere front there, clear of the
    object; an EE1 move forgets the traces (the object moved with it)."""
    from heftkit.sim.mujoco.cartesian import LINE_SAMPLE_M

    robot, d_w = _after_a_guarded_line()
    motion = robot.motion
    (trace,) = motion._lines
    fronts = np.array([p for p, _ in trace.samples])
    gaps = np.linalg.norm(np.diff(fronts, axis=0), axis=1)
    np.testing.assert_allclose(gaps, LINE_SAMPLE_M, atol=1e-9)
    target_w = fronts[len(fronts) // 2] + np.array([0.0, 0.0, 0.01])
    q_now = motion.engine.q_ref.copy()
    route = motion._earlier_line_route(q_now, target_w, d_w)
    assert route is not None
    assert motion._route_clear(q_now, route)
    end = motion.ik.frame_pose(route[-1], "a2_tool_center").translation_m
    np.testing.assert_allclose(end + TOOL_RADIUS_M * d_w, target_w, atol=3e-3)
    # nothing came near a point far off the line
    assert motion._earlier_line_route(q_now, target_w + np.array([0.0, 0.0, 0.2]), d_w) is None
    robot.retract()
    assert motion._lines  # EE2's own moves keep the traces
    robot.turn_wrist([0.05, 0.0, 0.0])
    assert motion._lines == []


@pytest.mark.slow
def test_an_approach_can_go_back_the_way_the_arm_went() -> None:
    """chair g0 of seed 0: a support push at the point a touch had reached was refused, no
    clear joint line leading from where EE2 was to that touch's line. The roadmap keeps
    every completed approach and guarded line; an approach to a point on an earlier line
    is routed along travelled edges, clear of the object, even with every other route
    family refused; an EE1 move forgets the roadmap (the object moved with it)."""
    robot, d_w = _after_a_guarded_line()
    motion = robot.motion
    assert len(motion._roadmap) >= 3  # the approach's waypoints and the line's samples
    robot.retract()
    (trace,) = motion._lines
    target_w = trace.samples[len(trace.samples) // 2][0]
    q_now = motion.engine.q_ref.copy()
    route = motion._roadmap_route(q_now, target_w, d_w)
    assert route is not None
    assert motion._route_clear(q_now, route)
    end = motion.ik.frame_pose(route[-1], "a2_tool_center").translation_m
    np.testing.assert_allclose(end + TOOL_RADIUS_M * d_w, target_w, atol=3e-3)
    # nowhere near anything travelled: no roadmap route
    assert motion._roadmap_route(q_now, target_w + np.array([0.0, 0.0, 0.5]), d_w) is None
    robot.turn_wrist([0.05, 0.0, 0.0])
    assert len(motion._roadmap) == 0


@pytest.mark.slow
def test_an_unroutable_start_is_approached_from_farther_back_on_its_line(
    stanchion: MujocoRobot, monkeypatch: pytest.MonkeyPatch
) -> None:
    motion = stanchion.motion
    com_w = _com_world(stanchion)
    d_w = np.array([0.0, -1.0, 0.0])
    start_w = com_w - 0.3 * d_w
    q_now = motion.engine.q_ref.copy()
    asked: list[np.ndarray] = []

    def only_backed_off(
        q0: np.ndarray, s_w: np.ndarray, d: np.ndarray, push_to_w: np.ndarray | None
    ) -> tuple:
        asked.append(s_w.copy())
        if float((start_w - s_w) @ d) < 0.05:
            raise ReachLimitError(f"no route to {s_w}")
        return [q_now], q_now

    monkeypatch.setattr(motion, "_route_to", only_backed_off)
    used = motion.approach(start_w, d_w)
    backs = [float((start_w - s) @ d_w) for s in asked]
    np.testing.assert_allclose(backs, [0.0, 0.04, 0.1], atol=1e-12)
    np.testing.assert_allclose(used, start_w - 0.1 * d_w, atol=1e-12)
    # a start whose backed-off line would pass through the object keeps its own refusal
    asked.clear()
    monkeypatch.setattr(motion, "_outside_object", lambda a, b: False)
    with pytest.raises(ReachLimitError, match="no route to"):
        motion.approach(start_w, d_w)
    assert len(asked) == 1


@pytest.mark.slow
def test_a_push_stops_on_the_whole_contact_force(
    stanchion: MujocoRobot, monkeypatch: pytest.MonkeyPatch
) -> None:
    """chair g4 of seed 0: 149 N along the push, 428 N of contact force on a steep face.
    The push does not press the whole force past max_push_force_n, and raises
    ForceLimitError when it ends short of its force along the line there, held where it
    is (the retract lets it go)."""
    motion = stanchion.motion
    cap = stanchion.cfg.max_push_force_n
    d_w = np.array([0.0, 0.0, 1.0])
    # the face pushes back mostly across the push: 10 N along it, cap + 5 N in all
    across = np.sqrt((cap + 5.0) ** 2 - 10.0**2)
    monkeypatch.setattr(motion, "_ee2_force_world", lambda: np.array([across, 0.0, -10.0]))
    with pytest.raises(ForceLimitError, match="whole contact force") as err:
        motion.press(d_w, 100.0)
    assert f"{cap + 5.0:.1f} N" in str(err.value)
    assert motion._push_hold is not None
    assert motion._push_hold[1] == pytest.approx(10.0)
    monkeypatch.undo()
    motion._push_hold = None


@pytest.mark.slow
def test_ik_passes_over_solutions_accept_rejects(stanchion: MujocoRobot) -> None:
    motion = stanchion.motion
    q = motion.engine.q_ref.copy()
    target = motion.ik.frame_pose(q, "a2_tool_center")
    lim = stanchion.cfg.joint_limit_rad
    first = motion.ik.solve_seeded(q, "a2_tool_center", target, lim, orientation=False)
    assert first is not None
    seen: list[np.ndarray] = []

    def not_first(sol: np.ndarray) -> bool:
        seen.append(sol.copy())
        return len(seen) > 1

    other = motion.ik.solve_seeded(
        q, "a2_tool_center", target, lim, orientation=False, accept=not_first
    )
    assert len(seen) == 2  # the first converged solution was passed over
    assert other is not None
    np.testing.assert_allclose(other, seen[1])
    assert (
        motion.ik.solve_seeded(
            q, "a2_tool_center", target, lim, orientation=False, accept=lambda s: False
        )
        is None
    )


@pytest.mark.slow
def test_a_push_line_into_the_object_would_run_the_rod_into_it(stanchion: MujocoRobot) -> None:
    """The line check tracks the sphere front as the push's ticks do (position only, the
    links kept off the object): a line that ends deep in the post takes the rod into it,
    a line ending short of the post keeps it clear."""
    motion = stanchion.motion
    motion._sync_object()
    com_w = _com_world(stanchion)
    d_w = np.array([0.0, -1.0, 0.0])
    start_w = com_w - 0.3 * d_w
    q = motion._start_ik(motion.engine.q_ref.copy(), start_w, d_w)
    assert q is not None
    assert motion._push_line_clear(q, start_w, start_w + 0.1 * d_w, d_w)
    assert not motion._push_line_clear(q, start_w, com_w + 0.15 * d_w, d_w)


@pytest.mark.slow
def test_a_push_start_is_chosen_so_the_rod_stays_clear_on_its_line(
    stanchion: MujocoRobot, monkeypatch: pytest.MonkeyPatch
) -> None:
    """seed-3 and seed-1 stanchion g4 (session 15): support pushes up under the base disc
    refused as the rod, angled up from the tool, met the rim. A start whose line keeps
    the rod clear is the same choice as before; one whose line does not is replaced by
    the first clear solution whose line does, where one converges."""
    motion = stanchion.motion
    motion._sync_object()
    com_w = _com_world(stanchion)
    d_w = np.array([0.0, -1.0, 0.0])
    start_w = com_w - 0.3 * d_w
    push_to_w = com_w - 0.2 * d_w
    q_now = motion.engine.q_ref.copy()
    plain = motion._start_ik(q_now, start_w, d_w)
    assert plain is not None
    np.testing.assert_array_equal(motion._start_ik(q_now, start_w, d_w, push_to_w), plain)
    checked: list[np.ndarray] = []

    def not_plain(q: np.ndarray, a_w: np.ndarray, b_w: np.ndarray, d: np.ndarray) -> bool:
        checked.append(q.copy())
        return not np.array_equal(q, plain)

    monkeypatch.setattr(motion, "_push_line_clear", not_plain)
    other = motion._start_ik(q_now, start_w, d_w, push_to_w)
    assert other is not None and not np.array_equal(other, plain)
    assert motion.planner.valid(other)
    np.testing.assert_array_equal(checked[0], plain)
    front = motion.ik.frame_pose(other, "a2_tool_center").translation_m + TOOL_RADIUS_M * d_w
    np.testing.assert_allclose(front, start_w, atol=3e-3)
    # no clear line from any solution: the first choice, as before
    monkeypatch.setattr(motion, "_push_line_clear", lambda q, a, b, d: False)
    np.testing.assert_array_equal(motion._start_ik(q_now, start_w, d_w, push_to_w), plain)
