"""EE2's joint-space planner (OMPL RRTConnect, MuJoCo collision checks) on a small scene: a
two-link planar arm beside a mocap obstacle."""

from __future__ import annotations

import subprocess
import sys
import time
from itertools import pairwise
from typing import Any

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from heftkit.errors import InvalidValueError, ReachLimitError
from heftkit.sim.mujoco.joint_planner import END_SLACK_RAD, JointPlanner
from heftkit.spatial import Transform

CLEARANCE_M = 0.005
STEP_RAD = 0.01
LIMIT_RAD = 2.5

#: Link 1 (0.6 m) and link 2 (0.6 m) of a planar arm turning about z at the origin; the
#: obstacle (the mocap "object") a small box 1.0 m out along x: the arm's tip (1.2 m) sweeps
#: through it when the arm swings past x stretched out, folded it passes under.
_XML = f"""
<mujoco>
  <worldbody>
    <geom name="torso_g0" type="box" size="0.05 0.05 0.05" pos="-0.3 0 0"/>
    <body name="link1">
      <joint name="j1" type="hinge" axis="0 0 1"/>
      <geom name="l1" type="capsule" fromto="0.08 0 0 0.6 0 0" size="0.02"
            margin="{CLEARANCE_M}"/>
      <body name="link2" pos="0.6 0 0">
        <joint name="j2" type="hinge" axis="0 0 1"/>
        <geom name="l2" type="capsule" fromto="0.05 0 0 0.6 0 0" size="0.02"
              margin="{CLEARANCE_M}"/>
      </body>
    </body>
    <body name="object" mocap="true" pos="1.0 0 0">
      <geom name="obj_0" type="box" size="0.04 0.04 0.1"/>
    </body>
  </worldbody>
</mujoco>
"""


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(_XML)


def _planner(
    model: mujoco.MjModel, *, seed: int = 3, max_checks: int = 200_000, time_s: float = 30.0
) -> JointPlanner:
    return JointPlanner(
        model,
        dofs=slice(0, 2),
        moving_geoms=["l1", "l2"],
        object_geoms=["obj_0"],
        robot_geoms=["torso_g0"],
        q_rest=np.zeros(2),
        clearance_m=CLEARANCE_M,
        max_step_rad=STEP_RAD,
        joint_limit_rad=LIMIT_RAD,
        max_checks=max_checks,
        time_s=time_s,
        seed=seed,
    )


def _clear_by_mj_collision(model: mujoco.MjModel, q: np.ndarray) -> bool:
    """Independent check on the scene's own model: no arm-obstacle contact nearer than the
    clearance (the arm's geoms carry it as their margin)."""
    data = mujoco.MjData(model)
    data.qpos[:] = q
    mujoco.mj_forward(model, data)
    arm = {model.geom("l1").id, model.geom("l2").id}
    for c in data.contact[: data.ncon]:
        if (c.geom1 in arm) != (c.geom2 in arm) and c.dist < CLEARANCE_M:
            return False
    return True


def _states(q0: np.ndarray, path: list[np.ndarray]) -> list[np.ndarray]:
    out = [q0]
    for a, b in pairwise([q0, *path]):
        n = max(int(np.ceil(float(np.max(np.abs(b - a))) / STEP_RAD)), 1)
        out += [a + (k / n) * (b - a) for k in range(1, n + 1)]
    return out


def test_the_planner_goes_around_the_obstacle_and_every_state_is_clear(
    model: mujoco.MjModel,
) -> None:
    planner = _planner(model)
    q0, q1 = np.array([-0.5, 0.0]), np.array([0.5, 0.0])
    # the straight swing runs the tip through the box
    assert not planner.line_clear(q0, q1)
    assert not _clear_by_mj_collision(model, np.array([0.0, 0.0]))
    path = planner.plan(q0, q1)
    assert np.array_equal(path[-1], q1)
    states = _states(q0, path)
    assert all(_clear_by_mj_collision(model, q) for q in states)
    # it went around: some state folds the elbow away from the straight swing
    assert max(abs(q[1]) for q in states) > 0.1
    assert planner.stats[-1].solved and planner.stats[-1].waypoints == len(path)


def test_a_goal_no_path_reaches_is_refused_within_the_check_budget(
    model: mujoco.MjModel,
) -> None:
    # the box moved in to 0.3 m blocks the first link at 0 rad, and within ±2.5 rad it
    # cannot go round the other way: the two halves of the joint space are disconnected
    planner = _planner(model, max_checks=3000)
    planner.set_object_pose(Transform(Rotation.identity(), np.array([0.3, 0.0, 0.0])))
    assert not planner.valid(np.array([0.0, 2.0]))
    with pytest.raises(ReachLimitError, match=r"found within 3000 validity checks"):
        planner.plan(np.array([-1.2, 0.0]), np.array([1.2, 0.0]))
    stats = planner.stats[-1]
    assert not stats.solved
    # it searched its whole budget (not stopped by the 30 s backstop), and no further than
    # one planner iteration's checks past it
    assert 3000 <= stats.checks < 3000 + 200
    assert stats.time_s < 30.0


