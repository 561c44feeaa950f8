"""The heftkit policy's stops (heftkit.behaviour.policy)."""

from __future__ import annotations

import pytest


def test_a_pass_after_the_touch_cap_was_spent_says_so(monkeypatch: pytest.MonkeyPatch) -> None:
    """After a slip the trial probes the shape anew; with its touch cap already spent it
    makes no touch, and the stop says that (it said "none of the first 12 touches met the
    object" of touches that had met it before the slip: MuJoCo pallet g0, seed 0)."""
    from doubles import box_robot

    import heftkit.behaviour.policy as policy
    from heftkit.behaviour.config import BehaviourConfig
    from heftkit.behaviour.events import EventLog
    from heftkit.behaviour.trial import Trial, TrialStop

    cfg = BehaviourConfig()
    trial = Trial(box_robot(), cfg, EventLog())
    trial.touches = cfg.max_touches  # every touch spent before the slip
    monkeypatch.setattr(policy, "com_probe", lambda trial, n: None)
    monkeypatch.setattr(policy, "return_to_lift", lambda trial: None)
    monkeypatch.setattr(policy, "initial_shape_probes", lambda trial: 0)
    with pytest.raises(TrialStop) as stop:
        policy.run_heftkit(trial)
    assert stop.value.reason == "shape_not_confident"
    assert f"touch cap ({cfg.max_touches}" in stop.value.detail
    assert "none of the first" not in stop.value.detail
