"""Offscreen frames of a MuJoCo trial (heftkit.sim.mujoco.frames, heftkit.sim.offscreen)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.image
import numpy as np
import pytest

from heftkit.behaviour.events import EventLog, read_events
from heftkit.errors import ConfigError
from heftkit.sim.mujoco import MujocoRobot
from heftkit.sim.mujoco.frames import FrameConfig
from heftkit.sim.offscreen import offscreen_problem
from heftkit.sweep.mujoco import _recorder, frames_dir
from heftkit.sweep.spec import TrialSpec

SPEC = TrialSpec("pallet", 0, 0, "heftkit", False, render=True)


@pytest.mark.parametrize(
    ("field", "value"),
    [("width_px", 8), ("height_px", 10_000), ("distance_m", 0.0), ("azimuth_deg", np.nan)],
)
def test_bad_frame_config_names_the_field_and_value(field: str, value: float) -> None:
    with pytest.raises(ConfigError, match=rf"FrameConfig\.{field} .*{value}"):
        FrameConfig(**{field: value})


def test_frames_of_a_trial_land_beside_its_event_log(tmp_path: Path) -> None:
    problem = offscreen_problem()
    if problem is not None:  # .ci/run installs Mesa's EGL; tests/conftest.py asks for it
        pytest.skip(f"no offscreen rendering here: {problem}")
    robot = MujocoRobot("pallet", 0)
    with EventLog(tmp_path / "events" / f"{SPEC.name}.jsonl") as log:
        recorder = _recorder(robot, SPEC, log)
        assert recorder is not None
        out = frames_dir(log, SPEC)
        assert out == tmp_path / "frames" / SPEC.name
        log.emit("state", robot.time_s, "lift")  # nothing moved since the start frame
        robot.read_wrenches(0.05)
        log.emit("wrenches", robot.time_s, "com_probe")  # not a frame event
        log.emit("state", robot.time_s, "com_probe")
        recorder.close()
    names = sorted(p.name for p in out.iterdir())
    assert len(names) == 2
    assert names[0].startswith("000_") and names[0].endswith("_start.png")
    assert names[1].startswith("001_") and names[1].endswith("_com_probe.png")
    image = matplotlib.image.imread(out / names[1])
    assert image.shape[:2] == (FrameConfig().height_px, FrameConfig().width_px)
    assert float(image[..., :3].std()) > 0.01  # a scene, not a blank buffer


def test_a_renderer_that_cannot_start_is_logged_and_the_trial_goes_on(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import heftkit.sim.mujoco.frames as frames

    def broken(*args: object, **kwargs: object) -> None:
        raise RuntimeError("The MUJOCO_GL environment variable has not been set\nmore")

    monkeypatch.setattr(frames, "FrameRecorder", broken)
    robot = MujocoRobot("pallet", 0)
    path = tmp_path / "events" / f"{SPEC.name}.jsonl"
    with EventLog(path) as log:
        assert _recorder(robot, SPEC, log) is None
    skipped = [e for e in read_events(path) if e["kind"] == "render_skipped"]
    assert skipped and skipped[0]["reason"] == (
        "The MUJOCO_GL environment variable has not been set"
    )
    memory = EventLog()
    assert _recorder(robot, SPEC, memory) is None
    assert memory.of_kind("render_skipped")[0]["reason"] == "the event log is in memory"
    assert not (tmp_path / "frames").exists()
