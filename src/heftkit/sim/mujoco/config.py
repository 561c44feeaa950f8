"""Configuration of the MuJoCo robot: physics, hand, controller and motion settings."""

from __future__ import annotations

from dataclasses import dataclass

from heftkit._validation import check_positive
from heftkit.errors import ConfigError

__all__ = ["MujocoConfig"]


@dataclass(frozen=True)
class MujocoConfig:
    """Settings of the MuJoCo scene and of :class:`heftkit.sim.mujoco.MujocoRobot`.

    Defaults hold the paper's objects (7-25 kg) by friction at the operator grasps; a
    weaker ``grip_force_n`` or ``pad_friction`` makes them really slip.
    """

    timestep_s: float = 0.002
    """Physics time step, s (``implicitfast`` integrator)."""
    noslip_iterations: int = 30
    """Iterations of MuJoCo's no-slip solver (stops creep of friction grips). Default 30
    (session 8; 10 before): with the patch-contact pads (``pad_condim`` 6) 10 still let
    hand_truck g2's bar creep out in the probe turns and 20 stanchion g1's ball cap, 30 held
    every paper grasp (docs/benchmarks.md, MuJoCo, session 8)."""
    impratio: float = 100.0
    """MuJoCo's ratio of frictional to normal constraint impedance (``opt.impratio``,
    elliptic cones). Default 100: friction contacts stiffer than normal ones; at 1
    (MuJoCo's default) a rod pinched by the pads (truss g1) crept 9 mm under a 20 N·m
    torque, at 10 0.9 mm; over the grasp survey's turns truss g1 moved 18 mm at 10 and
    2.3 mm at 100 (``benchmarks/bench_mujoco_grasps.py``, docs/benchmarks.md)."""
    pad_friction: float = 1.5
    """Sliding friction coefficient of the grip pads against the object."""
    pad_condim: int = 6
    """MuJoCo contact dimensionality of the pad contacts (``condim``): 3 (sliding), 4
    (+ torsional friction about the normal) or 6 (+ rolling friction). Default 6
    (session 8; 4 before): each pad sphere stands for a rubber patch 1-2 cm across, which
    resists a rod rolling or tipping on it; on point contacts (4) rod pinches crept at a
    constant 32 N·m (truss g0: 1.8 -> 10 mm in 1.2 s), with 3 every slipping grasp slipped
    sooner."""
    pad_torsional_friction_m: float = 0.02
    """Torsional friction of the pads (MuJoCo's second ``friction`` coefficient, m: the
    largest torque about a contact normal per N of normal force). Default 0.02 (a patch of
    ~1.5 cm radius at μ 1.5)."""
    pad_rolling_friction_m: float = 0.02
    """Rolling friction of the pads (MuJoCo's third ``friction`` coefficient, m: the
    largest rolling torque per N of normal force; acts only with ``pad_condim`` 6).
    Default 0.02 (session 9; 0.01 in session 8, 0.005 let stanchion g1 and hand_truck g2
    slip): a rubber patch 2-4 cm wide around a 10-20 mm rod under a 6000 N squeeze. At
    0.01 the rod pinches crept at rest although their sliding friction carried ~20 % of
    its cone: MuJoCo's elliptic cone shares one budget between sliding and rolling, and
    the two jaws' pads locked in an internal loop of opposing rolling torques and shear
    (truss g4: 11-12 N·m a contact, every contact's cone at 1.00, sliding couple and
    rolling torques cancelling but for the 50 N·m load) that used it up; the rod rolled
    0.16 mm/s at 80 N·m (10 mm in a trial). At 0.02: 0.000 mm/s (truss g4, g3, g1,
    stanchion g0), hand_truck g3 0.125 -> 0.002, g2 0.041 -> 0.021
    (``rating.measure_rest_creep``; docs/benchmarks.md, MuJoCo, session 9)."""
    pad_solref_s: float = 0.004
    """Time constant of the pad contacts' constraint (MuJoCo ``solref``, damping ratio 1),
    s. Default 0.004 (the scene's default for every contact; at least 2 time steps): 0.01
    (softer) let truss g0 and hand_truck g3 slip."""
    pad_nub_height_m: float = 0.003
    """How far the flat pads' spheres (10 mm across) stand proud of the pad's flat backing,
    m: a textured rubber pad, nubs on a solid face. Default 0.003 (session 8): a part that
    sinks 3 mm between the spheres rests on the face (a ball at the pad's edge was squeezed
    out sideways between two sphere rows: stanchion g1); a flat face or a rod on the fine
    pads (sinking ≤ 1.2 mm) touches the spheres only. 0.01 or more: no backing (the
    session-7 pads). Grooved pads have none."""
    grooved_pads: bool = False
    """Grip round members (cylinders up to ``scene.MAX_GROOVE_RADIUS_M``) with grooved pads
    that wrap the rod (``scene.Groove``). Default False (flat pads for every grasp): on the
    eight rod pinches that slipped, grooved pads held 3, flat pads 4 (docs/benchmarks.md,
    MuJoCo round 6): a rod tilting in the groove wedges the force-controlled jaws open."""
    fine_pads: bool = True
    """Give a line grip (a rod or tube of one part lying across the pads:
    ``grip.HandGrasp.line_grip``) flat pads of the fine sphere grid (``scene.FINE_PAD_ROWS``
    × ``FINE_PAD_COLS``) instead of the 3 × 3 one. Default True (session 7): hand_truck g1,
    which slipped 26 mm in the first probe turn on the 3 × 3 pads, held within 4 mm, and
    the seat check re-seats 2 grasps instead of 5; but truss g0 (re-seated on main) slips, so over
    the 13 line-grip grasps' probe turns 9 held either way (docs/benchmarks.md, MuJoCo,
    session 7)."""
    grip_force_n: float = 6000.0
    """Squeeze force of each jaw of the holding hand, N. Default 6000: rod pinches carry up
    to ~100 N·m about the jaw axis by pad friction over a 70 mm pad (truss g1); at 3000 the
    end contacts saturate their friction cones during the probe turns."""
    jaw_damping_ns_per_m: float = 20000.0
    """Damping of each jaw slide, N·s/m (a non-backdrivable drive; the jaws close at
    0.3 m/s under the full squeeze). Default 20000 (session 8): at 5000 the closed jaws,
    a 10 kg drive on 5000 N·s/m against stiff pad contacts, rang in a 25 Hz limit cycle
    (hand_truck g2: EE1 reading swinging 0.9 N·m peak to peak at rest, 20-250 N·m on the
    session-7 hand, the seat losing one jaw's pads), 0.1 N·m at 20000."""
    object_friction: float = 0.8
    """Sliding friction coefficient of the object against the floor and EE2."""
    joint_kp_nm_per_rad: float = 4000.0
    """Proportional gain of the joint servos, N·m/rad."""
    joint_ki_nm_per_rad_s: float = 8000.0
    """Integral gain of the joint servos, N·m/(rad·s) (removes sag under load)."""
    joint_damping_nms_per_rad: float = 600.0
    """Joint damping (integrated implicitly), N·m·s/rad. Default 600: at 200 an arm
    holding a chair swung ±6 N·m at the wrist for seconds after each motion (the
    behaviour's slip watch read it as slips); 600 settles within 0.3 s."""
    joint_torque_limit_nm: float = 1000.0
    """Torque limit of every arm joint, N·m (the public model's effort)."""
    joint_limit_rad: float = 3.0
    """Symmetric joint range ±, rad (the public limits are ±2π placeholders)."""
    sample_rate_hz: float = 100.0
    """Rate of the wrench streams, Hz."""
    lift_height_m: float = 0.12
    """How far EE1 lifts the object off its support at the start, m."""
    move_speed_mps: float = 0.15
    """Cartesian speed of the free moves, m/s."""
    guarded_speed_mps: float = 0.075
    """Speed of guarded moves and of the final approach of a push, m/s. Default 0.075
    (session 9; 0.05 before): guarded lines were ~40 % of a long trial's robot time (most
    of them through free space: stanchion g1 126 of 341 s, truss g1 132 of 263 s). On
    stanchion g1's first contact line the touch point moved ≤ 2.5 mm at 0.065-0.085 m/s
    from 0.05's; at 0.1 the tracking's own jolts (the wrist reads the tool's inertia)
    crossed the 3 N contact threshold 51 mm before the object, at 0.15 and 0.25 sooner."""
    joint_speed_rad_s: float = 0.5
    """Joint speed of joint-space moves, rad/s (the public model's velocity limit)."""
    carry_speed_rad_s: float = 0.25
    """Joint speed of EE1's moves (the lift, wrist turns) carrying the object, rad/s.
    Default 0.25: the friction grip yields in proportion to the speed of a turn and
    springs back (chair g1, a 20° turn: 10 mm in the hand mid-turn at 0.5 rad/s, 5 mm at
    0.25, 1 mm once still)."""
    reseat_grips: int = 3
    """How many next-best grips (``grip.hand_grasps``) the hand tries when the closed
    jaws fail the seat check (``seat_min_contacts``, ``seat_max_angle_rad``) before the
    lift (default 3; 0: no check, the best grip as it closes). When none passes, the best
    grip is kept."""
    seat_min_contacts: int = 2
    """Fewest pad-object contacts each jaw needs, with the normal within
    ``seat_max_angle_rad`` of the jaw axis, for a seated grip (default 2)."""
    seat_max_angle_rad: float = 0.52
    """Largest angle between a seated pad contact's normal and the jaw axis, rad (default
    0.52, 30°: the slipping rod pinches touched at 40-55°, docs/benchmarks.md)."""
    turn_stream_s: float = 0.0
    """Still reading a wrist turn returns once the arm has settled, after the turn's own
    readings (``stream_turns``), s (0: none, the default). 0.2 (20 samples at 100 Hz)
    gained no early slip detection on the seed-0 sweep (docs/benchmarks.md, MuJoCo,
    session 6)."""
    stream_turns: bool = False
    """Return both wrists' readings during a wrist turn and its settling
    (``turn_wrist``), for the behaviour's turn watch (True), or only the
    ``turn_stream_s`` still reading (False, the default). Opt-in: session 8's merged
    seed-0 sweep raised 15-16 false alarms with the streams on the patch-contact pads;
    session 9's turn watch models those pads (``SlipConfig.turn_seat_tol``,
    ``turn_moving_force_n``) and raised none from the turn and motion watches in the 13
    clean seed-0 trials it ran, but seed 1's clean trials were not run and the
    payload fit's ``fit_rejects`` still fires on a re-seat (docs/benchmarks.md, MuJoCo,
    session 9). Default False."""
    stream_motions: bool = False
    """Return both wrists' readings during EE2's guarded moves, pushes and retracts (EE1
    held still; ``GuardedMove.wrenches``, ``PushResult.wrenches``, ``retract()``), for the
    behaviour's slip watch (True), or None (False, the default; opt-in as
    ``stream_turns``)."""
    settle_s: float = 0.6
    """Settling time after each motion before it returns, s. (0.4 was tried in session 9:
    12-17 s of robot time a trial less, but EE2's motion streams then dropped a sample
    after the approach and held the line's settle: ``tests/sim/test_mujoco_robot.py``.)"""
    route_plan_checks: int = 16_000
    """Most state validity checks of EE2's joint-space planner (OMPL RRTConnect,
    ``joint_planner.JointPlanner``) for one route; a query it does not solve within this
    is a "no route" refusal. A count, not a time, so a trial's routes do not depend on the
    machine's load: session 10's 1 s budget was wall-clock, and hand_truck g3 of seed 0
    failed one way alone and another in a sweep. Default 16,000: what 1 s searched on an
    idle core (14,500-16,300 checks per CPU second, session 13)."""
    route_plan_time_s: float = 30.0
    """Wall-clock backstop of one route's search, s, far above what
    ``route_plan_checks`` takes (about 1 s idle); a query it stops is not reproducible."""
    route_max_step_rad: float = 0.01
    """Largest joint step between the checked states of a route's joint-space lines,
    rad (EE2's links, sensor, rod and tool ``routes.ROUTE_CLEARANCE_M`` clear of the
    object and the robot's other bodies). Default 0.01 (session 10; ~1 cm of tool motion
    at the arm's 1 m reach): session 9 checked every 0.1 rad, ~8 cm of tool motion, and
    stanchion g1 of seed 0 ran its tool into the object on 12 approaches so."""
    max_push_force_n: float = 150.0
    """Largest push force of EE2, N (``RobotLimits.ee2_max_force_n``)."""
    ee1_max_force_n: float = 400.0
    """Largest force on EE1, N (``RobotLimits.ee1_max_force_n``)."""
    ee1_max_torque_nm: float = 200.0
    """Largest torque on EE1, N·m."""
    max_wrist_turn_rad: float = 0.8
    """Largest single wrist turn, rad."""
    max_guarded_distance_m: float = 0.5
    """Longest guarded move, m."""
    min_contact_force_n: float = 2.0
    """Smallest detectable guarded-move threshold, N."""
    slip_tolerance_m: float = 0.01
    """Displacement of the object's COM in the hand beyond which the robot stops with
    ``GraspSlipError``, m (default 0.01)."""
    moving_slip_tolerance_m: float = 0.03
    """The same during a joint-space move of EE1, m (default 0.03): the grip yields
    elastically while the arm turns a heavy object and springs back once it stops
    (stanchion g4 in the behaviour's 42° probe turn: 11 mm mid-turn, 1.6 mm after, the
    same at 6000 and 12000 N of squeeze); a real slip is still stopped at
    ``slip_tolerance_m`` when the move ends."""
    slip_truth_m: float = 0.005
    """Displacement of the object's COM in the hand counted as a ground-truth grip slip
    (``MujocoRobot.slip_events``), m (default 0.005: the grip's own settling and creep,
    0.5-2 mm over a trial, is not a slip)."""

    def __post_init__(self) -> None:
        for name in (
            "timestep_s",
            "impratio",
            "pad_friction",
            "pad_solref_s",
            "pad_nub_height_m",
            "grip_force_n",
            "jaw_damping_ns_per_m",
            "object_friction",
            "joint_kp_nm_per_rad",
            "joint_damping_nms_per_rad",
            "joint_torque_limit_nm",
            "joint_limit_rad",
            "sample_rate_hz",
            "lift_height_m",
            "move_speed_mps",
            "guarded_speed_mps",
            "joint_speed_rad_s",
            "carry_speed_rad_s",
            "seat_max_angle_rad",
            "settle_s",
            "route_plan_checks",
            "route_plan_time_s",
            "route_max_step_rad",
            "max_push_force_n",
            "ee1_max_force_n",
            "ee1_max_torque_nm",
            "max_wrist_turn_rad",
            "max_guarded_distance_m",
            "min_contact_force_n",
            "slip_tolerance_m",
            "moving_slip_tolerance_m",
            "slip_truth_m",
        ):
            check_positive(float(getattr(self, name)), f"MujocoConfig.{name}")
        for name in (
            "joint_ki_nm_per_rad_s",
            "turn_stream_s",
            "pad_torsional_friction_m",
            "pad_rolling_friction_m",
        ):
            check_positive(float(getattr(self, name)), f"MujocoConfig.{name}", allow_zero=True)
        for name in ("reseat_grips", "seat_min_contacts"):
            if int(getattr(self, name)) < 0:
                raise ConfigError(f"MujocoConfig.{name} must be >= 0, got {getattr(self, name)}")
        if self.pad_condim not in (3, 4, 6):
            raise ConfigError(
                f"MujocoConfig.pad_condim must be one of (3, 4, 6), got {self.pad_condim}"
            )
        if self.noslip_iterations < 0:
            raise ConfigError(
                f"MujocoConfig.noslip_iterations must be >= 0, got {self.noslip_iterations}"
            )
        if self.sample_rate_hz * self.timestep_s > 1.0:
            raise ConfigError(
                f"MujocoConfig.sample_rate_hz ({self.sample_rate_hz}) exceeds the physics rate "
                f"1/timestep_s ({1.0 / self.timestep_s})"
            )