def test_the_budget_is_a_count_so_a_slow_machine_gets_the_same_answer(
    model: mujoco.MjModel, monkeypatch: pytest.MonkeyPatch
) -> None:
    # the same seeded refusal on a fast and on a slowed machine (every check 2 ms): the
    # same checks, so a loaded machine refuses (and finds) the routes an idle one does
    def refused(planner: JointPlanner) -> int:
        planner.set_object_pose(Transform(Rotation.identity(), np.array([0.3, 0.0, 0.0])))
        with pytest.raises(ReachLimitError):
            planner.plan(np.array([-1.2, 0.0]), np.array([1.2, 0.0]))
        return planner.stats[-1].checks

    fast = refused(_planner(model, seed=5, max_checks=400))
    slow_planner = _planner(model, seed=5, max_checks=400)
    check = slow_planner.valid_between

    def slowed(*args: Any, **kwargs: Any) -> bool:
        time.sleep(0.002)
        return check(*args, **kwargs)

    monkeypatch.setattr(slow_planner, "valid_between", slowed)
    slow = refused(slow_planner)
    assert slow == fast >= 400
    assert slow_planner.stats[-1].time_s > 400 * 0.002


def test_the_same_seed_plans_the_same_path(model: mujoco.MjModel) -> None:
    q0, q1 = np.array([-0.5, 0.0]), np.array([0.5, 0.0])
    a = _planner(model, seed=11).plan(q0, q1)
    b = _planner(model, seed=11).plan(q0, q1)
    assert len(a) == len(b)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


def test_bad_settings_are_refused_with_the_value(model: mujoco.MjModel) -> None:
    with pytest.raises(InvalidValueError, match=r"max_step_rad must be > 0, got 0\.0"):
        JointPlanner(
            model,
            dofs=slice(0, 2),
            moving_geoms=["l1", "l2"],
            object_geoms=["obj_0"],
            robot_geoms=[],
            q_rest=np.zeros(2),
            clearance_m=CLEARANCE_M,
            max_step_rad=0.0,
            joint_limit_rad=LIMIT_RAD,
            max_checks=1000,
            time_s=1.0,
            seed=0,
        )


@settings(max_examples=12, deadline=None)
@given(
    st.floats(-2.4, -0.4),
    st.floats(-2.4, 2.4),
    st.floats(0.4, 2.4),
    st.floats(-2.4, 2.4),
    st.integers(0, 1000),
)
def test_paths_keep_joint_limits_and_the_exact_start_and_goal(
    a1: float, a2: float, b1: float, b2: float, seed: int
) -> None:
    model = mujoco.MjModel.from_xml_string(_XML)
    planner = _planner(model, seed=seed)
    q0, q1 = np.array([a1, a2]), np.array([b1, b2])
    if not (planner.valid(q0) and planner.valid(q1)):
        return
    path = planner.plan(q0, q1)
    assert np.array_equal(path[-1], q1)
    states = np.array(_states(q0, path))
    assert np.array_equal(states[0], q0)
    assert np.all(np.abs(states) <= LIMIT_RAD)
    assert all(planner.valid_between(q, (q0, q1)) for q in states)


def test_the_cli_does_not_import_ompl_to_start() -> None:
    code = (
        "import sys; import heftkit.cli as c; c.build_parser(); import heftkit.sim.logs; "
        "print('ompl' in sys.modules, 'heftkit.sim.mujoco.joint_planner' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


def test_a_goal_nearer_than_the_clearance_but_free_is_planned(model: mujoco.MjModel) -> None:
    """A push starts with the tool millimetres off the surface: within END_SLACK_RAD of a
    route's end a state need only be free of contact."""
    planner = _planner(model)
    goal = None
    for theta in np.arange(0.5, 0.0, -0.0005):
        q = np.array([theta, 0.0])
        if not planner.valid(q):
            goal = q
            break
    assert goal is not None and planner.valid(goal, 0.0)
    start = np.array([-0.5, 0.0])
    path = planner.plan(start, goal)
    assert np.array_equal(path[-1], goal)
    # away from the ends every state keeps the whole clearance
    for q in _states(start, path):
        if min(np.max(np.abs(q - goal)), np.max(np.abs(q - start))) > END_SLACK_RAD:
            assert planner.valid(q)
