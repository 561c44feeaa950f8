"""The MuJoCo sweep backend: registered for --sim, classifies its robot's errors."""

from __future__ import annotations

import dataclasses
import math

import pytest

from heftkit.cli.reproduce import SIMULATORS, load_backend
from heftkit.sweep.mujoco import MUJOCO, _classify, _setup_failure
from heftkit.sweep.spec import TrialSpec


def _spec() -> TrialSpec:
    return TrialSpec("stanchion", 0, 0, "heftkit", False)


def test_backend_is_registered_for_the_cli() -> None:
    assert "mujoco" in SIMULATORS
    assert load_backend("mujoco") is MUJOCO
    assert "stanchion" in MUJOCO.object_names()


def test_a_setup_failure_is_a_classified_failure_row() -> None:
    out = _setup_failure(_spec(), "collision", "the robot touches the object: torso_g1")
    assert out.result.outcome == "failure"
    assert out.result.failure_reason == "collision"
    assert "torso_g1" in out.result.failure_detail
    assert math.isnan(out.result.ee1_reduction_pct)


@pytest.mark.parametrize(
    ("detail", "reason"),
    [
        ("the robot reported GraspSlipError: slip: the object moved 12 mm", "slip"),
        ("the robot reported RobotError: driver fault", "robot_error"),
    ],
)
def test_the_robots_slip_error_is_scored_as_a_slip(detail: str, reason: str) -> None:
    base = _setup_failure(_spec(), "robot_error", detail).result
    assert _classify(dataclasses.replace(base, failure_detail=detail), 0.2).failure_reason == reason


def test_an_injected_slip_caught_by_the_robot_gets_its_detection_delay() -> None:
    detail = "the robot reported GraspSlipError: slip: the object moved 12 mm"
    base = _setup_failure(_spec(), "robot_error", detail).result
    injected = _classify(dataclasses.replace(base, slip_injected=True), 0.25)
    assert injected.slip_detected_s == pytest.approx(0.25)
    clean = _classify(dataclasses.replace(base, slip_injected=False), 0.25)
    assert math.isnan(clean.slip_detected_s)


def test_an_injected_slip_is_scheduled_inside_the_first_probe_dwells(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import heftkit.behaviour as behaviour
    import heftkit.sweep.mujoco as backend
    from heftkit.behaviour.events import EventLog

    calls: list[tuple[float, float]] = []

    class _Stop(Exception):
        pass

    class _Robot:
        time_s = 2.5

        def inject_slip(self, t_s: float, *, grip_share: float) -> None:
            calls.append((t_s, grip_share))

    def _raise(*args: object, **kwargs: object) -> None:
        raise _Stop  # the behaviour itself is not under test here

    monkeypatch.setattr(backend, "_build", lambda spec, events: _Robot())
    monkeypatch.setattr(behaviour, "run_behaviour", _raise)
    with pytest.raises(_Stop):
        backend.run_trial(dataclasses.replace(_spec(), slip_injected=True), EventLog())
    # the statics backend's slip start, counted from the behaviour's start (the set-up and
    # lift take ~2.5 s of robot clock in MuJoCo), and a weakened but not dropped grip
    assert calls == [(2.5 + backend.SLIP_START_S, backend.SLIP_GRIP_SHARE)]
    assert 0.0 < backend.SLIP_GRIP_SHARE < 1.0
    calls.clear()
    with pytest.raises(_Stop):
        backend.run_trial(_spec(), EventLog())
    assert calls == []
