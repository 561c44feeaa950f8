"""The running trial: the one object through which the behaviour touches the robot.

:class:`Trial` wraps a :class:`~heftkit.behaviour.robot.Robot` with what every state needs:
the current state name and the event log (every action and reading is logged), counters and
caps (touches, wrist turns, robot-clock time), the EE1 dwell streams the payload estimator
fits, the contacts and free space the shape model is fitted from, the wrench-norm time
series of Fig. 9, and the slip watch that every still reading passes through.

Ends of a trial are exceptions: :class:`TrialStop` (a failure with a reason from
:data:`~heftkit.behaviour.result.FAILURE_REASONS` and a detail) and :class:`SlipDetected`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit.behaviour.config import BehaviourConfig
from heftkit.behaviour.events import EventLog
from heftkit.behaviour.readings import (
    WrenchSummary,
    per_sample_paper_norm,
    summarise,
    to_samples,
)
from heftkit.behaviour.robot import (
    GuardedMove,
    PushResult,
    Robot,
    RobotClock,
    RobotLimits,
    WrenchStream,
)
from heftkit.behaviour.slip import SlipEvidence, SlipWatch
from heftkit.errors import ImplausibleEstimateError, InsufficientDataError, ReachLimitError
from heftkit.estimation import JointPayloadEstimator, PayloadConfig, PayloadEstimate

__all__ = ["SlipDetected", "Trial", "TrialStop"]

Array = NDArray[np.float64]

#: Least samples after the wrist stopped a turn's stream must hold to give the steady load.
_MIN_TAIL = 10
#: Quaternions with |⟨q₁, q₂⟩| above this are one orientation (within ~0.1°).
_SAME_QUAT_DOT = 1.0 - 1e-6


class TrialStop(Exception):
    """The trial ends in failure (``reason`` from FAILURE_REASONS, ``detail`` one line)."""

    def __init__(self, reason: str, detail: str) -> None:
        super().__init__(f"{reason}: {detail}")
        self.reason = reason
        self.detail = detail


class SlipDetected(Exception):
    """The object slipped in the hand."""

    def __init__(self, evidence: SlipEvidence) -> None:
        super().__init__(f"slip detected at t = {evidence.t_s:.2f} s ({evidence.source})")
        self.evidence = evidence


class Trial:
    """One trial's state and robot access (module docstring)."""

    def __init__(self, robot: Robot, config: BehaviourConfig, events: EventLog) -> None:
        self.robot = robot
        self.config = config
        self.log = events
        self.limits: RobotLimits = robot.limits
        self.state = "start"
        self.t_s = 0.0
        self.t0_s: float | None = None
        self.touches = 0
        self.reach_refusals = 0
        """Guarded moves the arm refused for its reach (``ReachLimitError``: no clear route
        to the start, a line it cannot follow at the edge of its reach)."""
        self.wrist_turns = 0
        self.pushes = 0
        self.series_t: list[Array] = []
        self.series_ee1: list[Array] = []
        self.series_ee2: list[Array] = []
        self.dwells: list[WrenchStream] = []
        self.contacts: list[Array] = []
        self.normals: list[Array] = []
        self.free: list[Array] = []
        self.estimate: PayloadEstimate | None = None
        self.initial: WrenchSummary | None = None
        self.last: WrenchSummary | None = None
        self.slip_watch = SlipWatch(config.slip)
        self.slip: SlipEvidence | None = None
        self.slip_recoveries = 0
        self.com_before_slip: tuple[Array, Array] | None = None
        """The COM (3,) (EE1 frame, m) and its covariance (3, 3) (m²) of the estimate the
        last slip made :meth:`forget_object` drop (None before any slip, or when there was
        none): a slip moves the object a little in the hand, so the shape probes aim with
        it where a one-pose estimate after the slip leaves the COM's height unknown."""
        self.in_contact = False
        self.still_load: tuple[Array, Array, Array] | None = None
        """The EE1 force (3,) N, torque (3,) N·m (medians) and gravity (3,) m/s², sensor
        frame, of the newest still reading at the present EE1 pose with EE2 off the object
        that the slip watch passed: the object's steady load (None when there is none, or
        after a wrist turn or a slip). The slip watches judge a change against it too (a
        kick filling a watch's first samples is no slip) and the COM probe's worst-case
        torque is anchored on it."""
        self.held_torque_nm = 0.0
        """The largest EE1 torque norm of a still reading (EE2 off the object) the slip
        watch passed, N·m: what the grip has been seen to hold."""
        self.R_lift: Rotation | None = None
        self.max_tilt_deg = config.wrist_max_tilt_deg
        """Largest COM-probe tilt now (halved after each slip: a turn that loaded the grip
        past its limit is not repeated)."""
        self.torque_ceiling_nm = float("inf")
        """Largest EE1 torque a COM-probe pose may be predicted to cause, N·m (set at lift
        from the hold's own torque, lowered to the settled torque after a slip)."""

    # ------------------------------------------------------------------ logging
    def emit(self, kind: str, **data: Any) -> None:
        """Log an event at the current robot time, in the current state."""
        self.log.emit(kind, self.t_s, self.state, **data)

    def enter(self, state: str, **data: Any) -> None:
        """Move to ``state`` (logged as a ``state`` event with the previous state)."""
        previous, self.state = self.state, state
        self.emit("state", previous=previous, **data)

    def sync_clock(self) -> None:
        """Move the clock to the robot's own (a :class:`RobotClock`), when it is ahead:
        motions that return no readings take robot time too (with the MuJoCo robot's
        motion streams off, the clock stood still through every touch before, and the cap
        was judged at the next still reading)."""
        if isinstance(self.robot, RobotClock):
            self._clock_to(float(self.robot.time_s))

    def _clock_to(self, t_s: float) -> None:
        """Move the clock to ``t_s`` (s) unless it is already later: it never runs back."""
        self.t_s = max(self.t_s, t_s)

    def time_left_s(self) -> float:
        """Robot time left of ``config.max_duration_s``, s (all of it before the first
        reading)."""
        self.sync_clock()
        if self.t0_s is None:
            return self.config.max_duration_s
        return self.config.max_duration_s - (self.t_s - self.t0_s)

    def check_time(self) -> None:
        """Stop with ``time_limit`` past ``config.max_duration_s`` of robot time."""
        if self.time_left_s() < 0.0:
            assert self.t0_s is not None
            raise TrialStop(
                "time_limit",
                f"the trial used {self.t_s - self.t0_s:.0f} s of robot time, above the cap of "
                f"{self.config.max_duration_s:.0f} s (raise BehaviourConfig.max_duration_s)",
            )

    # ------------------------------------------------------------------ sensing
    def read(
        self,
        duration_s: float,
        *,
        dwell: bool = False,
        watch: bool = True,
        predict: bool | None = None,
    ) -> WrenchSummary:
        """Read both sensors for ``duration_s``; record, summarise, log and watch for slip.

        ``dwell`` keeps the EE1 stream for the payload estimator (EE2 off the object).
        ``predict`` (default: ``dwell``) checks the stream's start against the torque the
        estimate predicts (the first reading after a wrist turn).

        Raises
        ------
        SlipDetected
            The slip watch saw a slip in this stream.
        """
        stream = self.robot.read_wrenches(duration_s)
        if self.t0_s is None:
            self.t0_s = float(stream.t_s[0])
        self._clock_to(float(stream.t_s[-1]))
        self.series_t.append(stream.t_s)
        self.series_ee1.append(per_sample_paper_norm(stream.ee1))
        self.series_ee2.append(per_sample_paper_norm(stream.ee2))
        summary = summarise(stream)
        self.last = summary
        self.emit("wrenches", duration_s=duration_s, **summary.as_event(self.limits))
        if watch and (dwell if predict is None else predict) and self.estimate is not None:
            est = self.estimate
            evidence = self.slip_watch.against_estimate(
                stream,
                est.mass_kg,
                est.com_m,
                est.com_cov_m2,
                est.torque_bias_nm,
                self.gravity_ee1(),
            )
            if evidence is not None:
                raise SlipDetected(evidence)
        if dwell:
            self.dwells.append(stream)
        if watch:
            evidence = self.slip_watch.feed(stream)
            if evidence is not None:
                raise SlipDetected(evidence)
            if not self.in_contact:
                torque = float(np.linalg.norm(summary.tau1_nm))
                self.held_torque_nm = max(self.held_torque_nm, torque)
                self.still_load = (
                    summary.f1_n.copy(),
                    summary.tau1_nm.copy(),
                    self.gravity_ee1(),
                )
        return summary

    def gravity_ee1(self) -> Array:
        """Gravity in the EE1 frame now (3,), m/s²."""
        g: Array = self.robot.T_world_ee1().rotation.inv().apply(self.limits.gravity_world_mps2)
        return g

    def fit_estimate(self) -> PayloadEstimate:
        """Mass, COM and bias from every dwell so far (logged; checked for a COM jump)."""
        g = float(np.linalg.norm(self.limits.gravity_world_mps2))
        samples = to_samples(self.dwells, self.limits.gravity_world_mps2)
        try:
            fit = JointPayloadEstimator(PayloadConfig(gravity_mps2=g)).fit(samples)
        except (InsufficientDataError, ImplausibleEstimateError):
            if len(self.dwells) < 2:
                raise
            # The robust fit rejected every sample, or found dwells that cannot be one rigid
            # body: the object moved in the hand between them (a slip during a motion).
            raise SlipDetected(
                SlipEvidence(self.t_s, self.t_s, float("nan"), float("nan"), "fit_rejects")
            ) from None
        est = fit.estimate_
        before = self.estimate
        n_last = len(self.dwells[-1].t_s)
        used_last = float(np.mean(np.asarray(fit.used_mask_, dtype=bool)[-n_last:]))
        self.estimate = est
        self.emit(
            "estimate",
            mass_kg=est.mass_kg,
            mass_std_kg=est.mass_std_kg,
            com_m=est.com_m,
            com_std_m=np.sqrt(np.clip(np.diag(est.com_cov_m2), 0.0, None)),
            n_used=est.n_used,
            warnings=list(est.warnings),
        )
        if before is not None and len(self.dwells) > 1:
            evidence = self.slip_watch.inconsistent_dwell(used_last, self.t_s)
            if evidence is not None:
                raise SlipDetected(evidence)
        if before is not None:
            evidence = self.slip_watch.com_jump(
                before.com_m, before.com_cov_m2, est.com_m, self.t_s, est.com_cov_m2
            )
            if evidence is not None:
                raise SlipDetected(evidence)
        return est

    # ------------------------------------------------------------------ acting
    def turn(self, rotvec_ee1_rad: Array) -> None:
        """Turn the wrist (counted, logged; a new slip watch after the motion). EE2 is
        taken off the object first if a touch left it there."""
        self.check_time()
        if self.in_contact:
            self.retract()
        self.emit(
            "turn",
            rotvec_ee1_rad=rotvec_ee1_rad,
            angle_deg=float(np.degrees(np.linalg.norm(rotvec_ee1_rad))),
        )
        load = self.still_load
        still_before = None if load is None else (load[1], load[2])
        force_before = None if load is None else load[0]
        stream = self.robot.turn_wrist(rotvec_ee1_rad)
        self.sync_clock()
        self.wrist_turns += 1
        self.still_load = None  # a new pose
        self.slip_watch.reset(None, _settled_tail(stream))
        if stream is None or len(stream.t_s) == 0:
            return
        self._record_stream(stream)
        est = self.estimate
        if est is not None:
            evidence = self.slip_watch.during_turn(
                stream,
                est.mass_kg,
                est.com_m,
                est.com_cov_m2,
                self.limits.gravity_world_mps2,
                still_before,
                force_before,
            )
            if evidence is not None:
                raise SlipDetected(evidence)

    def guarded(self, start_m: Array, direction: Array, distance_m: float) -> GuardedMove:
        """One guarded move of EE2 (counted, logged); contacts and free space recorded."""
        self.check_time()
        if self.touches >= self.config.max_touches:
            raise TrialStop(
                "shape_not_confident",
                f"the touch cap ({self.config.max_touches}) is reached",
            )
        threshold = max(self.config.contact_force_n, self.limits.min_contact_force_n)
        distance = min(distance_m, self.limits.max_guarded_distance_m)
        self.emit("touch_start", start_m=start_m, direction=direction, max_distance_m=distance)
        try:
            move = self.robot.guarded_move(start_m, direction, distance, threshold)
        except ReachLimitError:
            self.reach_refusals += 1
            raise
        self.touches += 1  # a refused move (an exception above) moved nothing
        self.in_contact = move.contact  # a contact leaves EE2 pressing on the object
        # ... as a held push
        self.slip_watch.reset(move.end_m if move.contact else None, self._steady_load())
        self._watch_motion(move.wrenches, move.end_m if move.contact else None)
        travelled = move.travelled_m
        free_len = travelled - (self.config.free_standoff_m if move.contact else 0.0)
        n_free = self.config.free_points_per_move
        if free_len > 0 and n_free > 0:
            s = np.linspace(0.0, free_len, n_free)
            self.free.append(move.start_m + s[:, None] * direction)
        if move.contact and move.normal is not None:
            self.contacts.append(move.end_m.copy())
            self.normals.append(move.normal.copy())
        self.sync_clock()
        self.emit(
            "touch",
            outcome=move.outcome,
            start_m=move.start_m,
            end_m=move.end_m,
            normal=move.normal,
            travelled_m=travelled,
        )
        return move

    def push(self, point_m: Array, direction: Array, force_n: float) -> PushResult:
        """Push EE2 (logged; a new slip watch after it)."""
        self.check_time()
        self.emit("push_start", point_m=point_m, direction=direction, force_n=force_n)
        res = self.robot.push(point_m, direction, force_n)
        self.pushes += 1
        self.in_contact = res.in_contact
        # while EE2 holds the push, the watch takes what EE2 measures out of EE1's reading
        self.slip_watch.reset(res.point_m if res.in_contact else None, self._steady_load())
        self._watch_motion(res.wrenches, res.point_m if res.in_contact else None)
        self.sync_clock()
        self.emit(
            "push",
            point_m=res.point_m,
            force_n=res.force_n,
            in_contact=res.in_contact,
            slid=res.slid,
        )
        return res

    def retract(self, *, watch: bool = True) -> None:
        """Take EE2 off the object (logged; the readings during it watched for slip unless
        ``watch`` is False: the retract after a detected slip)."""
        stream = self.robot.retract()
        self.in_contact = False
        self.slip_watch.reset(None, self._steady_load())
        self.sync_clock()
        self.emit("retract")  # logged before a slip its readings may show
        if watch:
            self._watch_motion(stream, None)
        elif stream is not None and len(stream.t_s):
            self._clock_to(float(stream.t_s[-1]))

    def _steady_load(self) -> tuple[Array, Array] | None:
        """EE1's force (3,) and torque (3,) of :attr:`still_load`, for the slip watch."""
        return None if self.still_load is None else (self.still_load[0], self.still_load[1])

    def _watch_motion(self, stream: WrenchStream | None, contact_point_m: Array | None) -> None:
        """Record what a motion of EE2 streamed (Fig. 9 series, the clock) and watch it for
        a slip (:meth:`SlipWatch.during_motion`); nothing when the driver streamed none.

        Raises
        ------
        SlipDetected
            The object slipped in the hand during the motion.
        """
        if stream is None or len(stream.t_s) == 0:
            return
        self._record_stream(stream)
        evidence = self.slip_watch.during_motion(stream, contact_point_m)
        if evidence is not None:
            raise SlipDetected(evidence)

    def _record_stream(self, stream: WrenchStream) -> None:
        """A motion's readings into the Fig. 9 series; the clock to its end (never back:
        :meth:`sync_clock` may have moved it to the robot's)."""
        self._clock_to(float(stream.t_s[-1]))
        self.series_t.append(stream.t_s)
        self.series_ee1.append(per_sample_paper_norm(stream.ee1))
        self.series_ee2.append(per_sample_paper_norm(stream.ee2))

    # ------------------------------------------------------------------ data
    def contact_arrays(self) -> tuple[Array, Array]:
        """Contacts (k, 3) and their outward normals (k, 3), EE1, m."""
        if not self.contacts:
            return np.zeros((0, 3)), np.zeros((0, 3))
        return np.array(self.contacts), np.array(self.normals)

    def free_array(self) -> Array:
        """Free-space points (f, 3), EE1, m."""
        return np.vstack(self.free) if self.free else np.zeros((0, 3))

    def forget_object(self) -> None:
        """After a slip: the object moved in the hand, so dwells, contacts and the
        estimate no longer describe it (the estimate's COM is kept as
        :attr:`com_before_slip`)."""
        if self.estimate is not None:
            self.com_before_slip = (
                np.array(self.estimate.com_m, dtype=float),
                np.array(self.estimate.com_cov_m2, dtype=float),
            )
        self.dwells, self.contacts, self.normals, self.free = [], [], [], []
        self.estimate = None
        self.still_load = None
        self.slip_watch.reset()

    def series(self) -> tuple[Array, Array, Array]:
        """The per-sample wrench-norm series (t, EE1, EE2), paper norm."""
        if not self.series_t:
            return np.zeros(0), np.zeros(0), np.zeros(0)
        return (
            np.concatenate(self.series_t),
            np.concatenate(self.series_ee1),
            np.concatenate(self.series_ee2),
        )


