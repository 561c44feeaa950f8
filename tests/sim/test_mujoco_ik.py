"""The arms' IK model: the reach bound that answers unreachable targets at once, and mink's
configuration with its debug-only limit check skipped."""

from __future__ import annotations

import mink
import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from heftkit.errors import ConfigError
from heftkit.sim.mujoco import ik as ik_module
from heftkit.sim.mujoco.config import MujocoConfig
from heftkit.sim.mujoco.engine import ARM_DOF
from heftkit.sim.mujoco.ik import IK_POSITION_TOL_M, ArmIK
from heftkit.sim.mujoco.scene import SceneSpec, build_mjcf
from heftkit.sim.objects import get_object
from heftkit.spatial import Transform

SITES = ("a1_sensor", "a2_tool_center")
LIMIT_RAD = MujocoConfig().joint_limit_rad


@pytest.fixture(scope="module")
def arm_ik() -> ArmIK:
    obj = get_object("pallet")
    far = Transform(Rotation.identity(), np.array([5.0, 0.0, 0.0]))
    model = mujoco.MjModel.from_xml_string(
        build_mjcf(SceneSpec(obj, far, 0.0, True), MujocoConfig())
    )
    return ArmIK(model, [f"obj_{i}" for i in range(len(obj.parts))], {})


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-LIMIT_RAD, LIMIT_RAD), min_size=2 * ARM_DOF, max_size=2 * ARM_DOF))
def test_no_joint_angles_put_a_site_beyond_its_reach_bound(arm_ik: ArmIK, q: list[float]) -> None:
    for site in SITES:
        anchor, reach = arm_ik.reach_bound(site)
        p = arm_ik.frame_pose(np.array(q), site).translation_m
        assert np.linalg.norm(p - anchor) <= reach + 1e-9


def test_the_reach_bound_is_the_stretched_arm_and_its_anchor_stays(arm_ik: ArmIK) -> None:
    rng = np.random.default_rng(0)
    for site in SITES:
        anchor, reach = arm_ik.reach_bound(site)
        far = max(
            np.linalg.norm(arm_ik.frame_pose(q, site).translation_m - anchor)
            for q in rng.uniform(-LIMIT_RAD, LIMIT_RAD, (400, 2 * ARM_DOF))
        )
        assert 0.8 * reach < far <= reach  # a bound, not far above what the arm reaches
        arm_ik.frame_pose(rng.uniform(-1.0, 1.0, 2 * ARM_DOF), site)  # any angles
        first = arm_ik.model.joint(f"{site[:3]}j1").id
        np.testing.assert_allclose(arm_ik.configuration.data.xanchor[first], anchor, atol=1e-12)


def test_a_target_beyond_reach_is_refused_without_a_solve(
    arm_ik: ArmIK, monkeypatch: pytest.MonkeyPatch
) -> None:
    anchor, reach = arm_ik.reach_bound("a2_tool_center")
    q = np.zeros(2 * ARM_DOF) + 0.1
    start = arm_ik.frame_pose(q, "a2_tool_center")
    direction = (start.translation_m - anchor) / np.linalg.norm(start.translation_m - anchor)
    beyond = Transform(start.rotation, anchor + (reach + 2 * IK_POSITION_TOL_M) * direction)
    within = Transform(start.rotation, anchor + (reach - 0.2) * direction)
    assert arm_ik.out_of_reach("a2_tool_center", beyond)
    assert not arm_ik.out_of_reach("a2_tool_center", within)
    solves: list[object] = []
    real = ArmIK.solve

    def counted(self: ArmIK, *args: object, **kwargs: object) -> object:
        solves.append(args)
        return real(self, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(ArmIK, "solve", counted)
    assert arm_ik.solve_seeded(q, "a2_tool_center", beyond, LIMIT_RAD) is None
    assert solves == []
    # every seed fails there too: the bound only skips the work, not an answer
    monkeypatch.setattr(ArmIK, "out_of_reach", lambda self, site, target: False)
    assert arm_ik.solve_seeded(q, "a2_tool_center", beyond, LIMIT_RAD) is None
    assert len(solves) == 1 + ik_module._IK_RESTARTS


def test_the_configuration_still_raises_when_asked_to_break(arm_ik: ArmIK) -> None:
    cfg = arm_ik.configuration
    q = np.zeros(2 * ARM_DOF)
    q[0] = LIMIT_RAD + 0.5
    cfg.update(q)
    cfg.check_limits(safety_break=False)  # only logged by mink: skipped
    with pytest.raises(mink.NotWithinConfigurationLimits):
        cfg.check_limits(safety_break=True)


def test_a_site_moved_by_other_joints_has_no_reach_bound() -> None:
    model = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><body><joint type="slide"/><geom size="0.1"/>'
        '<site name="tip"/></body></worldbody></mujoco>'
    )
    with pytest.raises(ConfigError, match=r"site 'tip' must be moved by hinge joints alone"):
        ArmIK(model, [], {}).reach_bound("tip")
