"""The Robot conformance check passes the statics robot and catches broken drivers."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import ArrayLike

from heftkit.behaviour.robot import SensorStream, WrenchStream
from heftkit.sim.conformance import check_robot
from heftkit.sim.objects import get_object
from heftkit.sim.statics import StaticsRobot


@pytest.mark.parametrize(("name", "grasp"), [("box", 0), ("chair", 1), ("pallet", 0)])
def test_the_statics_robot_conforms(name: str, grasp: int) -> None:
    report = check_robot(StaticsRobot(get_object(name), grasp, seed=2))
    report.raise_if_failed()
    assert len(report.checks) >= 20


class _XYZWQuaternions(StaticsRobot):
    """A broken driver: quaternions in scipy's (x, y, z, w) order."""

    def read_wrenches(self, duration_s: float) -> WrenchStream:
        w = super().read_wrenches(duration_s)
        q = np.roll(w.ee1.quat_world_sensor_wxyz, -1, axis=1)
        return WrenchStream(w.t_s, SensorStream(w.ee1.force_n, w.ee1.torque_nm, q), w.ee2)


class _FreeFromInside(StaticsRobot):
    """A broken driver: a guarded move that starts inside reports a free path."""

    def guarded_move(
        self,
        start_ee1_m: ArrayLike,
        direction_ee1: ArrayLike,
        max_distance_m: float,
        contact_force_n: float,
    ):  # type: ignore[no-untyped-def]
        from heftkit.behaviour.robot import GuardedMove
        from heftkit.errors import CollisionError

        try:
            return super().guarded_move(start_ee1_m, direction_ee1, max_distance_m, contact_force_n)
        except CollisionError:
            s = np.asarray(start_ee1_m, dtype=float)
            return GuardedMove("free", s, s + max_distance_m * np.asarray(direction_ee1), None)


@pytest.mark.parametrize(
    ("cls", "failed"),
    [
        (_XYZWQuaternions, "EE1 force is the load on the sensor along gravity"),
        (_FreeFromInside, "a start inside the object raises CollisionError"),
    ],
)
def test_broken_drivers_fail_the_named_check(cls: type[StaticsRobot], failed: str) -> None:
    report = check_robot(cls(get_object("box"), 0, seed=2))
    assert not report.ok
    assert any(c.name.startswith(failed) for c in report.failures)
    with pytest.raises(AssertionError, match="does not conform"):
        report.raise_if_failed()
