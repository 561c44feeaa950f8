"""The MuJoCo robot behind ``heftkit reproduce --sim mujoco``: the one module that wires
:class:`~heftkit.sim.mujoco.MujocoRobot` to the behaviour
(:func:`~heftkit.behaviour.run_behaviour`) for a sweep.

Every trial builds the scene for its object and grasp (the hand grips, lifts, and the
support goes away), then runs the unchanged behaviour on it. Failures are classified the
paper's way, with the moment and the cause in ``failure_detail``:

* ``out_of_reach``: no placement lets the hand grip, lift and turn the object within reach
  and joint limits, or no pinch grip fits the hand at the grasp;
* ``collision``: a robot link touches the object (set-up or behaviour motion);
* ``slip``: the object moved in the hand beyond the tolerance (truth-based
  :class:`~heftkit.sim.mujoco.GraspSlipError`, or the behaviour's own detector).

A trial with ``slip_injected`` gets one real, bounded slip :data:`SLIP_START_S` after the
behaviour starts (inside its first COM-probe dwells, as in the statics backend): the grip
drops to :data:`SLIP_GRIP_SHARE` until the object has turned 0.2 rad or moved 30 mm in the
hand, then holds again, so the behaviour can detect it, recover and go on. The robot's
ground-truth slips (injected, and grip slips past ``MujocoConfig.slip_truth_m``) fill
``slips_true`` and score the false alarms like the statics backend. MuJoCo has no kick model here:
the COM-probe figures run without a kick. ``mujoco`` is imported only inside the functions
(it takes seconds), so listing the backends stays fast.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial.transform import Rotation

from heftkit.behaviour.events import EventLog
from heftkit.behaviour.result import TrialResult
from heftkit.errors import CollisionError, ConfigError, ReachLimitError
from heftkit.report.com_probe import probe_com
from heftkit.sweep.backend import Backend, ComProbeRun, MeshArrays
from heftkit.sweep.spec import TrialSpec
from heftkit.sweep.statics import (
    PAPER_OBJECTS,
    PROBE_DWELL_S,
    SLIP_START_S,
    _builtin,
    _from_file,
    _object,
    robot_seed,
    score_slips,
)
from heftkit.sweep.trace import TrialOutput, TrialTrace, not_run

#: Largest wrist turn a placement is checked for (``sim.mujoco.placement``), rad.
CHECKED_TURN_RAD = 0.35

if TYPE_CHECKING:
    from heftkit.sim.mujoco import MujocoRobot
    from heftkit.sim.mujoco.frames import FrameRecorder

#: Folder of the rendered trials' frames in a sweep's output folder.
FRAMES_DIR = "frames"

__all__ = ["FRAMES_DIR", "MUJOCO", "SLIP_GRIP_SHARE", "SLIP_START_S", "frames_dir", "run_trial"]

#: Share of the grip force and pad friction left while an injected slip lasts: the friction
#: still carries the weight (no drop) but not the moment, so the object turns in the hand.
SLIP_GRIP_SHARE = 0.1


def _robot(spec: TrialSpec) -> MujocoRobot:
    from heftkit.sim.mujoco import MujocoRobot

    return MujocoRobot(_object(spec), spec.grasp, seed=robot_seed(spec))


def _setup_failure(spec: TrialSpec, reason: str, detail: str) -> TrialOutput:
    return not_run(spec, reason, detail)


def _build(spec: TrialSpec, events: EventLog) -> MujocoRobot | TrialOutput:
    """The trial's robot holding the object, or the set-up failure as a trial output."""
    from heftkit.sim.mujoco import GraspSlipError

    failures: list[tuple[type[Exception], str, str]] = [
        (ReachLimitError, "out_of_reach", "the holding hand cannot grip and lift the object"),
        (ConfigError, "out_of_reach", "no pinch grip fits the hand at this grasp"),
        (CollisionError, "collision", "the robot touches the object while gripping"),
        (GraspSlipError, "slip", "the object slipped in the hand during the lift"),
    ]
    try:
        return _robot(spec)
    except (ReachLimitError, ConfigError, CollisionError, GraspSlipError) as exc:
        for kind, reason, what in failures:
            if isinstance(exc, kind):
                events.emit("outcome", 0.0, "start", outcome="failure", failure_reason=reason)
                return _setup_failure(spec, reason, f"{what}: {exc}")
        raise  # pragma: no cover - every caught kind is listed


def frames_dir(events: EventLog, spec: TrialSpec) -> Path | None:
    """Where a rendered trial's frames go: ``DIR/frames/<trial>/`` beside the sweep's
    ``DIR/events/<trial>.jsonl`` (None for an in-memory event log)."""
    if events.path is None:
        return None
    return events.path.parent.parent / FRAMES_DIR / spec.name


def _recorder(robot: MujocoRobot, spec: TrialSpec, events: EventLog) -> FrameRecorder | None:
    """The trial's frame recorder subscribed to ``events``, or None (a ``render_skipped``
    event says why when frames were asked for)."""
    from heftkit.sim.mujoco.frames import FrameRecorder

    out = frames_dir(events, spec)
    if out is None:
        events.emit("render_skipped", robot.time_s, "start", reason="the event log is in memory")
        return None
    engine = robot.motion.engine
    focus = (engine.object_body, *engine.hand_bodies.values())
    try:
        recorder = FrameRecorder(engine.model, engine.data, out, focus)
    except Exception as exc:  # no GL context: the trial runs on without frames
        events.emit("render_skipped", robot.time_s, "start", reason=str(exc).splitlines()[0])
        return None
    recorder.capture(robot.time_s, "start")
    events.subscribe(recorder.on_event)
    return recorder


