"""What a sweep needs from a simulator: the :class:`Backend` bundle of functions.

The statics simulator's bundle is :data:`heftkit.sweep.statics.STATICS` (the one module that
wires :mod:`heftkit.sim` and the behaviour together); tests pass a fake one. Functions must
be module-level so a process pool can pickle :attr:`Backend.run_trial`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from heftkit.report.com_probe import ComProbe
from heftkit.sweep.runner import TrialFn
from heftkit.sweep.spec import ObjectSource, TrialSpec

__all__ = ["Backend", "ComProbeRun", "MeshArrays"]

#: A triangle mesh as (vertices (v, 3) m, faces (f, 3)).
MeshArrays = tuple[NDArray[np.float64], NDArray[np.int64]]


@dataclass(frozen=True)
class ComProbeRun:
    """A COM probe of one trial's robot, for Figs. 3 and 4c."""

    probe: ComProbe
    """The estimate through the probe."""
    kick_span_s: tuple[float, float] | None
    """Robot-clock window of the kick, s (None: no kick)."""


@dataclass(frozen=True)
class Backend:
    """The simulator side of ``heftkit reproduce``."""

    name: str
    """Name given to ``--sim`` (e.g. ``"statics"``)."""
    object_names: Callable[[], Sequence[str]]
    """The built-in objects (the default ``--objects``)."""
    builtin_object: Callable[[str], ObjectSource]
    """A built-in object by name; raises ConfigError listing the valid names."""
    file_object: Callable[[str], ObjectSource]
    """An object from an object file; raises DataFormatError (file, field, problem)."""
    run_trial: TrialFn
    """Runs one trial (module-level function)."""
    true_mesh_ee1: Callable[[TrialSpec], MeshArrays]
    """The object's true mesh in the trial's EE1 frame at its grasp (Fig. 6)."""
    com_probe: Callable[[TrialSpec, bool], ComProbeRun]
    """A COM probe of the trial's robot, with a kick or without (Figs. 3, 4c)."""
    physics: bool = False
    """Whether the simulator is independent physics (default False): the report then also
    judges issue 10's targets and scores a forced slip's trial apart, never in Table I
    (:mod:`heftkit.report.targets_physics`)."""
    kick_model: bool = True
    """Whether ``com_probe``'s kick argument adds a kick (default True). False (MuJoCo: no
    kick model): the kicked probe is the clean one, and the report does not run it twice."""
