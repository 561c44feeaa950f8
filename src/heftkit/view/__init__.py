"""The web operator view (issue 12): what the robot believes, in the holding hand's frame.

At the edge of the data flow, beside :mod:`heftkit.sweep` and :mod:`heftkit.cli`: it reads
event logs and the CLI's files and draws them with viser (the optional ``[view]`` extra,
imported only when a server starts). :mod:`~heftkit.view.scene` is what is drawn,
:mod:`~heftkit.view.replay` turns event logs into scenes, :mod:`~heftkit.view.single` one
plan, :mod:`~heftkit.view.surface` the GPIS mesh, :mod:`~heftkit.view.server` the viser
server, and :mod:`~heftkit.view.live` streams from user code without blocking it.
"""

from heftkit.view.live import LiveEventLog, LiveView
from heftkit.view.replay import SceneBuilder, TrialReplay, list_trials, load_trial, replay_frames
from heftkit.view.scene import SceneState
from heftkit.view.server import DEFAULT_HOST, DEFAULT_PORT, NODES, ViewServer
from heftkit.view.single import plan_scene

__all__ = [
    "DEFAULT_HOST",
    "DEFAULT_PORT",
    "NODES",
    "LiveEventLog",
    "LiveView",
    "SceneBuilder",
    "SceneState",
    "TrialReplay",
    "ViewServer",
    "list_trials",
    "load_trial",
    "plan_scene",
    "replay_frames",
]
