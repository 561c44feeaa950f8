"""Trial plans: every object × grasp × policy, one slipping grasp per object, fixed order."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from heftkit.errors import ConfigError
from heftkit.sweep.spec import ObjectSource, TrialSpec, plan_trials, slip_grasp


def test_plan_covers_every_grasp_and_policy_in_order() -> None:
    plan = plan_trials([ObjectSource("a", 3), ObjectSource("b", 2)], seed=4)
    assert [s.key for s in plan[:4]] == [
        ("a", 0, 4, "heftkit"),
        ("a", 0, 4, "symmetric"),
        ("a", 1, 4, "heftkit"),
        ("a", 1, 4, "symmetric"),
    ]
    assert len(plan) == 10
    assert plan[0].name == "a_g0_s4_heftkit"


def test_one_slipping_grasp_per_object_shared_by_the_policies() -> None:
    plan = plan_trials([ObjectSource("a", 5), ObjectSource("b", 4)], seed=1)
    for obj in ("a", "b"):
        slipping = {(s.grasp, s.policy) for s in plan if s.object == obj and s.slip_injected}
        (grasp,) = {g for g, _ in slipping}
        assert slipping == {(grasp, "heftkit"), (grasp, "symmetric")}


def test_grasps_cap_and_slip_off() -> None:
    plan = plan_trials(
        [ObjectSource("a", 5)], max_grasps=2, policies=("heftkit",), inject_slip=False
    )
    assert [s.grasp for s in plan] == [0, 1]
    assert not any(s.slip_injected for s in plan)


@given(st.text(min_size=1, max_size=12), st.integers(1, 9), st.integers(0, 10**6))
def test_slip_grasp_is_a_valid_index_and_stable(name: str, n: int, seed: int) -> None:
    g = slip_grasp(name, n, seed)
    assert 0 <= g < n
    assert g == slip_grasp(name, n, seed)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"max_grasps": 0}, "--grasps must be >= 1, got 0"),
        ({"policies": ("greedy",)}, "unknown policy 'greedy'; valid: heftkit, symmetric"),
        ({"policies": ()}, "at least one policy"),
    ],
)
def test_bad_plans_raise(kwargs: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        plan_trials([ObjectSource("a", 2)], **kwargs)


def test_duplicate_objects_and_bad_specs_raise() -> None:
    with pytest.raises(ConfigError, match="unique, got a twice"):
        plan_trials([ObjectSource("a", 2), ObjectSource("a", 3)])
    with pytest.raises(ConfigError, match="no grasp"):
        ObjectSource("a", 0)
    with pytest.raises(ConfigError, match="policy"):
        TrialSpec("a", 0, 0, "nope", False)


def test_a_one_grasp_sweep_keeps_its_trials_clean() -> None:
    # With --grasps 1 every trial used to be the object's injected-slip trial, so the short
    # sweep measured no support at all.
    objects = [ObjectSource("a", 5), ObjectSource("b", 4)]
    one = plan_trials(objects, max_grasps=1)
    assert one and not any(s.slip_injected for s in one)
    two = plan_trials(objects, max_grasps=2)
    assert {s.object for s in two if s.slip_injected} == {"a", "b"}
