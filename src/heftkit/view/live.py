"""Live updates from user code (a robot's control loop) into a running view, never blocking it.

:meth:`LiveView.update` only hands the newest scene to the view's drawing thread and returns;
scenes that arrive faster than the view draws are coalesced (the newest wins). A behaviour
streams itself by logging to a :class:`LiveEventLog` (an :class:`~heftkit.behaviour.events.
EventLog` that also feeds each event to the view)::

    view = LiveView()                                  # prints nothing; view.url to open
    run_behaviour(robot, events=LiveEventLog(view, "trial.jsonl"))
"""

from __future__ import annotations

import os
import threading
from typing import Any, Protocol

from heftkit.behaviour.events import EventLog
from heftkit.errors import ConfigError
from heftkit.view.replay import NO_PARTICLES_NOTE, SceneBuilder
from heftkit.view.scene import SceneState

__all__ = ["DEFAULT_MAX_RATE_HZ", "LiveEventLog", "LiveView", "SceneSink"]

#: Most scenes drawn per second (the rest are coalesced); a behaviour emits a few per second.
DEFAULT_MAX_RATE_HZ = 20.0


class SceneSink(Protocol):
    """What :class:`LiveView` draws into (a :class:`~heftkit.view.server.ViewServer`)."""

    @property
    def url(self) -> str:
        """Where to open the view."""

    def show(self, state: SceneState) -> None:
        """Draw one scene."""

    def close(self) -> None:
        """Stop."""


class LiveView:
    """A running view fed from user code through :meth:`update`.

    Parameters
    ----------
    sink
        Where scenes are drawn; None starts a :class:`~heftkit.view.server.ViewServer`
        on ``host``/``port``.
    host, port
        Address of the server started when ``sink`` is None (default 127.0.0.1:8080).
    max_rate_hz
        Most scenes drawn per second (> 0); updates in between are coalesced.

    Raises
    ------
    ConfigError
        ``max_rate_hz`` ≤ 0, or viser missing when a server must be started.
    """

    def __init__(
        self,
        sink: SceneSink | None = None,
        *,
        host: str | None = None,
        port: int | None = None,
        max_rate_hz: float = DEFAULT_MAX_RATE_HZ,
    ) -> None:
        if not max_rate_hz > 0:
            raise ConfigError(f"max_rate_hz must be > 0, got {max_rate_hz}")
        if sink is None:
            from heftkit.view.server import DEFAULT_HOST, DEFAULT_PORT, ViewServer

            sink = ViewServer(
                host or DEFAULT_HOST, DEFAULT_PORT if port is None else port, "heftkit live"
            )
        self.sink: SceneSink = sink
        self._period_s = 1.0 / max_rate_hz
        self._cond = threading.Condition()
        self._pending: SceneState | None = None
        self._last: SceneState = SceneState()
        self._closed = False
        self.submitted = 0
        """Scenes handed in through :meth:`update`."""
        self.drawn = 0
        """Scenes drawn (≤ ``submitted``: the rest were coalesced)."""
        self._thread = threading.Thread(target=self._loop, name="heftkit-live-view", daemon=True)
        self._thread.start()

    @property
    def url(self) -> str:
        """Where to open the view."""
        return self.sink.url

    def update(self, scene: SceneState | None = None, /, **fields: Any) -> None:
        """Hand the view a new scene and return at once (never waits for drawing).

        Parameters
        ----------
        scene
            The whole scene (positional); None starts from the last scene handed in.
        **fields
            :class:`~heftkit.view.scene.SceneState` fields to replace, e.g.
            ``particles_m=…, particle_scores=…`` from a planner, ``com_m=…``.
        """
        with self._cond:
            base = scene if scene is not None else self._last
            new = base.with_(**fields) if fields else base
            self._last = new
            self._pending = new
            self.submitted += 1
            self._cond.notify()

    def _loop(self) -> None:
        while True:
            with self._cond:
                while self._pending is None and not self._closed:
                    self._cond.wait()
                if self._closed:
                    return
                state, self._pending = self._pending, None
            assert state is not None
            self.sink.show(state)
            self.drawn += 1
            with self._cond:  # at most max_rate_hz draws; updates meanwhile coalesce
                self._cond.wait_for(lambda: self._closed, timeout=self._period_s)

    def flush(self, timeout_s: float = 10.0) -> bool:
        """Wait until the newest scene has been drawn (for scripts and tests); True if so."""
        with self._cond:
            return self._cond.wait_for(lambda: self._pending is None, timeout=timeout_s)

    def close(self) -> None:
        """Stop drawing and close the sink (idempotent)."""
        with self._cond:
            if self._closed:
                return
            self._closed = True
            self._cond.notify_all()
        self._thread.join()
        self.sink.close()


class LiveEventLog(EventLog):
    """An event log that also streams every event into a :class:`LiveView`.

    Pass it where a behaviour takes an event log (``run_behaviour(robot, events=...)``): each
    :meth:`emit` writes the event as usual, folds it into the scene
    (:class:`~heftkit.view.replay.SceneBuilder`, cheap) and hands the scene to the view.

    Parameters
    ----------
    view
        The running view.
    path
        File to append to, or None to keep events in memory (as :class:`EventLog`).
    base
        Fields every scene starts from (e.g. a known true mesh).
    """

    def __init__(
        self,
        view: LiveView,
        path: str | os.PathLike[str] | None = None,
        base: SceneState | None = None,
    ) -> None:
        super().__init__(path)
        self.view = view
        self._builder = SceneBuilder(base or SceneState(notes=(NO_PARTICLES_NOTE,)))

    def emit(self, kind: str, t_s: float, state: str, **data: Any) -> dict[str, Any]:
        """Log one event (as :meth:`EventLog.emit`) and stream the scene it leads to."""
        event = super().emit(kind, t_s, state, **data)
        self.view.update(self._builder.feed(event))
        return event
