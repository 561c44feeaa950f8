"""Configuration of the dual-arm behaviour (:func:`heftkit.behaviour.run_behaviour`).

Three frozen dataclasses, each field documented with its unit and default and checked at
construction: :class:`SlipConfig` (in-hand slip detection), :class:`BalanceConfig` (sharing
the load from the measured wrenches) and :class:`BehaviourConfig` (caps, dwells, probes,
policy settings; it holds the other two and the planner's :class:`~heftkit.planning.PlannerConfig`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, get_args

from heftkit._validation import check_positive_fields
from heftkit.errors import ConfigError
from heftkit.planning import PlannerConfig

__all__ = [
    "NORMS",
    "POLICIES",
    "SLIP_ACTIONS",
    "BalanceConfig",
    "BehaviourConfig",
    "NormName",
    "PolicyName",
    "SlipAction",
    "SlipConfig",
]

PolicyName = Literal["heftkit", "symmetric"]
#: Behaviours :func:`~heftkit.behaviour.run_behaviour` can run.
POLICIES: tuple[str, ...] = get_args(PolicyName)

NormName = Literal["paper", "limits"]
#: Wrench norms: ``"paper"`` ‖f‖ + ‖τ‖ (N and N·m added, Table I's); ``"limits"``
#: ‖f‖/f_max + ‖τ‖/τ_max with each hand's own limits (dimensionless utilisation).
NORMS: tuple[str, ...] = get_args(NormName)

SlipAction = Literal["reestimate", "stop"]
#: What the behaviour does when it detects a slip.
SLIP_ACTIONS: tuple[str, ...] = get_args(SlipAction)


def _count(obj: object, *names: str, minimum: int = 0) -> None:
    for name in names:
        value = getattr(obj, name)
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise ConfigError(
                f"{type(obj).__name__}.{name} must be an integer >= {minimum}, got {value!r}"
            )


def _choice(obj: object, name: str, choices: tuple[str, ...]) -> None:
    value = getattr(obj, name)
    if value not in choices:
        raise ConfigError(f"{type(obj).__name__}.{name} must be one of {choices}, got {value!r}")


@dataclass(frozen=True)
class SlipConfig:
    """In-hand slip detection on the EE1 stream while the wrist is still (:mod:`.slip`)."""

    enabled: bool = True
    """Watch for slips at all. Default True."""
    window_s: float = 0.1
    """Length of the rolling per-axis median that smooths the reading (noise, spikes,
    dropped samples), s. Default 0.1."""
    persist_s: float = 0.25
    """The smoothed change must stay above threshold this long before it is a slip: longer
    than a kick's pulse (a kick is short and returns, its wobble crosses zero; a slip
    persists), s. Default 0.25, so a slip is reported ~0.3 s after it shows."""
    turn_lag_s: float = 0.15
    """During a wrist turn the COM is fitted from the turn's samples up to this long before
    each sample judged (:mod:`.slip_turn`; frozen while a run of evidence goes, so a slip's
    own samples never enter the fit), s: at least ``window_s``, so the smoothed residual
    is judged on samples the fit has not taken; short, so the fit knows the COM's height
    soon after the turn starts. Default 0.15."""
    turn_inertia_radius_m: float = 1.0
    """During a wrist turn the load on EE1 also holds the torque that turns the object,
    ``J α + ω × J ω`` (``J`` its inertia about the sensor origin, α and ω the turn's from
    EE1's orientations): the fit takes ``J â`` (â the turn's axis) as three more unknowns
    with a prior of zero and spread ``mass · radius²`` (kg·m²) per axis, the object's mass
    within this radius of the sensor, m (:mod:`.slip_turn`; a MuJoCo 20° probe turn of
    stanchion g0 at 0.25 rad/s read 3.8 N·m of it). Default 1.0 (the objects are ≤ ~1 m);
    0: the quasi-static model alone."""
    turn_inertia_tol: float = 0.3
    """... and the fitted inertial torque ``B j`` may be off by this share of itself (the
    hand's give and the arm's servo lag the turn's acceleration: on MuJoCo the first
    samples of a turn read ``j`` 10-25 % above the whole turn's fit), added to the
    prediction's spread per axis. Default 0.3."""
    turn_seat_tol: float = 0.05
    """A compliant grip re-seats the object under a turn's load and holds it there (it
    does not spring back): after a turn the torque may stay off the rigid model by this
    share of the largest torque change from the still reading before the turn that the
    fit's samples carried, which the turn watch adds to ``torque_change_nm``
    (:mod:`.slip_turn`). Default 0.05 (MuJoCo's patch-contact pads, seed 0: chair g1 a
    30° turn carrying 73 N·m left 0.55 N·m, the object 4 mrad and 4 mm turned in the
    hand; stanchion g1 1.4 N·m after 25 N·m at its top rate; the injected slips left
    2.3-6.7 N·m after 13-64 N·m)."""
    turn_moving_force_n: float = 8.0
    """During a wrist turn (with ``turn_inertia_radius_m`` > 0), samples whose force
    (rolling median over ``window_s``) reads more than this off the rigid body's -- the
    weight turned with gravity, the offset of the still reading before the turn and the
    COM's own acceleration ``−m α × c`` with the fit's ``c`` -- are the object moving in
    the hand: a compliant grip lets it lag, whip and ring where the rigid model does not
    hold (MuJoCo chair g5, a 15° turn in 0.5 s: 34 N off the weight, 8-15 N·m off the
    model, the object 20 mrad behind the hand and back). They neither enter the turn's
    fit nor start or end a run of evidence (one going waits through them, their size
    counting toward its largest): a slip is judged on the samples after its own whip,
    where its change persists and a transient's has returned (:mod:`.slip_turn`), N.
    Default 8 (seed 0's injected hand_truck g1 slip, 47 mm in the hand, read 5-7 N
    for 0.3 s after its whip: at 5 it was missed); 0: every sample is judged."""
    reference_s: float = 0.1
    """Length of the still reading each watch compares against (its first samples), s:
    short, so a slip that starts with the reading is mostly after it. Default 0.1."""
    prediction_s: float = 0.03
    """Length of the first still reading after a motion that is checked against the
    estimate's prediction (a slip during the motion shows at once), s: short, because the
    detection comes no earlier than its end. Default 0.03 (3 samples at 100 Hz)."""
    torque_change_nm: float = 0.4
    """Least change of the EE1 torque (about the sensor, N·m) that counts as slip. Default
    0.4 (a 7.6 kg object turning 1.5° in the hand about a 0.2 m lever moves it ~0.4 N·m)."""
    torque_sigmas: float = 8.0
    """...and at least this many times the stream's own torque noise (per-axis σ·√3).
    Default 8."""
    gravity_turn_deg: float = 1.5
    """Least turn of the measured force (gravity) direction in the sensor frame that counts
    as slip, deg. Default 1.5."""
    free_force_n: float = 3.0
    """During a motion of the second hand, EE2 carries nothing while its force reads below
    this, N (its offset is then taken from the motion's first ``reference_s``). Default 3
    (the guarded moves' contact threshold)."""
    contact_point_tol_m: float = 0.01
    """During a motion, the push's torque on EE1 is compensated with the motion's contact
    point, taken to be off by up to this, m; the torque threshold grows by it times the
    push. Default 0.01."""
    push_force_tol: float = 0.02
    """... and the push, read at EE2, by up to this share of itself (an F/T sensor's
    accuracy). Default 0.02."""
    motion_lag_s: float = 1.0
    """During a motion (which may last many seconds), each sample is compared with the
    ``reference_s`` ending this long before it rather than with the motion's start, s: a
    slip shows for this long, slow drift does not add up. Default 1.0."""
    kick_force_n: float = 5.0
    """While EE2 is off the object, a still reading's force (rolling median) that differs
    from its reference by more than this (or ``torque_sigmas`` times its own noise, if
    larger) is pushed from outside — a kick: an object turning in the hand does not change
    its weight in the sensor frame. A run of slip evidence that began before such samples
    is held through them (neither counted as evidence nor restarted; for at most
    ``persist_s`` in a row, longer than a kick's pulse) and goes on after them if the
    change still points its way: a kick 63 ms into a slip swung the torque
    change round, the run restarted after the kick's pulse and the slip was detected in
    0.55 s (stanchion grasp 0, seed 5). N. Default 5 (the simulator's kicks peak at 20-60
    N; the sensor's force noise is ~0.3 N per axis)."""
    com_jump_m: float = 0.03
    """A new COM estimate farther than this from the previous one is a slip, m ...
    Default 0.03."""
    com_jump_sigmas: float = 6.0
    """... and farther than this many standard deviations of the previous estimate (along
    the jump). Default 6."""
    min_dwell_used: float = 0.0
    """A payload fit that keeps less than this share of the newest dwell's samples reports
    a slip (the dwell disagrees with the others). Default 0.0 (off: on the statics
    simulator it also fired on clean dwells after a recovery)."""
    action: SlipAction = "reestimate"
    """On a slip: ``"reestimate"`` (forget the estimate and contacts, start again from the
    COM probe) or ``"stop"`` (fail with reason ``slip``). Default ``"reestimate"``."""
    max_recoveries: int = 1
    """Re-estimations allowed before a further slip stops the trial. Default 1."""
    settle_after_s: float = 1.0
    """After a detected slip, the robot holds still this long (read, not watched) before
    the re-lift's reading: the object, or a kick that came with the slip, settles first
    (a reading that began in the wobble raised a second, false, slip), s. Default 1.0."""

    def __post_init__(self) -> None:
        check_positive_fields(
            self,
            "window_s",
            "persist_s",
            "reference_s",
            "prediction_s",
            "torque_change_nm",
            "torque_sigmas",
            "gravity_turn_deg",
            "com_jump_m",
            "com_jump_sigmas",
            "kick_force_n",
            "free_force_n",
            "motion_lag_s",
            "turn_lag_s",
        )
        check_positive_fields(
            self,
            "min_dwell_used",
            "contact_point_tol_m",
            "push_force_tol",
            "settle_after_s",
            "turn_inertia_radius_m",
            "turn_inertia_tol",
            "turn_seat_tol",
            "turn_moving_force_n",
            allow_zero=True,
        )
        if self.turn_lag_s < self.window_s:
            raise ConfigError(
                f"SlipConfig.turn_lag_s must be at least window_s ({self.window_s:g} s), "
                f"got {self.turn_lag_s!r}"
            )
        _count(self, "max_recoveries")
        _choice(self, "action", SLIP_ACTIONS)


@dataclass(frozen=True)
class BalanceConfig:
    """Sharing the load after contact, from the measured wrenches (:mod:`.balance`)."""

    ratio_band: tuple[float, float] = (0.8, 1.25)
    """Accepted band of EE2/EE1 wrench-norm ratio (measured, ``norm``). Default (0.8, 1.25)."""
    norm: NormName = "paper"
    """Norm the band is judged in: ``"paper"`` (Table I's ‖f‖ + ‖τ‖) or ``"limits"``
    (each hand's load over its limits). Default ``"paper"``."""
    min_ee1_reduction: float = 0.4
    """Least fractional reduction of EE1's norm (from its initial hold) a support must give
    to count as success; below it the next support point is tried. Default 0.4."""
    max_iterations: int = 6
    """Force adjustments (pushes) at one support point. Default 6."""
    max_points: int = 3
    """Support points tried before giving up. Default 3."""
    force_fraction_limit: float = 0.95
    """Pushes are capped at this share of ``limits.ee2_max_force_n``. Default 0.95."""
    min_force_n: float = 2.0
    """Smallest push commanded (a lighter one cannot keep contact), N. Default 2."""
    friction_share: float = 0.8
    """Pushes keep within ``atan(friction_share · μ)`` of the contact's inward normal, μ the
    robot's ``limits.ee2_friction_coeff``: straight up where up lies inside that cone,
    else on its edge nearest up — never outside the friction cone, where the hand would
    slide. The margin covers the measured normal's error (a 0.8 share of μ = 0.5 keeps
    pushes within 21.8° of the normal, 4.8° inside the 26.6° cone). Dimensionless, in
    [0, 1] (0: always along the normal). Default 0.8."""
    verify_rebalances: int = 1
    """Re-balances at a point whose verifying reading drifted out of the band or below
    ``min_ee1_reduction``, from its pushes and that reading, before the next point is
    tried (0: none). Default 1."""
    refused_near_m: float = 0.03
    """A support candidate within this distance of a point the arm refused as out of reach
    or collided at (or where the measured load refuted the support), pushed within
    ``refused_same_cos`` of it, is passed over without counting towards ``max_points``, m.
    Default 0.03."""
    refused_same_cos: float = 0.95
    """Least cosine between a candidate's push and a refused point's for it to be passed
    over (0.95: about 18°), in [-1, 1]. Default 0.95."""

    def __post_init__(self) -> None:
        lo, hi = self.ratio_band
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= 1 <= hi):
            raise ConfigError(
                f"BalanceConfig.ratio_band must satisfy 0 < lo <= 1 <= hi, got {self.ratio_band}"
            )
        _choice(self, "norm", NORMS)
        if not 0 <= self.min_ee1_reduction < 1:
            raise ConfigError(
                f"BalanceConfig.min_ee1_reduction must be in [0, 1), got {self.min_ee1_reduction!r}"
            )
        if not 0 < self.force_fraction_limit <= 1:
            raise ConfigError(
                "BalanceConfig.force_fraction_limit must be in (0, 1], "
                f"got {self.force_fraction_limit!r}"
            )
        _count(self, "max_iterations", "max_points", minimum=1)
        check_positive_fields(self, "min_force_n")
        if not 0 <= self.friction_share <= 1:
            raise ConfigError(
                f"BalanceConfig.friction_share must be in [0, 1], got {self.friction_share!r}"
            )
        _count(self, "verify_rebalances", minimum=0)
        check_positive_fields(self, "refused_near_m")
        if not -1 <= self.refused_same_cos <= 1:
            raise ConfigError(
                f"BalanceConfig.refused_same_cos must be in [-1, 1], got {self.refused_same_cos!r}"
            )


