"""The trial event log: listeners see every later event, as written."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from heftkit.behaviour.events import EventLog, read_events


def test_listeners_see_each_later_event_in_order(tmp_path: Path) -> None:
    seen: list[tuple[str, dict[str, Any]]] = []
    with EventLog(tmp_path / "t.jsonl") as log:
        log.emit("state", 0.0, "lift")  # before subscribing: not seen
        log.subscribe(lambda e: seen.append(("a", e)))
        log.subscribe(lambda e: seen.append(("b", e)))
        log.emit("state", 1.5, "com_probe", value=np.float64(2.0))
    assert [(who, e["t_s"], e["state"]) for who, e in seen] == [
        ("a", 1.5, "com_probe"),
        ("b", 1.5, "com_probe"),
    ]
    # the listener gets the event as written: plain JSON data, the same as the file's
    assert seen[0][1] == read_events(tmp_path / "t.jsonl")[-1]
    assert type(seen[0][1]["value"]) is float
