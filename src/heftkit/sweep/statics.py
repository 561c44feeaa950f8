"""The statics simulator behind ``heftkit reproduce --sim statics``: the one module that wires
:mod:`heftkit.sim` (objects, :class:`~heftkit.sim.statics.StaticsRobot`) to the behaviour
(:func:`~heftkit.behaviour.run_behaviour`) for a sweep.

Every trial runs with the simulator's grip limit, support friction, sensor noise, bias and
drift, and :data:`KICKS_PER_TRIAL` kick(s); a trial with ``slip_injected`` gets one
in-hand slip starting at :data:`SLIP_START_S`. The robot's seed depends on the sweep seed,
the object and the grasp, not on the policy, so both policies run the very same trials.
"""

from __future__ import annotations

import zlib
from collections.abc import Sequence
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from heftkit.behaviour.events import EventLog
from heftkit.errors import ConfigError, ReachLimitError
from heftkit.report.com_probe import probe_com
from heftkit.sweep.backend import Backend, ComProbeRun, MeshArrays
from heftkit.sweep.spec import ObjectSource, TrialSpec
from heftkit.sweep.trace import TrialOutput, TrialTrace, not_run

if TYPE_CHECKING:
    from heftkit.sim.objects import SimObject
    from heftkit.sim.statics import StaticsRobot
    from heftkit.sim.statics.slip import SlipEvent

__all__ = [
    "KICKS_PER_TRIAL",
    "PAPER_OBJECTS",
    "SLIP_MATCH_WINDOW_S",
    "SLIP_START_S",
    "STATICS",
    "robot_seed",
    "score_slips",
]

#: The paper's five objects (Table I), the default ``--objects``.
PAPER_OBJECTS: tuple[str, ...] = ("chair", "hand_truck", "pallet", "stanchion", "truss")
#: Robot-clock time an injected slip starts, s: inside the first COM-probe dwells, while
#: the wrist is still, where the paper's slips showed.
SLIP_START_S = 3.0
#: External kicks on the object per trial (the issue's "kicks on").
KICKS_PER_TRIAL = 1
#: A slip detection within this long after a ground-truth slip's start is that slip's
#: (late perhaps, but no false alarm), s: longer than any single motion of a trial.
SLIP_MATCH_WINDOW_S = 15.0
#: Length of each dwell of the Figs. 3/4c COM probe, s.
PROBE_DWELL_S = 3.0


def robot_seed(spec: TrialSpec) -> int:
    """The simulator's seed of a trial: from (seed, object, grasp), the same for every policy."""
    seq = np.random.SeedSequence([spec.seed, zlib.crc32(spec.object.encode("utf-8")), spec.grasp])
    return int(seq.generate_state(1)[0])


def _load_file(path: str) -> SimObject:
    """The object in an object file (``heftkit.sim.objects.load_object_file``)."""
    import importlib

    loader = getattr(importlib.import_module("heftkit.sim.objects"), "load_object_file", None)
    if loader is None:  # the object-file loader lands with the robot-sim branch
        raise ConfigError("--object-file is not available in this build (no object-file loader)")
    obj: SimObject = loader(path)
    return obj


def _object(spec: TrialSpec) -> SimObject:
    if spec.object_file is not None:
        return _load_file(spec.object_file)
    from heftkit.sim.objects import get_object

    return get_object(spec.object)


def _robot(
    spec: TrialSpec, *, kicks: int, slip: bool, kick_window_s: float | None = None
) -> StaticsRobot:
    from heftkit.sim.logs import KickConfig
    from heftkit.sim.statics import SlipInjection, StaticsConfig, StaticsRobot

    extra = {} if kick_window_s is None else {"kick_window_s": kick_window_s}
    config = StaticsConfig(
        slips=(SlipInjection(t_s=SLIP_START_S),) if slip else (),
        kicks=KickConfig(n_kicks=kicks),
        **extra,  # type: ignore[arg-type]
    )
    return StaticsRobot(_object(spec), spec.grasp, config, seed=robot_seed(spec))


