"""Offscreen frames of a MuJoCo trial: a PNG of the scene at every behaviour state change.

``heftkit reproduce --sim mujoco --render`` gives each trial a :class:`FrameRecorder`
subscribed to its event log (:meth:`heftkit.behaviour.events.EventLog.subscribe`): at every
``state`` event (lift, COM probe, shape probe, support, done or failed …) and at the
``outcome``, where the simulation has moved since the last frame, it renders the scene as
it is from a free camera that looks at the middle of the two hands and the object, and
writes ``NNN_<robot time>s_<state>.png`` (atomically) to the trial's frame folder.

Rendering needs an OpenGL context without a display: MuJoCo's EGL back end
(``MUJOCO_GL=egl``, which must be set before :mod:`mujoco` is first imported; it also
works on the CPU with Mesa's EGL; :mod:`heftkit.sim.offscreen`). A trial whose renderer
cannot start logs a ``render_skipped`` event and runs on without frames.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from heftkit._validation import check_positive_fields
from heftkit.errors import ConfigError
from heftkit.io import atomic_path

if TYPE_CHECKING:
    import mujoco

__all__ = ["FrameConfig", "FrameRecorder"]

#: Events that get a frame: every state change and the trial's outcome.
FRAME_EVENTS: tuple[str, ...] = ("state", "outcome")


@dataclass(frozen=True)
class FrameConfig:
    """Size and camera of the frames."""

    width_px: int = 640
    """Image width, pixels (at most the model's offscreen buffer, 640 by default)."""
    height_px: int = 480
    """Image height, pixels (at most the model's offscreen buffer, 480 by default)."""
    distance_m: float = 2.6
    """Camera distance from the point it looks at, m."""
    azimuth_deg: float = 150.0
    """Camera azimuth about the world z axis, degrees (MuJoCo's free-camera convention)."""
    elevation_deg: float = -25.0
    """Camera elevation, degrees (negative: looking down)."""

    def __post_init__(self) -> None:
        for name in ("width_px", "height_px"):
            value = getattr(self, name)
            if not 16 <= value <= 4096:
                raise ConfigError(f"FrameConfig.{name} must be in [16, 4096], got {value}")
        check_positive_fields(self, "distance_m")
        for name in ("azimuth_deg", "elevation_deg"):
            if not np.isfinite(getattr(self, name)):
                raise ConfigError(f"FrameConfig.{name} must be finite, got {getattr(self, name)}")


class FrameRecorder:
    """Render the scene of ``model``/``data`` to PNG files in ``out_dir``.

    Parameters
    ----------
    model, data
        The MuJoCo model and the live data of the trial (read at each capture).
    out_dir
        Folder of the frames (created).
    focus_bodies
        Body ids whose mean world position the camera looks at.
    config
        Frame size and camera.

    Raises
    ------
    RuntimeError
        MuJoCo could not create the offscreen renderer (no GL context).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        out_dir: str | os.PathLike[str],
        focus_bodies: tuple[int, ...],
        config: FrameConfig | None = None,
    ) -> None:
        import mujoco

        self.config = cfg = config or FrameConfig()
        self.out_dir = Path(out_dir)
        self._data = data
        self._focus = tuple(focus_bodies)
        self._renderer = mujoco.Renderer(model, cfg.height_px, cfg.width_px)
        self._camera = mujoco.MjvCamera()
        self._camera.distance = cfg.distance_m
        self._camera.azimuth = cfg.azimuth_deg
        self._camera.elevation = cfg.elevation_deg
        self.paths: list[Path] = []
        """Every frame written so far, in order."""
        self._last_time_s: float | None = None

    def capture(self, t_s: float, label: str) -> Path | None:
        """Render the scene now and write ``NNN_<t_s>s_<label>.png``; its path (None when
        the simulation has not moved since the last frame: the same picture)."""
        import matplotlib.image

        if self._last_time_s is not None and float(self._data.time) == self._last_time_s:
            return None
        self._last_time_s = float(self._data.time)

        if self._focus:
            lookat: NDArray[np.float64] = np.mean(self._data.xpos[list(self._focus)], axis=0)
            self._camera.lookat[:] = lookat
        self._renderer.update_scene(self._data, camera=self._camera)
        image = self._renderer.render()
        safe = re.sub(r"[^A-Za-z0-9_-]+", "-", label) or "frame"
        path = self.out_dir / f"{len(self.paths):03d}_{t_s:07.2f}s_{safe}.png"
        with atomic_path(path) as tmp:
            matplotlib.image.imsave(tmp, image)
        self.paths.append(path)
        return path

    def on_event(self, event: dict[str, Any]) -> None:
        """An event-log listener: a frame at each event of :data:`FRAME_EVENTS`."""
        if event["kind"] in FRAME_EVENTS:
            label = event["state"] if event["kind"] == "state" else event["kind"]
            self.capture(float(event["t_s"]), str(label))

    def close(self) -> None:
        """Free the renderer's GL context (idempotent)."""
        self._renderer.close()
