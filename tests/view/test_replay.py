"""From event logs to frames: the replay rebuilds exactly the touches the behaviour recorded,
the COM, gravity, support and both hands; a reproduce folder loads by trial name."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from view_trial import TRIAL

from heftkit.behaviour.events import read_events
from heftkit.errors import ConfigError, DataFormatError
from heftkit.sweep.runner import event_log_path
from heftkit.sweep.trace import TrialTrace
from heftkit.view.replay import (
    NO_PARTICLES_NOTE,
    STANDARD_GRAVITY_MPS2,
    SceneBuilder,
    list_trials,
    load_trial,
    replay_frames,
)


def test_replay_rebuilds_the_behaviours_touches_and_estimate(trial_dir: Path) -> None:
    events = read_events(event_log_path(trial_dir, TRIAL))
    trace = TrialTrace.from_events(events, "log")
    assert len(trace.contacts_m) >= 2  # the trial touched the object
    last = replay_frames(events)[-1]
    np.testing.assert_allclose(last.contacts_m, trace.contacts_m)
    np.testing.assert_allclose(last.normals, trace.normals)
    np.testing.assert_allclose(last.free_m, trace.free_m)
    est = [e for e in events if e["kind"] == "estimate"][-1]
    np.testing.assert_allclose(last.com_m, est["com_m"])
    np.testing.assert_allclose(np.sqrt(np.diag(last.com_cov_m2)), est["com_std_m"])
    assert last.mass_kg == pytest.approx(est["mass_kg"])
    assert last.ee2_position_m is not None and last.ee2_wxyz is not None


def _events() -> list[dict]:
    f1 = [-240.0, 0.0, 0.0]
    return [
        {"t_s": 0.0, "kind": "start", "state": "start"},
        {"t_s": 0.0, "kind": "state", "state": "lift", "previous": "start"},
        {"t_s": 1.5, "kind": "wrenches", "state": "lift", "f1_n": f1, "tau1_nm": [0, -40.0, 0],
         "f2_n": [0, 0, 0], "tau2_nm": [0, 0, 0]},
        {"t_s": 1.5, "kind": "estimate", "state": "lift", "mass_kg": 24.5, "mass_std_kg": 0.5,
         "com_m": [0, 0, 0.17], "com_std_m": [1.0, 0.002, 0.004]},
        {"t_s": 2.0, "kind": "touch_start", "state": "shape_probe", "start_m": [0.5, 0, 0.3],
         "direction": [0, 0, -1.0], "max_distance_m": 0.3},
        {"t_s": 2.5, "kind": "touch", "state": "shape_probe", "outcome": "contact",
         "start_m": [0.5, 0, 0.3], "end_m": [0.5, 0, 0.1], "normal": [0, 0, 1.0],
         "travelled_m": 0.2},
        {"t_s": 3.0, "kind": "plan", "state": "plan", "decision": "grasp", "confidence": 0.9,
         "support_point_m": [0.5, 0, 0.1], "support_force_n": [0, 0, -80.0]},
        {"t_s": 3.1, "kind": "push_start", "state": "support", "point_m": [0.5, 0, 0.1],
         "direction": [0, 0, -1.0], "force_n": 80.0},
        {"t_s": 3.5, "kind": "push", "state": "support", "point_m": [0.5, 0, 0.1],
         "force_n": 80.0, "in_contact": True},
        {"t_s": 4.0, "kind": "wrenches", "state": "support", "f1_n": [-160.0, 0, 0],
         "tau1_nm": [0, -20.0, 0], "f2_n": [0, 0, 80.0], "tau2_nm": [0, 0, 0]},
        {"t_s": 5.0, "kind": "outcome", "state": "done", "outcome": "success",
         "failure_reason": None},
        {"t_s": 5.0, "kind": "trace", "state": "done"},
    ]  # fmt: skip


def test_each_kind_lands_where_it_should() -> None:
    frames = replay_frames(_events())
    assert len(frames) == len(_events()) - 1  # the trace is not a frame
    lift = frames[3]
    np.testing.assert_allclose(lift.gravity_ee1_mps2, [-STANDARD_GRAVITY_MPS2, 0, 0])
    np.testing.assert_allclose(lift.com_cov_m2, np.diag([1.0, 0.002, 0.004]) ** 2)
    touched = frames[5]
    np.testing.assert_allclose(touched.contacts_m, [[0.5, 0, 0.1]])
    # free points as the behaviour places them: up to 1 cm short of the contact
    assert len(touched.free_m) == 4 and touched.free_m[-1][2] == pytest.approx(0.11)
    np.testing.assert_allclose(touched.ee2_position_m, [0.5, 0, 0.1])
    pushed = frames[7]
    np.testing.assert_allclose(pushed.support_force_n, [0, 0, -80.0])
    loaded = frames[9]  # EE2 carries load: gravity is no longer EE1's force direction
    np.testing.assert_allclose(loaded.gravity_ee1_mps2, [-STANDARD_GRAVITY_MPS2, 0, 0])
    np.testing.assert_allclose(loaded.f2_n, [0, 0, 80.0])
    assert "outcome: success" in frames[-1].caption and frames[-1].state == "done"


def test_a_logged_gravity_wins_over_the_force_direction() -> None:
    b = SceneBuilder()
    s = b.feed({"t_s": 0.0, "kind": "wrenches", "state": "lift", "f1_n": [0, -100.0, 0],
                "gravity_ee1_mps2": [0, 0, -9.81]})  # fmt: skip
    np.testing.assert_allclose(s.gravity_ee1_mps2, [0, 0, -9.81])


def test_an_event_without_its_keys_is_a_data_format_error() -> None:
    with pytest.raises(DataFormatError, match="an event needs t_s, kind and state"):
        SceneBuilder().feed({"kind": "touch"})


def test_load_trial_by_name_or_first(trial_dir: Path) -> None:
    assert list_trials(trial_dir) == [TRIAL.name]
    replay = load_trial(trial_dir)
    assert replay.name == TRIAL.name and len(replay.frames) > 5
    first = replay.frames[0]
    assert first.true_vertices_m is not None and len(first.true_faces) > 0  # built-in chair
    assert NO_PARTICLES_NOTE in first.notes
    with pytest.raises(ConfigError, match=f"--trial 'sofa'.*valid: {TRIAL.name}"):
        load_trial(trial_dir, "sofa")


def test_an_unknown_object_has_no_true_mesh_and_says_so(tmp_path: Path) -> None:
    (tmp_path / "events").mkdir()
    log = tmp_path / "events" / "widget_g0_s0_heftkit.jsonl"
    log.write_text("".join(json.dumps(e) + "\n" for e in _events()))
    replay = load_trial(tmp_path)
    assert replay.frames[0].true_vertices_m is None
    assert any("true mesh: unknown" in n for n in replay.frames[0].notes)


def test_no_event_logs_is_a_config_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="no event logs"):
        list_trials(tmp_path)