@dataclass(frozen=True)
class BehaviourConfig:
    """Settings of one trial of the dual-arm behaviour (paper Fig. 8, extended)."""

    max_touches: int = 12
    """Most guarded moves of EE2 (shape probes and confirming touches). Default 12."""
    max_wrist_turns: int = 6
    """Most wrist turns of EE1 (COM probes). Default 6."""
    max_duration_s: float = 360.0
    """Longest trial on the robot's clock, s (checked between actions; with a
    :class:`~heftkit.behaviour.robot.RobotClock` driver on its clock, also through motions
    that return no readings). Default 360: what the behaviour's own caps need on a robot
    with RoboSimian-like speeds (the MuJoCo robot: 12 touches at 14-19 s each, 6 wrist turns
    at ~3.5 s, up to 3 support points' pushes) before any refused attempt. Until session 12 it
    was 240 s, judged on a clock that stood still through motions without readings."""
    lift_dwell_s: float = 1.5
    """Reading after the lift, before anything moves, s. Default 1.5."""
    lift_rereads: int = 2
    """Further lift readings, each ``lift_dwell_s`` long, when a lift reading gives the
    payload fit nothing to keep (no finite sample, or every sample rejected: a sensor that
    rings or fails); the rejected reading is dropped. After that many the trial stops as
    ``com_not_confident``. Default 2."""
    dwell_s: float = 1.0
    """Reading after each wrist turn, s. Default 1.0."""
    turn_settle_s: float = 0.5
    """Reading between a wrist turn and its dwell, watched for slip but not fitted: the
    object's wobble after the turn dies down, s (0: the dwell starts at once). Default 0.5."""
    push_dwell_s: float = 0.8
    """Reading after each push (balance), s. Default 0.8."""
    min_wrist_turns: int = 2
    """Wrist turns of the first COM probe before the first plan (the paper: three
    orientations). Default 2."""
    wrist_max_tilt_deg: float = 30.0
    """Largest tilt of a COM-probe pose from the lift orientation, deg (the paper turned the
    pallet 30°). Default 30."""
    com_std_target_m: float = 0.01
    """The first COM probe stops early once every COM axis has a std below this, m.
    Default 0.01."""
    grip_margin: float = 0.8
    """Wrist poses whose predicted EE1 torque exceeds this share of
    ``limits.ee1_max_torque_nm`` are not proposed. Default 0.8."""
    torque_growth: float = 1.25
    """A COM-probe pose may load EE1 with at most this multiple of the torque the hold
    carried at lift (which the grip is known to hold; its own limit is not queryable)...
    Default 1.25."""
    grip_free_share: float = 0.5
    """... or with up to this share of ``limits.ee1_max_torque_nm``, whichever is larger
    (capped by ``grip_margin``). After a slip the cap is the torque measured once the
    object settled (the grip held that, and no more). Default 0.5."""
    later_torque_growth: float = 1.0
    """Before any slip, the COM probes the α rule asks for after the first one may load EE1
    with at most this multiple of the largest torque the grip has held so far (a still
    reading with EE2 off the object, :attr:`~heftkit.behaviour.trial.Trial.held_torque_nm`),
    or ``grip_free_share`` of the limit if larger — not the lift ceiling
    (``torque_growth``, ``grip_margin``): the COM is known by then, a later turn only refines
    it, and the grip's own limit may lie just above what it held (truss grasp 4 held 56.4
    N·m, its grip gave at 56.5; a later turn predicted at 61 N·m, under the 64 N·m ceiling,
    slipped it on seeds 6 and 7). ≥ 1. Default 1.0 (no growth)."""
    slip_torque_share: float = 0.8
    """After a slip, COM-probe poses may load EE1 with up to this share of the largest
    torque the grip held before it (or the settled torque, if larger): the grip gave near
    that load, not necessarily at the settled one — a slip that came at a load the grip
    carried leaves room to turn, a grip slip (settled just inside the grip's limit) none.
    In (0, 1]. Default 0.8."""
    com_extent_m: float = 1.0
    """Before the COM is observed along a direction, the torque a wrist pose is predicted to
    cause is taken at its worst with the COM up to this far along it (3σ where it is
    observed), m: the objects are ≤ ~1 m. Default 1.0."""
    stop_unprobed_grip: bool = True
    """When, before any slip, the grip's torque ceiling leaves no COM-probe turn at all
    (every candidate, shortened down to a degree, has a worst-case torque above it; none
    refused by reach), the COM's height along gravity is still unknown (std above
    ``com_std_target_m``) and even a 1° turn may load EE1 past ``limits.ee1_max_torque_nm``
    (the grip's rating) in the worst case, stop with ``grip_limit`` (the moment, the rating
    and the turn's worst case in the detail) instead of probing the shape with the COM
    unknown along gravity: nothing then shows a slip but the robot's own stop (MuJoCo
    hand_truck grasp 1, rated 4.1 N·m: its injected slip was reported only 112.6 s later).
    Default True."""
    initial_probes: int = 4
    """Guarded moves toward the COM estimate before the first plan (a GPIS needs four
    contacts). Default 4."""
    probe_start_m: float = 0.7
    """Initial probes start this far from the COM estimate, m (outside objects ≤ ~1 m).
    Default 0.7."""
    contact_force_n: float = 3.0
    """Contact-force threshold of guarded moves, N (raised to the robot's
    ``min_contact_force_n``). Default 3."""
    standoff_m: float = 0.06
    """Shape and confirming probes start this far outside the estimated surface, m.
    Default 0.06."""
    free_standoff_m: float = 0.01
    """Free-space points stop this far short of a contact, m. Default 0.01."""
    free_points_per_move: int = 4
    """Free-space points recorded along each guarded move. Default 4."""
    grasp_point_ee1_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Where the holding hand touches the object, EE1 frame, m: a surface point the shape
    model knows from the start (the planner checks the surface passes near EE1's origin).
    Default the sensor origin (0, 0, 0)."""
    workspace_margin_m: float = 0.15
    """The planner's workspace is the contacts' box grown by this on every side (then cut
    to where EE2 reaches), m. Default 0.15."""
    reach_grid: int = 7
    """Points per axis of the grid the workspace is cut to reach on. Default 7."""
    commit_at_cap: bool = True
    """When the touch or wrist-turn cap is reached without a confident plan, or less than
    ``support_reserve_s`` of ``max_duration_s`` is left, support at the best reachable
    measured contact anyway (the balance step still verifies it by measurement); False fails
    with ``shape_not_confident``/``com_not_confident``. Default True."""
    support_reserve_s: float = 60.0
    """Robot time kept for the support at the end of ``max_duration_s``, s: with less left,
    the α loop stops probing and commits (``commit_at_cap``). Default 60: three support
    points took 45 s on the MuJoCo robot (seed-1 hand_truck g3), and seed-0 truss g2 spent
    its whole 360 s on refused touches without a confident plan and ended ``time_limit``;
    0 keeps no reserve (the α loop probes until a cap or the time limit)."""
    symmetric_force_fraction: float = 0.5
    """The symmetric baseline pushes with this share of the estimated weight (the paper's
    half). Default 0.5."""
    balance: BalanceConfig = field(default_factory=BalanceConfig)
    """Load sharing after contact."""
    slip: SlipConfig = field(default_factory=SlipConfig)
    """Slip detection and recovery."""
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    """Support planner settings, passed through."""

    def __post_init__(self) -> None:
        _count(self, "max_touches", "max_wrist_turns", "min_wrist_turns", "initial_probes")
        _count(self, "free_points_per_move", "lift_rereads", minimum=0)
        _count(self, "reach_grid", minimum=2)
        check_positive_fields(
            self,
            "max_duration_s",
            "lift_dwell_s",
            "dwell_s",
            "push_dwell_s",
            "com_std_target_m",
            "probe_start_m",
            "contact_force_n",
            "standoff_m",
            "workspace_margin_m",
            "torque_growth",
            "com_extent_m",
        )
        check_positive_fields(
            self, "free_standoff_m", "turn_settle_s", "support_reserve_s", allow_zero=True
        )
        grasp = tuple(self.grasp_point_ee1_m)
        if len(grasp) != 3 or not all(math.isfinite(float(v)) for v in grasp):
            raise ConfigError(
                "BehaviourConfig.grasp_point_ee1_m must be 3 finite numbers, "
                f"got {self.grasp_point_ee1_m!r}"
            )
        if not 0 < self.wrist_max_tilt_deg <= 90:
            raise ConfigError(
                "BehaviourConfig.wrist_max_tilt_deg must be in (0, 90], "
                f"got {self.wrist_max_tilt_deg!r}"
            )
        for name in (
            "grip_margin",
            "grip_free_share",
            "slip_torque_share",
            "symmetric_force_fraction",
        ):
            value = getattr(self, name)
            if not 0 < value <= 1:
                raise ConfigError(f"BehaviourConfig.{name} must be in (0, 1], got {value!r}")
        if not (math.isfinite(self.later_torque_growth) and self.later_torque_growth >= 1):
            raise ConfigError(
                "BehaviourConfig.later_torque_growth must be a finite number >= 1, "
                f"got {self.later_torque_growth!r}"
            )
        if self.min_wrist_turns > self.max_wrist_turns:
            raise ConfigError(
                f"BehaviourConfig.min_wrist_turns ({self.min_wrist_turns}) must not exceed "
                f"max_wrist_turns ({self.max_wrist_turns})"
            )
        for name, kind in (("balance", BalanceConfig), ("slip", SlipConfig)):
            if not isinstance(getattr(self, name), kind):
                raise ConfigError(f"BehaviourConfig.{name} must be a {kind.__name__}")
        if not isinstance(self.planner, PlannerConfig):
            raise ConfigError("BehaviourConfig.planner must be a PlannerConfig")