def run_trial(spec: TrialSpec, events: EventLog) -> TrialOutput:
    """One trial of the Fig. 8 behaviour on the MuJoCo robot (with ``spec.render``, a frame
    of the scene at each state change in :func:`frames_dir`)."""
    from heftkit.behaviour import run_behaviour, to_trial_result

    if spec.render:
        from heftkit.sim.offscreen import use_offscreen_gl

        use_offscreen_gl()
    built = _build(spec, events)
    if isinstance(built, TrialOutput):
        return built
    robot = built
    if spec.slip_injected:
        robot.inject_slip(robot.time_s + SLIP_START_S, grip_share=SLIP_GRIP_SHARE)
    recorder = _recorder(robot, spec, events) if spec.render else None
    try:
        report = run_behaviour(robot, events=events, policy=spec.policy, seed=spec.seed)
    finally:
        if recorder is not None:
            recorder.close()
    slips = robot.slip_events
    slip_start, alarms = score_slips(slips, report.slip_detections_t_s)
    result = to_trial_result(
        report,
        object_name=spec.object,
        grasp=spec.grasp,
        seed=spec.seed,
        slip_injected=spec.slip_injected,
        slip_start_t_s=slip_start,
    )
    result = dataclasses.replace(result, slips_true=len(slips), false_alarms=alarms)
    result = _classify(result, robot.time_s - slip_start if slips else float("nan"))
    return TrialOutput(result, TrialTrace.of_report(report))


def _classify(result: TrialResult, since_slip_s: float) -> TrialResult:
    """The robot's own slip error (a RobotError to the behaviour) as the ``slip`` reason;
    when the behaviour had not detected the slip itself, the delay ``since_slip_s`` (s,
    from the first ground-truth slip to the error; NaN without one) is the detection
    delay of a trial with an injected slip."""
    if result.failure_reason == "robot_error" and "GraspSlipError" in result.failure_detail:
        detected = result.slip_detected_s
        if result.slip_injected and not np.isfinite(detected):
            detected = since_slip_s
        return dataclasses.replace(result, failure_reason="slip", slip_detected_s=detected)
    return result


def _true_mesh_ee1(spec: TrialSpec) -> MeshArrays:
    from heftkit.sim.mujoco.config import MujocoConfig
    from heftkit.sim.mujoco.grip import hand_grasp
    from heftkit.sim.mujoco.motion import Motion

    obj = _object(spec)
    cfg = MujocoConfig()
    if cfg.reseat_grips > 0:
        # the grip the robot holds after its seat check (it may re-seat): build it (seconds)
        grip = Motion(obj, spec.grasp, cfg).grasp
    else:
        grip = hand_grasp(obj, spec.grasp, grooves=cfg.grooved_pads)
    T_ee1_object = grip.T_object_sensor.inverse()
    vertices = T_ee1_object.apply(np.asarray(obj.mesh.vertices, dtype=float))
    return np.asarray(vertices, dtype=float), np.asarray(obj.mesh.faces, dtype=np.int64)


def _probe_turns_deg() -> tuple[tuple[float, float, float], ...]:
    """The Fig. 3/4c probe within the turns a placement is checked for: the start pose,
    then EE1 turned by the largest checked turn about x, then about y (relative turns,
    EE1 frame, deg)."""
    a = float(np.rad2deg(CHECKED_TURN_RAD))
    second = (
        Rotation.from_rotvec([-a, 0.0, 0.0], degrees=True)
        * Rotation.from_rotvec([0.0, a, 0.0], degrees=True)
    ).as_rotvec(degrees=True)
    return ((a, 0.0, 0.0), (float(second[0]), float(second[1]), float(second[2])))


def _com_probe(spec: TrialSpec, kick: bool) -> ComProbeRun:
    """A COM probe of the trial's robot (no kick model in MuJoCo: ``kick`` is ignored).

    The probe's turns stay within the checked ones; a grasp whose set-up or probe fails
    (reach, collision, slip) hands over to the object's next grasp."""
    from heftkit.sim.mujoco import GraspSlipError

    del kick
    n = max(len(_object(spec).grasps), 1)
    last: Exception | None = None
    for k in range(n):
        trial = dataclasses.replace(spec, grasp=(spec.grasp + k) % n, slip_injected=False)
        try:
            robot = _robot(trial)
            probe = probe_com(
                robot, PROBE_DWELL_S, _probe_turns_deg(), true_com_m=robot.truth_com_ee1_m()
            )
        except (ReachLimitError, ConfigError, CollisionError, GraspSlipError) as exc:
            last = exc
            continue
        return ComProbeRun(probe, None)
    assert last is not None
    raise last


#: The MuJoCo robot's backend.
MUJOCO = Backend(
    name="mujoco",
    object_names=lambda: PAPER_OBJECTS,
    builtin_object=_builtin,
    file_object=_from_file,
    run_trial=run_trial,
    true_mesh_ee1=_true_mesh_ee1,
    com_probe=_com_probe,
    physics=True,
    kick_model=False,
)
