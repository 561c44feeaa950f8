"""The viser server that draws :class:`~heftkit.view.scene.SceneState` s: scene nodes with
fixed names (:data:`NODES`), a side panel with the estimate and what is not shown, and for a
replay a time slider with play/pause and a jump to the next behaviour state.

It binds to 127.0.0.1 unless told otherwise; viser's web client ships in its wheel, so
nothing is fetched at run time.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from typing import Any

import numpy as np

from heftkit.errors import ConfigError
from heftkit.view.geometry import arrow_segments, ellipsoid_mesh, ramp_colours
from heftkit.view.scene import SceneState
from heftkit.view.surface import SurfaceCache, SurfaceMesh

__all__ = ["DEFAULT_HOST", "DEFAULT_PORT", "NODES", "VIEW_EXTRA_HINT", "ViewServer"]

#: Address the view binds to by default: this machine only.
DEFAULT_HOST = "127.0.0.1"
#: Default port (viser takes the next free one when it is busy).
DEFAULT_PORT = 8080
#: How to get viser, named in the error when it is missing.
VIEW_EXTRA_HINT = 'pip install "heftkit[view]"'

#: Scene node names, by what they show.
NODES: dict[str, str] = {
    "gpis": "/gpis",
    "true_mesh": "/true_mesh",
    "contacts": "/contacts",
    "normals": "/normals",
    "free": "/free",
    "com": "/com/mean",
    "com_1sigma": "/com/1sigma",
    "com_3sigma": "/com/3sigma",
    "gravity": "/com/gravity",
    "particles": "/particles",
    "support": "/support/point",
    "push_force": "/support/force",
    "ee1": "/ee1",
    "ee2": "/ee2",
    "wrench_ee1": "/ee1/wrench",
    "wrench_ee2": "/ee2/wrench",
}

#: Arrow length per newton of force, m/N (250 N, a 25 kg object's weight, is 0.5 m).
FORCE_SCALE_M_PER_N = 0.002
#: Arrow length per newton-metre of torque, m/(N·m).
TORQUE_SCALE_M_PER_NM = 0.01
#: Length of the gravity arrow from the COM, m.
GRAVITY_ARROW_M = 0.3
#: Point sizes and radii, m.
POINT_SIZE_M = 0.015
PARTICLE_SIZE_M = 0.008
NORMAL_LENGTH_M = 0.06
SUPPORT_RADIUS_M = 0.02
COM_RADIUS_M = 0.015
FRAME_AXES_M = 0.12
#: Opacities of the surfaces and COM shells (0–1).
TRUE_MESH_OPACITY = 0.25
SHELL_OPACITY = {1: 0.45, 3: 0.15}
#: Colours (RGB).
CONTACT_RGB = (250, 200, 30)
FREE_RGB = (120, 200, 255)
COM_RGB = (255, 255, 255)
GRAVITY_RGB = (160, 60, 220)
SUPPORT_RGB = (30, 200, 90)
FORCE_RGB = (230, 60, 40)
TORQUE_RGB = (40, 120, 230)
TRUE_MESH_RGB = (200, 200, 200)
#: Initial camera: distance from the scene's centre in scene radii, its rise along "up" (a
#: fraction of the sideways offset), the smallest scene radius, m, and when "up" is too
#: close to x to take x as the sideways reference (|cos|).
CAMERA_DISTANCE_RADII = 2.5
CAMERA_ELEVATION = 0.6
MIN_VIEW_RADIUS_M = 0.4
CAMERA_TILT_LIMIT = 0.9
#: Playback: frames per second of the play button.
PLAY_FPS = 4.0


def _viser() -> Any:
    import importlib

    try:
        return importlib.import_module("viser")
    except ImportError:
        raise ConfigError(f"heftkit view needs viser: {VIEW_EXTRA_HINT}") from None


class ViewServer:
    """A running view: call :meth:`show` with scenes (from any thread), :meth:`close` at the end.

    Parameters
    ----------
    host
        Address to bind (default :data:`DEFAULT_HOST`, this machine only).
    port
        Port (default :data:`DEFAULT_PORT`; 0: any free port; the next free one when busy).
    title
        Shown at the top of the side panel.

    Raises
    ------
    ConfigError
        viser is not installed (the message says how to get it).
    """

    def __init__(
        self, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, title: str = "heftkit"
    ) -> None:
        viser = _viser()
        self._server = viser.ViserServer(host=host, port=port, label=title, verbose=False)
        self._surfaces = SurfaceCache()
        self._lock = threading.RLock()
        self._handles: dict[str, Any] = {}
        self._frames: tuple[SceneState, ...] = ()
        self._playing = threading.Event()
        self._closed = threading.Event()
        gui = self._server.gui
        self._title = gui.add_markdown(f"**{title}**: the holding hand's (EE1) frame")
        self._caption = gui.add_markdown("waiting for the first scene…")
        self._status = gui.add_markdown("")
        self._notes = gui.add_markdown("")
        self._slider: Any = None
        self._aimed = False
        self._aimed_up = False
        self.shown: SceneState | None = None
        """The scene drawn last."""

    # ---------------------------------------------------------------- address
    @property
    def host(self) -> str:
        """The bound address."""
        return str(self._server.get_host())

    @property
    def port(self) -> int:
        """The bound port."""
        return int(self._server.get_port())

    @property
    def url(self) -> str:
        """``http://HOST:PORT/``."""
        host = self.host if self.host not in ("0.0.0.0", "::") else "127.0.0.1"
        return f"http://{host}:{self.port}/"

    @property
    def n_clients(self) -> int:
        """Browsers connected now."""
        return len(self._server.get_clients())

    def nodes(self) -> list[str]:
        """Scene node names drawn now (server-side scene state), sorted."""
        with self._lock:
            return sorted(self._handles)

    # ---------------------------------------------------------------- replay
    def set_timeline(self, frames: Sequence[SceneState]) -> None:
        """Show ``frames`` with a time slider, play/pause and "next state"; draws the first."""
        if not frames:
            raise ConfigError("a timeline needs at least one frame")
        self._frames = tuple(frames)
        gui = self._server.gui
        slider = gui.add_slider("event", min=0, max=len(frames) - 1, step=1, initial_value=0)
        play = gui.add_button("play / pause")
        step = gui.add_button("next state")
        self._slider = slider

        slider.on_update(self._on_slider)
        play.on_click(self._on_play)
        step.on_click(self._on_step)
        threading.Thread(target=self._play_loop, name="heftkit-view-play", daemon=True).start()
        last = self._frames[-1]  # the most touches, and gravity when known: aim at it
        with self._lock:
            self._aim(last, self._surfaces.surface(last))
        self.show(self._frames[0])

    def seek(self, index: int) -> None:
        """Move the timeline to frame ``index`` (clipped) and draw it."""
        if not self._frames:
            raise ConfigError("no timeline: call set_timeline first")
        i = min(max(int(index), 0), len(self._frames) - 1)
        self._slider.value = i
        if self.shown is not self._frames[i]:  # the slider's callback has not drawn it yet
            self.show(self._frames[i])

    def _on_slider(self, _: Any) -> None:
        self.show(self._frames[int(self._slider.value)])

    def _on_play(self, _: Any) -> None:
        if self._playing.is_set():
            self._playing.clear()
            return
        if int(self._slider.value) >= len(self._frames) - 1:
            self._slider.value = 0
        self._playing.set()

    def _on_step(self, _: Any) -> None:
        self._slider.value = self.next_state_index(int(self._slider.value))

    def next_state_index(self, index: int) -> int:
        """Index of the first frame after ``index`` in another behaviour state (else the last)."""
        now = self._frames[index].state
        for i in range(index + 1, len(self._frames)):
            if self._frames[i].state != now:
                return i
        return len(self._frames) - 1

    def _play_loop(self) -> None:
        while not self._closed.wait(1.0 / PLAY_FPS):
            if self._playing.is_set() and self._slider is not None:
                i = int(self._slider.value)
                if i >= len(self._frames) - 1:
                    self._playing.clear()
                else:
                    self._slider.value = i + 1

    # ---------------------------------------------------------------- drawing
    def show(self, state: SceneState) -> None:
        """Draw ``state`` (replacing the last scene); safe from any thread."""
        surface = self._surfaces.surface(state)  # outside the lock: it may fit a GPIS
        with self._lock, self._server.atomic():
            if not self._aimed or (not self._aimed_up and state.gravity_ee1_mps2 is not None):
                self._aim(state, surface)
            self._draw(state, surface)
            self.shown = state

    def _aim(self, s: SceneState, surface: SurfaceMesh | str) -> None:
        """Point the initial camera at the object, with "up" against gravity when known."""
        clouds = [np.zeros((1, 3)), s.contacts_m]
        if s.true_vertices_m is not None:
            clouds.append(s.true_vertices_m)
        if isinstance(surface, SurfaceMesh):
            clouds.append(surface.vertices_m)
        pts = np.vstack(clouds)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        center = 0.5 * (lo + hi)
        radius = max(float(np.linalg.norm(hi - lo)) / 2, MIN_VIEW_RADIUS_M)
        up = np.array([0.0, 0.0, 1.0])
        if s.gravity_ee1_mps2 is not None and np.linalg.norm(s.gravity_ee1_mps2) > 0:
            up = -s.gravity_ee1_mps2 / np.linalg.norm(s.gravity_ee1_mps2)
            self._server.scene.set_up_direction(tuple(float(u) for u in up))
        side = np.cross(up, [1.0, 0.0, 0.0] if abs(up[0]) < CAMERA_TILT_LIMIT else [0.0, 1.0, 0.0])
        side /= np.linalg.norm(side)
        eye = center + CAMERA_DISTANCE_RADII * radius * (side + CAMERA_ELEVATION * up)
        cam = self._server.initial_camera
        cam.position = tuple(float(v) for v in eye)
        cam.look_at = tuple(float(v) for v in center)
        self._aimed = True
        self._aimed_up = s.gravity_ee1_mps2 is not None

    def _put(self, key: str, handle: Any) -> None:
        self._handles[NODES[key]] = handle

    def _drop(self, key: str) -> None:
        handle = self._handles.pop(NODES[key], None)
        if handle is not None:
            handle.remove()

    def _draw(self, s: SceneState, surface: SurfaceMesh | str) -> None:
        scene = self._server.scene
        notes = list(s.notes)
        if isinstance(surface, SurfaceMesh):
            self._put("gpis", scene.add_mesh_trimesh(NODES["gpis"], _sigma_trimesh(surface)))
        else:
            self._drop("gpis")
            notes.append(surface)
        if s.true_vertices_m is not None and s.true_faces is not None:
            if NODES["true_mesh"] not in self._handles:  # fixed: sent once
                self._put("true_mesh", scene.add_mesh_simple(
                    NODES["true_mesh"], s.true_vertices_m.astype(np.float32), s.true_faces,
                    color=TRUE_MESH_RGB, opacity=TRUE_MESH_OPACITY, wireframe=True,
                ))  # fmt: skip
        else:
            self._drop("true_mesh")
        self._points("contacts", s.contacts_m, CONTACT_RGB, POINT_SIZE_M)
        self._points("free", s.free_m, FREE_RGB, POINT_SIZE_M / 2)
        if len(s.contacts_m):
            seg = arrow_segments(s.contacts_m, s.normals, NORMAL_LENGTH_M)
            self._put(
                "normals",
                scene.add_line_segments(NODES["normals"], seg, CONTACT_RGB, thickness=0.004),
            )
        else:
            self._drop("normals")
        self._draw_com(s)
        if s.particles_m is not None and len(s.particles_m):
            scores = (
                s.particle_scores if s.particle_scores is not None else np.zeros(len(s.particles_m))
            )
            self._points(
                "particles", s.particles_m, ramp_colours(scores, 0.0, 1.0), PARTICLE_SIZE_M
            )
        else:
            self._drop("particles")
        if s.support_point_m is not None:
            self._put("support", scene.add_icosphere(
                NODES["support"], SUPPORT_RADIUS_M, SUPPORT_RGB, position=s.support_point_m
            ))  # fmt: skip
        else:
            self._drop("support")
        self._arrow(
            "push_force", s.support_point_m, s.support_force_n, FORCE_SCALE_M_PER_N, FORCE_RGB
        )
        self._draw_hands(s)
        self._caption.content = s.caption or " "
        status = _status(s)
        self._status.content = (
            status + "  \n" + sigma_legend() if isinstance(surface, SurfaceMesh) else status
        )
        self._notes.content = "".join(f"- {n}\n" for n in notes) if notes else " "

    def _draw_com(self, s: SceneState) -> None:
        scene = self._server.scene
        if s.com_m is None:
            for key in ("com", "com_1sigma", "com_3sigma", "gravity"):
                self._drop(key)
            return
        self._put("com", scene.add_icosphere(NODES["com"], COM_RADIUS_M, COM_RGB, position=s.com_m))
        for k in (1, 3):
            key = f"com_{k}sigma"
            if s.com_cov_m2 is None:
                self._drop(key)
                continue
            v, f = ellipsoid_mesh(s.com_m, s.com_cov_m2, float(k))
            self._put(key, scene.add_mesh_simple(
                NODES[key], v.astype(np.float32), f, color=COM_RGB, opacity=SHELL_OPACITY[k]
            ))  # fmt: skip
        g = s.gravity_ee1_mps2
        direction = None if g is None else g / max(float(np.linalg.norm(g)), 1e-12)
        self._arrow("gravity", s.com_m, direction, GRAVITY_ARROW_M, GRAVITY_RGB)

    def _draw_hands(self, s: SceneState) -> None:
        scene = self._server.scene
        self._put("ee1", scene.add_frame(NODES["ee1"], axes_length=FRAME_AXES_M, axes_radius=0.005))
        self._wrench("wrench_ee1", s.f1_n, s.tau1_nm)
        if s.ee2_position_m is not None:
            wxyz = s.ee2_wxyz if s.ee2_wxyz is not None else np.array([1.0, 0.0, 0.0, 0.0])
            self._put("ee2", scene.add_frame(
                NODES["ee2"], axes_length=FRAME_AXES_M, axes_radius=0.005,
                position=s.ee2_position_m, wxyz=wxyz,
            ))  # fmt: skip
            self._wrench("wrench_ee2", s.f2_n, s.tau2_nm)
        else:
            self._drop("wrench_ee2")
            self._drop("ee2")

    def _wrench(self, key: str, force: Any, torque: Any) -> None:
        """Force and torque arrows from the hand frame's origin, in that frame."""
        if force is None and torque is None:
            self._drop(key)
            return
        origins, vectors, colours = [], [], []
        for vec, scale, rgb in (
            (force, FORCE_SCALE_M_PER_N, FORCE_RGB),
            (torque, TORQUE_SCALE_M_PER_NM, TORQUE_RGB),
        ):
            if vec is not None:
                origins.append(np.zeros(3))
                vectors.append(np.asarray(vec, dtype=float) * scale)
                colours.append(rgb)
        seg = arrow_segments(np.array(origins), np.array(vectors), 1.0)
        self._put(key, self._server.scene.add_arrows(
            NODES[key], seg, np.array(colours, dtype=np.uint8),
            shaft_radius=0.006, head_radius=0.014, head_length=0.03,
        ))  # fmt: skip

    def _arrow(
        self, key: str, origin: Any, vector: Any, scale: float, rgb: tuple[int, int, int]
    ) -> None:
        if origin is None or vector is None:
            self._drop(key)
            return
        seg = arrow_segments(origin, vector, scale)
        self._put(key, self._server.scene.add_arrows(
            NODES[key], seg, rgb, shaft_radius=0.006, head_radius=0.014, head_length=0.03
        ))  # fmt: skip

    def _points(self, key: str, points: Any, colours: Any, size: float) -> None:
        if points is None or not len(points):
            self._drop(key)
            return
        self._put(key, self._server.scene.add_point_cloud(
            NODES[key], np.asarray(points, dtype=np.float32), colours, point_size=size,
            point_shape="circle",
        ))  # fmt: skip

    def close(self) -> None:
        """Stop playback and the server (idempotent)."""
        if not self._closed.is_set():
            self._closed.set()
            self._server.stop()


