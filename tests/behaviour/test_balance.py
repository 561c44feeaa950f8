"""Balancing at one support point (heftkit.behaviour.balance) on a scripted linear rig."""

from __future__ import annotations

from typing import Any

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from heftkit.behaviour.balance import _command, balance_at, with_reading
from heftkit.behaviour.config import BalanceConfig
from heftkit.behaviour.readings import WrenchSummary
from heftkit.behaviour.robot import PushResult, RobotLimits

UP = np.array([0.0, 0.0, 1.0])


def limits(ee2_max_force_n: float = 150.0) -> RobotLimits:
    return RobotLimits(
        gravity_world_mps2=np.array([0.0, 0.0, -9.81]),
        ee1_max_force_n=600.0,
        ee1_max_torque_nm=200.0,
        ee2_max_force_n=ee2_max_force_n,
        ee2_max_torque_nm=100.0,
        max_wrist_turn_rad=0.8,
        max_guarded_distance_m=1.5,
        min_contact_force_n=1.0,
        sample_rate_hz=100.0,
        ee2_friction_coeff=0.5,
    )


class Rig:
    """EE1 holds ``weight_n`` straight down with no torque (the support under the COM);
    EE2's push of ``s`` along up takes ``s`` off EE1. The force control reaches ``gain``
    times its command; ``drift_n`` is added to EE2's reading at the scripted reads."""

    def __init__(self, weight_n: float, gain: float = 1.0, drift: dict[int, float] | None = None):
        self.weight_n = weight_n
        self.gain = gain
        self.drift = drift or {}
        self.s = 0.0
        self.reads = 0
        self.commands: list[float] = []
        self.events: list[tuple[str, dict[str, Any]]] = []

    @property
    def limits(self) -> RobotLimits:
        return limits()

    def push(self, point_m: np.ndarray, direction: np.ndarray, force_n: float) -> PushResult:
        assert force_n <= self.limits.ee2_max_force_n  # the robot's own ForceLimitError
        self.commands.append(force_n)
        self.s = self.gain * force_n
        return PushResult(point_m, self.s, True)

    def read(self, duration_s: float = 0.8) -> WrenchSummary:
        extra = self.drift.get(self.reads, 0.0)
        self.reads += 1
        return WrenchSummary(
            t_s=float(self.reads),
            f1_n=np.array([0.0, 0.0, self.weight_n - self.s]),
            tau1_nm=np.zeros(3),
            f2_n=np.array([0.0, 0.0, self.s + extra]),
            tau2_nm=np.zeros(3),
            n_valid=100,
        )

    def emit(self, kind: str, **data: Any) -> None:
        self.events.append((kind, data))


def run(rig: Rig, force_n: float, **kw: Any) -> Any:
    before = rig.read()
    return balance_at(
        rig, np.zeros(3), UP, force_n, before, rig.weight_n, BalanceConfig(), 0.8, **kw
    )


def test_a_push_short_of_its_command_is_commanded_past_it_to_the_models_force() -> None:
    # 310 N: the band needs >= 137.8 N of the 142.5 N cap; the arm reaches 92 % of a command
    rig = Rig(310.0, gain=0.92)
    out = run(rig, 140.0)
    assert out.shared, out.detail
    assert max(rig.commands) > 142.5  # commanded beyond the model's force to reach it
    assert max(rig.commands) <= 150.0  # never past the hand's limit
    assert 137.8 <= out.force_n <= 142.5
    assert out.command_n == rig.commands[-1]
    assert len(out.forces_n) == len(out.readings) == out.pushes


def test_an_exact_force_control_gets_the_models_force_unchanged() -> None:
    rig = Rig(310.0, gain=1.0)
    out = run(rig, 140.0)
    assert out.shared
    assert rig.commands[-1] <= 142.5  # no correction: the model's force itself


def test_a_cap_short_of_the_band_is_a_force_limit_not_a_loop() -> None:
    rig = Rig(400.0, gain=0.92)  # the band needs 178 N
    out = run(rig, 140.0)
    assert not out.shared
    assert out.reason in {"force_limit", "not_converged"}
    assert "cannot reach" in out.detail or "stays at 150.0 N" in out.detail
    assert out.pushes <= BalanceConfig().max_iterations


def test_a_balance_goes_on_from_an_earlier_ones_pushes_and_a_drifted_reading() -> None:
    rig = Rig(200.0, gain=1.0, drift={2: 40.0})  # read 0: before; 1: push; 2: verify
    first = run(rig, 100.0)
    assert first.shared  # 100 N on 200 N: ratio 1
    drifted = rig.read()
    n1, n2 = drifted.norms(rig.limits, "paper")
    assert n2 / n1 > 1.25  # the verification left the band
    again = balance_at(
        rig,
        np.zeros(3),
        UP,
        100.0,
        rig.read(),
        200.0,
        BalanceConfig(),
        0.8,
        history=with_reading(first, drifted),
    )
    assert again.shared
    assert rig.commands[-1] != 100.0  # a new force from the model, not the old one again
    assert len(again.forces_n) == len(first.forces_n) + 1 + again.pushes


@given(
    target=st.floats(2.0, 150.0),
    commanded=st.floats(2.0, 150.0),
    reached=st.floats(0.0, 200.0),
)
def test_the_command_never_passes_the_cap_and_is_the_target_when_reached(
    target: float, commanded: float, reached: float
) -> None:
    c = _command(target, commanded, reached, 150.0)
    assert c <= max(150.0, target)
    assert _command(target, commanded, commanded, 150.0) == target
    if reached > 0 and abs(reached - commanded) > 0.25:
        assert np.isclose(c, min(target * commanded / reached, 150.0))


def test_a_force_limit_says_what_was_measured_at_the_last_push() -> None:
    rig = Rig(400.0)  # the band needs 178 N of the 142.5 N cap
    out = run(rig, 140.0)
    assert out.reason == "force_limit"
    assert "below 142 N" in out.detail
    assert "measured 0.54 and EE1 35 % lower at 140 N" in out.detail


def test_a_rise_of_ee1s_load_reads_as_higher_not_a_negative_lower() -> None:
    from heftkit.behaviour.balance import _change_text

    assert _change_text(0.35) == "35 % lower"
    assert _change_text(-0.87) == "87 % higher"
    assert _change_text(0.0) == "0 % lower"


class SlidingRig(Rig):
    """The rig, where the hand slides along the surface on the first push (a robot that
    reports it: ``PushResult.slid``) and comes to rest 0.2 m along it."""

    def push(self, point_m: np.ndarray, direction: np.ndarray, force_n: float) -> PushResult:
        self.commands.append(force_n)
        self.s = 0.4 * force_n
        return PushResult(point_m + 0.2 * direction, self.s, True, slid=True)


def test_a_push_that_slid_along_the_surface_fails_the_point_without_a_reading() -> None:
    """MuJoCo seed-0 hand_truck g3: the push ran 0.21 m up a bar, jammed on the frame and
    loaded EE1 87 % more; balancing went on from that reading's model."""
    rig = SlidingRig(weight_n=200.0)
    out = run(rig, 100.0)
    assert not out.shared
    assert out.reason == "lost_contact"
    assert "slid along the surface" in out.detail
    assert rig.commands == [100.0]  # no second push at the point
    assert rig.reads == 1  # only the reading before: none taken on the slid push
    assert out.forces_n == ()