def _settled_tail(stream: WrenchStream | None) -> tuple[Array, Array] | None:
    """EE1's force (3,) and torque (3,) (medians) over the samples of a wrist turn's stream
    after the wrist stopped (its orientation that of the last sample), when there are at
    least ``_MIN_TAIL`` of them: the steady load at the new pose, measured, which the still
    reading after the turn is judged against too — a kick in that reading's first samples
    is no slip (seed 7, stanchion grasp 3: ``prediction`` and ``stream`` alarms in both
    policies, no slip in the simulator). None without such samples."""
    if stream is None or len(stream.t_s) == 0:
        return None
    e1 = stream.ee1
    q = e1.quat_world_sensor_wxyz
    ok = np.all(np.isfinite(q), axis=1)
    ok &= np.all(np.isfinite(e1.force_n), axis=1) & np.all(np.isfinite(e1.torque_nm), axis=1)
    if not ok.any():
        return None
    last = q[np.flatnonzero(ok)[-1]]
    # |⟨q, q_last⟩| ≈ 1: the same orientation (q and −q alike)
    same = ok & (np.abs(np.where(ok[:, None], q, 0.0) @ last) > _SAME_QUAT_DOT)
    if int(same.sum()) < _MIN_TAIL:
        return None
    return np.median(e1.force_n[same], axis=0), np.median(e1.torque_nm[same], axis=0)
