"""The holding hand's grip rating per grasp: the EE1 torque its friction grip holds.

A real driver reports its gripper's rated limit (``RobotLimits.ee1_max_torque_nm``); the
behaviour keeps its COM-probe turns under a share of it. For the MuJoCo hand a nominal
rating is not honest: a rod pinched by two lines of pad spheres, or an edge touched by the
sides of the spheres, creeps at a few tens of N·m where a flat face between full pads holds
hundreds. So the rating is *measured*, offline, per grasp (:func:`measure_grip_rating`,
``benchmarks/bench_mujoco_grip_ratings.py``), and the table :data:`GRIP_RATINGS_NM` ships
with the package: :func:`grip_rating_nm` looks a grasp up, and a grasp or hand not in it
gets the configured nominal rating.

The measurement loads the grip the way a COM probe's wrist turn does, but without the arm's
motion (whose inertia and settling add their own yield): the arm holds still at the lifted
pose while the direction of gravity turns slowly (:data:`TURN_RATE_RAD_S`) about an axis
across it, up to :data:`MAX_TURN_RAD`, in :data:`TURN_AXES` directions. The grip *gives*
where the object's COM creeps in the hand faster than :data:`CREEP_M` per
:data:`WINDOW_S`, or has moved :data:`SLIP_M` in all; the rating is the smallest EE1 torque
magnitude (sensor origin) at which any direction gave, times :data:`RATING_SHARE` (the
arm's own motion, which the measurement leaves out, makes the grip yield more). A grasp
whose grip gives in no direction gets the nominal rating.

The turns last seconds, so they miss a grip that holds every moment briefly but creeps
slowly under a sustained one (truss g4, session 8: 0.07-0.16 mm/s at 80 N·m, 10 mm after
100 s of EE2's touches). :func:`measure_rest_creep` holds the lifted object still for
:data:`REST_HOLD_S` and reports the creep rate; a grip creeping faster than
:data:`REST_CREEP_MPS` would move ``MujocoConfig.slip_truth_m`` within a trial of the
behaviour's cap (``BehaviourConfig.max_duration_s``).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit.errors import InvalidValueError
from heftkit.sim.mujoco.config import MujocoConfig

if TYPE_CHECKING:
    from heftkit.sim.mujoco.robot import MujocoRobot

__all__ = [
    "CREEP_M",
    "GRIP_RATINGS_NM",
    "MAX_TURN_RAD",
    "RATED_CONFIG",
    "RATING_SHARE",
    "RESEATED_GRIP_RATINGS_NM",
    "REST_CREEP_MPS",
    "REST_HOLD_S",
    "REST_SETTLE_S",
    "SLIP_M",
    "TURN_AXES",
    "TURN_RATE_RAD_S",
    "WINDOW_S",
    "GripRating",
    "RestCreep",
    "grip_rating_nm",
    "measure_grip_rating",
    "measure_rest_creep",
]

Array = NDArray[np.float64]

#: Gravity turns of the measurement: how many axes across gravity (evenly spaced), the
#: turn rate (rad/s) and the largest turn (rad; the behaviour's probe turns reach ~43°).
TURN_AXES = 8
TURN_RATE_RAD_S = 0.1
MAX_TURN_RAD = float(np.deg2rad(50.0))
#: The grip gives where the COM creeps in the hand more than ``CREEP_M`` (m) within
#: ``WINDOW_S`` (s), or has moved ``SLIP_M`` (m) since the turn began.
CREEP_M = 0.001
WINDOW_S = 0.5
SLIP_M = 0.005
#: Share of the measured giving torque reported as the rating.
RATING_SHARE = 0.8
#: The rest-creep test: still hold after the lift (s), settling skipped at its start (s),
#: and the largest creep rate a grip may show, m/s (0.02 mm/s: 4.8 mm over a 240 s trial,
#: just under the 5 mm counted as a true slip).
REST_HOLD_S = 10.0
REST_SETTLE_S = 1.0
REST_CREEP_MPS = 2e-5
#: Physics steps between the gravity updates of the measurement.
_STEPS_PER_UPDATE = 10

#: The hand the table was measured with: the MuJoCo settings a grip rating depends on
#: (``MujocoConfig`` defaults when measured).
RATED_CONFIG: dict[str, float | int | bool] = {
    "timestep_s": 0.002,
    "noslip_iterations": 30,
    "impratio": 100.0,
    "pad_friction": 1.5,
    "pad_condim": 6,
    "pad_torsional_friction_m": 0.02,
    "pad_rolling_friction_m": 0.02,
    "pad_solref_s": 0.004,
    "pad_nub_height_m": 0.003,
    "grooved_pads": False,
    "fine_pads": True,
    "grip_force_n": 6000.0,
    "jaw_damping_ns_per_m": 20000.0,
}

#: Measured grip ratings, N·m (EE1 torque magnitude at the sensor origin), per
#: (object name, grasp index), for the hand of :data:`RATED_CONFIG`; grasps missing here
#: gave in no direction (or were not measured) and get the nominal rating.
GRIP_RATINGS_NM: dict[tuple[str, int], float] = {
    # benchmarks/bench_mujoco_grip_ratings.py, session 8 (16 Dec 2026, patch-contact pads:
    # condim 6, a flat backing under 3 mm nubs, noslip 30, damped jaws): hand_truck,
    # pallet, stanchion and truss, all 20 grasps, held through every gravity turn, and so
    # did chair g0-g5 (measured with the pads but before the backing and jaw damping).
    # Measured at pad_rolling_friction_m 0.01; session 9's 0.02 (RATED_CONFIG) only adds
    # room to the pads' friction cones and was not measured again.
    # Session 7's table (the point-contact pads): hand_truck g0 33.8, g2 159.8, g3 70.4,
    # truss g0 66.5, g2 23.3 N·m (docs/benchmarks.md, MuJoCo, session 8).
}

#: The same for a hand re-seated on a next-best grip (``Motion.seat_rank`` > 0, the seat
#: check of ``MujocoConfig.reseat_grips``), per (object name, grasp index, seat rank); a
#: re-seated grip missing here gets the nominal rating.
RESEATED_GRIP_RATINGS_NM: dict[tuple[str, int, int], float] = {
    # session 7 (fine pads for line grips): two paper grasps re-seat, hand_truck g0 on rank
    # 3 (3 × 3 pads, as in session 6) and truss g2 on rank 1 (fine pads, hold 21.7 N·m):
    # both held through every gravity turn (session 6, round 2, 3 × 3 pads: hand_truck g2
    # rank 2 gave at 16 N·m and was rated 13.1)
}


@dataclass(frozen=True)
class GripRating:
    """What :func:`measure_grip_rating` found for one grasp."""

    gave_nm: tuple[float | None, ...]
    """EE1 torque magnitude (N·m) at which the grip gave, per turn axis (None: held through
    the whole turn)."""
    hold_nm: float
    """EE1 torque magnitude of the hold before the turns, N·m."""
    rating_nm: float | None
    """``RATING_SHARE`` × the smallest giving torque, N·m; None when the grip held through
    every turn."""


def grip_rating_nm(object_name: str, grasp: int, cfg: MujocoConfig, seat_rank: int = 0) -> float:
    """The rated EE1 torque (N·m) of the grip at ``grasp`` of ``object_name``, seated on
    the grip of rank ``seat_rank`` (0: the best, default; more: re-seated): the measured
    rating of :data:`GRIP_RATINGS_NM` (:data:`RESEATED_GRIP_RATINGS_NM`) when the hand is
    the one measured (:data:`RATED_CONFIG`), else (and for grips that held through every
    measured turn) ``cfg.ee1_max_torque_nm``; never above that nominal."""
    nominal = float(cfg.ee1_max_torque_nm)
    if any(getattr(cfg, name) != value for name, value in RATED_CONFIG.items()):
        return nominal
    if seat_rank > 0:
        return min(RESEATED_GRIP_RATINGS_NM.get((object_name, grasp, seat_rank), nominal), nominal)
    return min(GRIP_RATINGS_NM.get((object_name, grasp), nominal), nominal)


def measure_grip_rating(robot: MujocoRobot) -> GripRating:
    """Measure the grip of ``robot`` (holding its object after the lift) by turning
    gravity (module docstring); the robot's state is restored afterwards."""
    eng = robot.motion.engine
    model, data = eng.model, eng.data
    saved = copy.deepcopy(data)
    ctrl = (eng.q_ref.copy(), eng.qd_ref.copy(), eng.integral.copy())
    g0 = eng.gravity.copy()
    hold_nm = float(np.linalg.norm(eng.wrench("a1_")[1]))
    down = g0 / np.linalg.norm(g0)
    across = np.cross(down, [1.0, 0.0, 0.0])
    if np.linalg.norm(across) < 0.5:
        across = np.cross(down, [0.0, 1.0, 0.0])
    across /= np.linalg.norm(across)
    dt = float(model.opt.timestep) * _STEPS_PER_UPDATE
    n_updates = int(np.ceil(MAX_TURN_RAD / (TURN_RATE_RAD_S * dt)))
    window = max(round(WINDOW_S / dt), 1)
    gave: list[float | None] = []
    try:
        for k in range(TURN_AXES):
            axis = Rotation.from_rotvec(np.pi * k / TURN_AXES * 2 * down).apply(across)
            mujoco.mj_copyData(data, model, saved)
            eng.q_ref[:], eng.qd_ref[:], eng.integral[:] = (c.copy() for c in ctrl)
            T_ref = robot.motion.T_sensor_object()
            history: list[float] = []
            peak, found = hold_nm, None
            for i in range(1, n_updates + 1):
                g = Rotation.from_rotvec(axis * TURN_RATE_RAD_S * dt * i).apply(g0)
                model.opt.gravity[:] = g
                eng.gravity = g
                eng.step(_STEPS_PER_UPDATE)
                moved, _ = robot.motion.in_hand_change(T_ref)
                history.append(moved)
                creep = moved - history[-window - 1] if len(history) > window else 0.0
                if creep > CREEP_M or moved > SLIP_M:
                    found = peak
                    break
                peak = max(peak, float(np.linalg.norm(eng.wrench("a1_")[1])))
            gave.append(found)
    finally:
        model.opt.gravity[:] = g0
        eng.gravity = g0
        mujoco.mj_copyData(data, model, saved)
        eng.q_ref[:], eng.qd_ref[:], eng.integral[:] = ctrl
    given = [v for v in gave if v is not None]
    rating = RATING_SHARE * min(given) if given else None
    return GripRating(tuple(gave), hold_nm, rating)