def _unreachable(spec: TrialSpec, exc: ReachLimitError) -> TrialOutput:
    return not_run(spec, "out_of_reach", f"the holding hand cannot reach this grasp: {exc}")


def score_slips(slips: Sequence[SlipEvent], detections_t_s: Sequence[float]) -> tuple[float, int]:
    """Score a trial's slip detections against the simulator's ground truth.

    Every slip counts, injected or caused by the grip limit (a detection of a grip slip is
    a true positive). Returns the start the detection delay is measured from (the
    injected slip's when there is one, else the first slip's; 0 with none, so a detection
    in a trial without a slip shows as a number) and the false alarms: detections with no
    slip started in the :data:`SLIP_MATCH_WINDOW_S` before them.
    """
    starts = np.array([s.t_s for s in slips], dtype=float)
    injected = [s.t_s for s in slips if s.cause == "injected"]
    start = float(injected[0]) if injected else (float(starts[0]) if len(starts) else 0.0)
    alarms = sum(
        1 for t in detections_t_s if not np.any((starts <= t) & (starts >= t - SLIP_MATCH_WINDOW_S))
    )
    return start, alarms


def run_trial(spec: TrialSpec, events: EventLog) -> TrialOutput:
    """One trial of the Fig. 8 behaviour on the statics robot."""
    from heftkit.behaviour import run_behaviour, to_trial_result

    try:
        robot = _robot(spec, kicks=KICKS_PER_TRIAL, slip=spec.slip_injected)
    except ReachLimitError as exc:
        events.emit("outcome", 0.0, "start", outcome="failure", failure_reason="out_of_reach")
        return _unreachable(spec, exc)
    report = run_behaviour(robot, events=events, policy=spec.policy, seed=spec.seed)
    start, alarms = score_slips(robot.slip_events, report.slip_detections_t_s)
    result = to_trial_result(
        report,
        object_name=spec.object,
        grasp=spec.grasp,
        seed=spec.seed,
        slip_injected=spec.slip_injected,
        slip_start_t_s=start,
    )
    result = replace(result, slips_true=len(robot.slip_events), false_alarms=alarms)
    return TrialOutput(result, TrialTrace.of_report(report))


def _builtin(name: str) -> ObjectSource:
    from heftkit.sim.objects import get_object

    return ObjectSource(name, len(get_object(name).grasps))


def _from_file(path: str) -> ObjectSource:
    obj = _load_file(path)
    return ObjectSource(obj.name, len(obj.grasps), file=str(path))


def _true_mesh_ee1(spec: TrialSpec) -> MeshArrays:
    obj = _object(spec)
    T_ee1_object = obj.grasps[spec.grasp].T_object_ee1().inverse()
    vertices = T_ee1_object.apply(np.asarray(obj.mesh.vertices, dtype=float))
    return np.asarray(vertices, dtype=float), np.asarray(obj.mesh.faces, dtype=np.int64)


def _com_probe(spec: TrialSpec, kick: bool) -> ComProbeRun:
    from heftkit.report.com_probe import DEFAULT_TURNS_DEG

    window = PROBE_DWELL_S * (len(DEFAULT_TURNS_DEG) + 1)
    robot = _robot(spec, kicks=1 if kick else 0, slip=False, kick_window_s=window)
    probe = probe_com(robot, PROBE_DWELL_S, true_com_m=robot.com_ee1_m())
    times = getattr(robot, "kick_times_s", None)
    span = None
    if kick and times is not None and len(times):
        span = (float(times[0]), float(times[0]) + robot.config.kicks.duration_s)
    return ComProbeRun(probe, span)


#: The statics simulator's backend.
STATICS = Backend(
    name="statics",
    object_names=lambda: PAPER_OBJECTS,
    builtin_object=_builtin,
    file_object=_from_file,
    run_trial=run_trial,
    true_mesh_ee1=_true_mesh_ee1,
    com_probe=_com_probe,
)
