"""Slip watch: a persistent change is a slip within 0.5 s; noise, drift and a kick are not."""

from __future__ import annotations

import numpy as np
import pytest
from doubles import Kick, Slip, box_robot

from heftkit.behaviour import SlipConfig
from heftkit.behaviour.slip import SlipWatch


def _watch_dwells(robot: object, watch: SlipWatch, n: int, dwell_s: float = 1.0) -> list[float]:
    hits = []
    for _ in range(n):
        ev = watch.feed(robot.read_wrenches(dwell_s))  # type: ignore[attr-defined]
        if ev is not None:
            hits.append(ev.t_s)
            watch.reset()
    return hits


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_no_alarm_on_clean_stream_with_drift_and_kick(seed: int) -> None:
    kick = Kick(2.3, 0.2, np.array([0.0, 9.0, 0.0]), np.array([40.0, 0.0, 0.0]))
    robot = box_robot(seed=seed, drift_f_n_per_s=0.05, drift_t_nm_per_s=0.01, kicks=[kick])
    watch = SlipWatch(SlipConfig())
    assert _watch_dwells(robot, watch, 6) == []


@pytest.mark.parametrize("start", [1.4, 2.55, 3.9])
def test_slip_detected_within_half_a_second(start: float) -> None:
    robot = box_robot(slip=Slip(start, 0.3, np.array([np.deg2rad(6.0), 0.0, 0.0])))
    watch = SlipWatch(SlipConfig())
    hits = _watch_dwells(robot, watch, 5)
    assert hits, "slip not detected"
    assert start < hits[0] <= start + 0.5


def test_disabled_watch_never_fires() -> None:
    robot = box_robot(slip=Slip(0.5, 0.2, np.array([0.2, 0.0, 0.0])))
    watch = SlipWatch(SlipConfig(enabled=False))
    assert _watch_dwells(robot, watch, 3) == []


def test_com_jump() -> None:
    watch = SlipWatch(SlipConfig())
    cov = np.eye(3) * 1e-6
    assert watch.com_jump(np.zeros(3), cov, np.array([0.05, 0.0, 0.0]), 1.0) is not None
    # small in metres
    assert watch.com_jump(np.zeros(3), cov, np.array([0.01, 0.0, 0.0]), 1.0) is None
    # large but within the earlier estimate's own uncertainty
    assert watch.com_jump(np.zeros(3), np.eye(3) * 0.01, np.array([0.05, 0.0, 0.0]), 1.0) is None
    # a later estimate that lost an axis (std 1 m along the jump) is consistent, not a slip
    lost = np.diag([1.0, 1e-6, 1e-6])
    com = np.array([0.5, 0.0, 0.0])
    assert watch.com_jump(np.zeros(3), cov, com, 1.0) is not None
    assert watch.com_jump(np.zeros(3), cov, com, 1.0, cov_after_m2=lost) is None