@dataclass(frozen=True)
class RestCreep:
    """What :func:`measure_rest_creep` found for one grasp."""

    rate_mps: float
    """Mean speed of the object's COM in the EE1 frame over the hold (after
    :data:`REST_SETTLE_S`), m/s."""
    moved_m: float
    """COM displacement in the EE1 frame over the hold (after the settling), m."""
    hold_nm: float
    """EE1 torque magnitude of the hold (sensor origin, noise-free), N·m."""

    @property
    def creeps(self) -> bool:
        """Whether the grip creeps faster than :data:`REST_CREEP_MPS`."""
        return self.rate_mps > REST_CREEP_MPS


def measure_rest_creep(robot: MujocoRobot, hold_s: float = REST_HOLD_S) -> RestCreep:
    """Hold the object of ``robot`` (after the lift) still for :data:`REST_SETTLE_S` +
    ``hold_s`` (s) and measure how fast it creeps in the hand (module docstring); the
    robot's state is restored afterwards."""
    if not hold_s > 0:
        raise InvalidValueError(f"hold_s must be > 0, got {hold_s!r}")
    eng = robot.motion.engine
    model, data = eng.model, eng.data
    saved = copy.deepcopy(data)
    ctrl = (eng.q_ref.copy(), eng.qd_ref.copy(), eng.integral.copy())
    try:
        robot.motion.hold(eng.steps_for(REST_SETTLE_S))
        T_ref = robot.motion.T_sensor_object()
        robot.motion.hold(eng.steps_for(hold_s))
        moved, _ = robot.motion.in_hand_change(T_ref)
        hold_nm = float(np.linalg.norm(eng.wrench("a1_")[1]))
    finally:
        mujoco.mj_copyData(data, model, saved)
        eng.q_ref[:], eng.qd_ref[:], eng.integral[:] = ctrl
    return RestCreep(moved / hold_s, moved, hold_nm)