def _status(s: SceneState) -> str:
    lines = []
    if s.mass_kg is not None:
        std = f" ± {s.mass_std_kg:.2f}" if s.mass_std_kg is not None else ""
        lines.append(f"mass {s.mass_kg:.2f}{std} kg")
    if s.com_m is not None:
        lines.append("COM [" + ", ".join(f"{c:+.3f}" for c in s.com_m) + "] m")
    lines.append(f"{len(s.contacts_m)} contacts, {len(s.free_m)} free points")
    if s.support_point_m is not None:
        f = 0.0 if s.support_force_n is None else float(np.linalg.norm(s.support_force_n))
        lines.append(
            f"support at [{', '.join(f'{c:+.3f}' for c in s.support_point_m)}] m, push {f:.0f} N"
        )
    return "  \n".join(lines)


def _sigma_trimesh(surface: SurfaceMesh) -> Any:
    """The GPIS coloured by σ on heftkit's one fixed scale (:func:`heftkit.shape.sigma_colours`)."""
    import trimesh

    from heftkit.shape import sigma_colours

    mesh = trimesh.Trimesh(surface.vertices_m, surface.faces, process=False)
    mesh.visual = trimesh.visual.ColorVisuals(mesh, vertex_colors=sigma_colours(surface.sigma_m))
    return mesh


def sigma_legend() -> str:
    """The side panel's line that says what the GPIS colours mean."""
    from heftkit.shape import SIGMA_COLOUR_MAX_M, MeshConfig

    return (
        f"GPIS colour: σ from 0 (dark) to {1000 * SIGMA_COLOUR_MAX_M:g} mm or more (bright), "
        f"{MeshConfig().colormap}"
    )
