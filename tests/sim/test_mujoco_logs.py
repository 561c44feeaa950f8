"""MuJoCo logs: the dwell schedule, ``simulate-log --sim mujoco`` and the estimator on them."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from heftkit.cli import main
from heftkit.errors import ConfigError
from heftkit.estimation import JointPayloadEstimator
from heftkit.io._wrench_log import read_wrench_log
from heftkit.sim.mujoco.logs import MujocoLogSchedule


@settings(max_examples=30, deadline=None)
@given(
    st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).filter(
        lambda v: np.linalg.norm(v) > 0.1
    ),
    st.integers(2, 9),
)
def test_turns_tilt_gravity_by_the_tilt(g: list[float], n_poses: int) -> None:
    sched = MujocoLogSchedule(n_poses=n_poses, tilt_deg=20.0)
    turns = sched.turns_ee1_rad(np.asarray(g))
    assert len(turns) == n_poses - 1
    g_unit = np.asarray(g) / np.linalg.norm(g)
    for rv in turns:
        assert np.linalg.norm(rv) == pytest.approx(np.deg2rad(20.0))
        assert abs(rv @ g_unit) < 1e-9  # about an axis perpendicular to gravity


def test_schedule_rejects_a_single_pose() -> None:
    with pytest.raises(ConfigError, match="n_poses must be >= 2, got 1"):
        MujocoLogSchedule(n_poses=1)


@pytest.mark.slow
def test_simulate_log_mujoco_is_estimated_to_the_issue_tolerance(tmp_path: Path) -> None:
    log, truth = tmp_path / "log.csv", tmp_path / "truth.json"
    argv = ["simulate-log", "--sim", "mujoco", "--object", "stanchion", "--dwell-s", "2"]
    assert main([*argv, "--out", str(log), "--truth", str(truth)]) == 0
    t = json.loads(truth.read_text())
    samples = read_wrench_log(log)
    assert len(samples) == t["n_samples"] == 5 * 200
    est = JointPayloadEstimator().fit(samples).estimate_
    assert abs(est.mass_kg - t["mass_kg"]) / t["mass_kg"] < 0.003
    # the truth moves in the hand over the log (the friction grip): within 3 mm of each
    # dwell's COM, and the in-hand motion itself stays small
    per_dwell = np.asarray(t["com_per_dwell_m"])
    assert np.max(np.linalg.norm(per_dwell - est.com_m, axis=1)) < 0.003
    assert t["com_displacement_m"] < 0.003
