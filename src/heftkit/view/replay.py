"""From a trial's event log to the view's frames: :class:`SceneBuilder` folds events, one at a
time, into a :class:`~heftkit.view.scene.SceneState` (the same code serves replays and live
updates), and :func:`load_trial` reads a ``heftkit reproduce`` output folder.

What the log gives and what is reconstructed (see docs/view.md):

* contacts, normals and free space from ``touch`` events, the free points placed as the
  behaviour places them (:class:`~heftkit.behaviour.config.BehaviourConfig` defaults);
* the COM and its covariance from ``estimate`` events (the log has the per-axis std, so the
  ellipsoids are axis-aligned);
* gravity in EE1 from a ``gravity_ee1_mps2`` field when an event has one, else along EE1's
  measured force while EE1 holds the object alone (``f1 ≈ m g``), scaled to standard gravity;
* the support and push force from ``plan``, ``push_start`` and ``push`` events;
* both wrists' wrenches from ``wrenches`` events; EE2's pose from its last move.

The planner's particles are not in the log, so a replay does not show them (a note says so).
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from heftkit.behaviour.events import read_events
from heftkit.errors import ConfigError, DataFormatError
from heftkit.view.geometry import wxyz_with_z_along
from heftkit.view.scene import SceneState, empty_points

__all__ = [
    "EVENTS_DIR",
    "NO_PARTICLES_NOTE",
    "SceneBuilder",
    "TrialReplay",
    "list_trials",
    "load_trial",
    "replay_frames",
]

Array = NDArray[np.float64]

#: Folder of the event logs in a ``heftkit reproduce`` output folder.
EVENTS_DIR = "events"
#: Standard gravity, m/s² (the magnitude used when gravity comes from EE1's force).
STANDARD_GRAVITY_MPS2 = 9.80665
#: Said when a replay cannot show particles.
NO_PARTICLES_NOTE = "particles: not in the event log (the behaviour does not log them)"
#: Events that carry nothing to draw (skipped as frames).
_SILENT_KINDS = frozenset({"trace"})
#: ``<object>_g<grasp>_s<seed>_<policy>``: a trial's event-log stem.
_TRIAL_NAME = re.compile(r"^(?P<object>.+)_g(?P<grasp>\d+)_s(?P<seed>-?\d+)_(?P<policy>[a-z]+)$")


def _vec(value: Any) -> Array | None:
    """A finite (3,) vector from an event field, else None (null, missing, NaN)."""
    if value is None:
        return None
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        return None
    return arr


class SceneBuilder:
    """Folds a trial's events, in order, into the scene state after each one.

    Cheap per event (no surface fitting: the server fits the GPIS when it draws), so a
    behaviour can feed it at its own rate (:class:`~heftkit.view.live.LiveEventLog`).

    Parameters
    ----------
    base
        Fields every state starts from (a true mesh, notes).
    """

    def __init__(self, base: SceneState | None = None) -> None:
        from heftkit.behaviour.config import BehaviourConfig

        cfg = BehaviourConfig()
        self._standoff_m = float(cfg.free_standoff_m)
        self._n_free = int(cfg.free_points_per_move)
        self._state = base or SceneState()
        self._contacts: list[Array] = []
        self._normals: list[Array] = []
        self._free: list[Array] = []
        self._direction: Array | None = None
        self._ee2_loaded = False

    @property
    def state(self) -> SceneState:
        """The scene after the last event fed."""
        return self._state

    def feed(self, event: Mapping[str, Any]) -> SceneState:
        """Fold one event in and return the new state.

        Raises
        ------
        DataFormatError
            An event without ``t_s``, ``kind`` or ``state``.
        """
        try:
            t_s, kind, state = float(event["t_s"]), str(event["kind"]), str(event["state"])
        except (KeyError, TypeError, ValueError):
            raise DataFormatError(
                f"an event needs t_s, kind and state, got {dict(event)}"
            ) from None
        s = self._state.with_(t_s=t_s, state=state, caption=_caption(t_s, state, kind, event))
        handler = getattr(self, f"_on_{kind}", None)
        if handler is not None:
            s = handler(s, event)
        g = _vec(event.get("gravity_ee1_mps2"))
        if g is not None:
            s = s.with_(gravity_ee1_mps2=g)
        self._state = s
        return s

    # --------------------------------------------------------------- event kinds
    def _on_estimate(self, s: SceneState, e: Mapping[str, Any]) -> SceneState:
        com = _vec(e.get("com_m"))
        cov = e.get("com_cov_m2")
        cov_m2: Array | None
        if cov is not None:
            cov_m2 = np.asarray(cov, dtype=float).reshape(3, 3)
        else:
            std = _vec(e.get("com_std_m"))
            cov_m2 = None if std is None else np.diag(std**2)
        mass = e.get("mass_kg")
        std_kg = e.get("mass_std_kg")
        return s.with_(
            com_m=com,
            com_cov_m2=cov_m2,
            mass_kg=None if mass is None else float(mass),
            mass_std_kg=None if std_kg is None else float(std_kg),
        )

    def _on_wrenches(self, s: SceneState, e: Mapping[str, Any]) -> SceneState:
        f1 = _vec(e.get("f1_n"))
        s = s.with_(
            f1_n=f1, tau1_nm=_vec(e.get("tau1_nm")), f2_n=_vec(e.get("f2_n")),
            tau2_nm=_vec(e.get("tau2_nm")),
        )  # fmt: skip
        norm = 0.0 if f1 is None else float(np.linalg.norm(f1))
        if not self._ee2_loaded and norm > 0 and f1 is not None:
            s = s.with_(gravity_ee1_mps2=STANDARD_GRAVITY_MPS2 * f1 / norm)
        return s

    _on_reference = _on_wrenches

    def _on_touch_start(self, s: SceneState, e: Mapping[str, Any]) -> SceneState:
        self._direction = _vec(e.get("direction"))
        return self._ee2_at(s, _vec(e.get("start_m")), self._direction)

    def _on_touch(self, s: SceneState, e: Mapping[str, Any]) -> SceneState:
        start, end, normal = _vec(e.get("start_m")), _vec(e.get("end_m")), _vec(e.get("normal"))
        if start is None or end is None:
            return s
        direction = self._direction
        if direction is None and np.linalg.norm(end - start) > 0:
            direction = (end - start) / np.linalg.norm(end - start)
        travelled = float(e.get("travelled_m") or np.linalg.norm(end - start))
        free_len = travelled - (self._standoff_m if normal is not None else 0.0)
        if direction is not None and free_len > 0 and self._n_free > 0:
            steps = np.linspace(0.0, free_len, self._n_free)
            self._free.append(start + steps[:, None] * direction)
        if normal is not None:
            self._contacts.append(end)
            self._normals.append(normal)
        s = s.with_(
            contacts_m=np.array(self._contacts) if self._contacts else empty_points(),
            normals=np.array(self._normals) if self._normals else empty_points(),
            free_m=np.vstack(self._free) if self._free else empty_points(),
        )
        return self._ee2_at(s, end, direction)

    def _on_plan(self, s: SceneState, e: Mapping[str, Any]) -> SceneState:
        point = _vec(e.get("support_point_m"))
        force = _vec(e.get("support_force_n"))
        if point is None:  # a probing plan: nothing committed
            return s.with_(support_point_m=None, support_force_n=None)
        return s.with_(support_point_m=point, support_force_n=force)

    def _on_push_start(self, s: SceneState, e: Mapping[str, Any]) -> SceneState:
        point, direction = _vec(e.get("point_m")), _vec(e.get("direction"))
        force = e.get("force_n")
        push = None
        if direction is not None and force is not None and np.ndim(force) == 0:
            push = float(force) * direction / max(float(np.linalg.norm(direction)), 1e-12)
        elif force is not None:
            push = _vec(force)
        if direction is not None:
            self._direction = direction
        s = s.with_(support_point_m=point, support_force_n=push)
        return self._ee2_at(s, point, direction)

    def _on_push(self, s: SceneState, e: Mapping[str, Any]) -> SceneState:
        self._ee2_loaded = bool(e.get("in_contact", True))
        return self._ee2_at(s, _vec(e.get("point_m")), self._direction)

    def _on_retract(self, s: SceneState, e: Mapping[str, Any]) -> SceneState:
        self._ee2_loaded = False
        return s

    def _ee2_at(self, s: SceneState, point: Array | None, direction: Array | None) -> SceneState:
        if point is None:
            return s
        wxyz = s.ee2_wxyz
        if direction is not None and np.linalg.norm(direction) > 0:
            wxyz = wxyz_with_z_along(direction)
        return s.with_(ee2_position_m=point, ee2_wxyz=wxyz)


def _caption(t_s: float, state: str, kind: str, e: Mapping[str, Any]) -> str:
    extra = ""
    if kind == "outcome":
        extra = f": {e.get('outcome')} {e.get('failure_reason') or ''}".rstrip()
    elif kind == "plan":
        extra = f": {e.get('decision')} (confidence {float(e.get('confidence') or 0.0):.2f})"
    elif kind == "crash":
        extra = f": {e.get('error')}: {e.get('message')}"
    elif kind == "state":
        extra = f" (from {e.get('previous')})"
    return f"t = {t_s:.2f} s · {state} · {kind}{extra}"


def replay_frames(
    events: Iterable[Mapping[str, Any]], base: SceneState | None = None
) -> list[SceneState]:
    """The scene after each drawable event (the final ``trace`` event is not a frame)."""
    builder = SceneBuilder(base)
    return [builder.feed(e) for e in events if e.get("kind") not in _SILENT_KINDS]


@dataclass(frozen=True)
class TrialReplay:
    """A trial ready to show."""

    name: str
    """The trial, ``<object>_g<grasp>_s<seed>_<policy>``."""
    frames: tuple[SceneState, ...]
    """One scene per event, in log order (≥ 1)."""
    path: Path
    """Its event log."""


def list_trials(out_dir: str | os.PathLike[str]) -> list[str]:
    """Names of the trials with an event log in ``out_dir/events``, sorted.

    Raises
    ------
    ConfigError
        No ``events`` folder or no log in it.
    """
    folder = Path(out_dir) / EVENTS_DIR
    names = sorted(p.stem for p in folder.glob("*.jsonl")) if folder.is_dir() else []
    if not names:
        raise ConfigError(f"{out_dir}: no event logs in {folder} (run `heftkit reproduce` first)")
    return names


def _true_mesh(name: str) -> tuple[Array, NDArray[np.int64]] | None:
    """The catalogue object's mesh in EE1 at the trial's grasp, when the name is known."""
    m = _TRIAL_NAME.match(name)
    if m is None:
        return None
    from heftkit.errors import HeftkitError
    from heftkit.sweep.spec import TrialSpec
    from heftkit.sweep.statics import STATICS

    try:
        spec = TrialSpec(m["object"], int(m["grasp"]), int(m["seed"]), m["policy"], False)
        return STATICS.true_mesh_ee1(spec)
    except (HeftkitError, IndexError, KeyError):
        return None


def load_trial(out_dir: str | os.PathLike[str], trial: str | None = None) -> TrialReplay:
    """The frames of one trial of a ``heftkit reproduce`` folder (``trial`` None: the first).

    The true mesh comes from the object catalogue (at the trial's grasp, before any slip)
    when the trial's object is a built-in one.

    Raises
    ------
    ConfigError
        No event logs, or no trial named ``trial`` (the message lists the valid names).
    DataFormatError
        A malformed event log, or one with no event.
    """
    names = list_trials(out_dir)
    name = names[0] if trial is None else trial
    if name not in names:
        shown = ", ".join(names[:20]) + (" …" if len(names) > 20 else "")
        raise ConfigError(f"--trial {name!r}: no such trial in {out_dir}; valid: {shown}")
    path = Path(out_dir) / EVENTS_DIR / f"{name}.jsonl"
    events = read_events(path)
    mesh = _true_mesh(name)
    notes = [NO_PARTICLES_NOTE]
    if mesh is None:
        notes.append("true mesh: unknown (not a built-in object)")
    base = SceneState(
        true_vertices_m=None if mesh is None else mesh[0],
        true_faces=None if mesh is None else mesh[1],
        notes=tuple(notes),
    )
    frames = replay_frames(events, base)
    if not frames:
        raise DataFormatError(f"{path}: no event to show")
    return TrialReplay(name=name, frames=tuple(frames), path=path)
