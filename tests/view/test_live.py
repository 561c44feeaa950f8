"""Live updates never block the caller: scenes are handed over and coalesced while the view
draws; a LiveEventLog streams a behaviour's events and still writes its log."""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
import pytest

from heftkit.behaviour.events import read_events
from heftkit.errors import ConfigError
from heftkit.view.live import LiveEventLog, LiveView
from heftkit.view.scene import SceneState


class BlockingSink:
    """Draws only when released: a slow browser link."""

    url = "http://test/"

    def __init__(self) -> None:
        self.release = threading.Event()
        self.entered = threading.Event()
        self.shown: list[SceneState] = []
        self.closed = False

    def show(self, state: SceneState) -> None:
        self.entered.set()
        self.release.wait()
        self.shown.append(state)

    def close(self) -> None:
        self.closed = True


def test_update_returns_while_the_view_is_stuck_and_the_newest_wins() -> None:
    sink = BlockingSink()
    view = LiveView(sink, max_rate_hz=1000.0)
    view.update(SceneState(t_s=0.0))
    assert sink.entered.wait(5.0)  # the drawing thread is now stuck in show()
    for k in range(1, 101):  # all return although nothing can be drawn
        view.update(t_s=float(k), state="lift")
    assert view.submitted == 101 and sink.shown == []
    sink.release.set()
    assert view.flush()
    view.close()
    assert sink.closed and sink.shown[-1].t_s == 100.0  # the newest scene was drawn
    assert view.drawn < view.submitted  # the ones in between were coalesced


def test_live_event_log_writes_and_streams(tmp_path: Path) -> None:
    sink = BlockingSink()
    sink.release.set()
    view = LiveView(sink, max_rate_hz=1000.0)
    log = LiveEventLog(view, tmp_path / "trial.jsonl")
    log.emit("estimate", 1.0, "lift", mass_kg=10.0, com_m=np.array([0.1, 0, 0]),
             com_std_m=[0.01, 0.01, 0.01])  # fmt: skip
    log.emit("touch", 2.0, "shape_probe", outcome="contact", start_m=[0.5, 0, 0.2],
             end_m=[0.5, 0, 0.0], normal=[0, 0, 1.0], travelled_m=0.2)  # fmt: skip
    log.close()
    assert view.flush()
    view.close()
    assert [e["kind"] for e in read_events(tmp_path / "trial.jsonl")] == ["estimate", "touch"]
    last = sink.shown[-1]
    assert last.mass_kg == 10.0 and len(last.contacts_m) == 1 and last.t_s == 2.0


def test_rate_must_be_positive() -> None:
    with pytest.raises(ConfigError, match="max_rate_hz must be > 0, got 0"):
        LiveView(BlockingSink(), max_rate_hz=0.0)
