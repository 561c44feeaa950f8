"""Wrist F/T logs from the MuJoCo robot: the payload held by friction and probed through
wrist-turn dwells (``heftkit simulate-log --sim mujoco``).

The robot grips and lifts the object at an operator grasp, then dwells at the start pose
and at ``n_poses - 1`` wrist turns of ``tilt_deg`` about axes spread around the plane
perpendicular to gravity (so each turn tilts gravity in the sensor frame). Only the dwells
are logged (the robot reads while it holds still), at the sample rate, with the statics
simulator's sensor model (bias, drift, noise) on top of MuJoCo's readings. The truth is the
object's mass and its COM in the EE1 frame at the first dwell, and how far the COM moved in
the hand over the log (slip the estimator cannot see).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit._validation import check_positive
from heftkit.errors import ConfigError
from heftkit.estimation import WrenchSamples
from heftkit.sim.mujoco.config import MujocoConfig
from heftkit.sim.mujoco.robot import MujocoRobot
from heftkit.sim.statics.config import WristSensorConfig

__all__ = ["MujocoLog", "MujocoLogSchedule", "simulate_mujoco_log"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class MujocoLogSchedule:
    """Dwells of a MuJoCo log."""

    n_poses: int = 5
    """Dwell poses including the start pose (default 5: start and four turns)."""
    tilt_deg: float = 20.0
    """Wrist turn of every other pose from the start pose, deg (default 20: the turns a
    placement is checked for)."""
    dwell_s: float = 3.0
    """Reading time per dwell, s (after the motion's own settling)."""

    def __post_init__(self) -> None:
        if self.n_poses < 2:
            raise ConfigError(f"MujocoLogSchedule.n_poses must be >= 2, got {self.n_poses}")
        check_positive(self.tilt_deg, "MujocoLogSchedule.tilt_deg")
        check_positive(self.dwell_s, "MujocoLogSchedule.dwell_s")

    def turns_ee1_rad(self, gravity_ee1: Array) -> list[Array]:
        """Rotation vectors (3,) (start-pose EE1 frame, rad) of the dwells after the start.

        The tilt axes lie in the plane perpendicular to gravity ``gravity_ee1`` (3,) (start
        pose, EE1 frame), so every turn tilts gravity in the sensor frame (a turn about
        the gravity direction would tell the estimator nothing); azimuths 0, 180, 90, 270
        deg from the EE1 axis most perpendicular to gravity, then halfway between.
        """
        g = gravity_ee1 / np.linalg.norm(gravity_ee1)
        seed = np.eye(3)[int(np.argmin(np.abs(g)))]
        u = seed - (seed @ g) * g
        u /= np.linalg.norm(u)
        v = np.cross(g, u)
        base = [0.0, 180.0, 90.0, 270.0]
        az = np.deg2rad([base[i % 4] + 45.0 * (i // 4) for i in range(self.n_poses - 1)])
        tilt = np.deg2rad(self.tilt_deg)
        return [tilt * (np.cos(a) * u + np.sin(a) * v) for a in az]


@dataclass(frozen=True)
class MujocoLog:
    """A MuJoCo log and its truth."""

    samples: WrenchSamples
    """The EE1 wrist readings of the dwells (n rows)."""
    mass_kg: float
    """The object's mass, kg."""
    com_ee1_m: Array
    """The object's true COM (3,) in the EE1 frame at the first dwell, m."""
    com_per_dwell_ee1_m: Array
    """The true COM (k, 3) in the EE1 frame at the end of each dwell, m."""
    force_bias_n: Array
    """The sensor's force bias (3,) at t = 0, N (plus drift over time)."""
    torque_bias_nm: Array
    """The sensor's torque bias (3,) at t = 0, N·m."""
    object_name: str
    """Catalogue name of the object."""
    grasp: int
    """Operator grasp index."""

    @property
    def com_displacement_m(self) -> float:
        """Largest distance of the true COM from its first-dwell position in the hand, m."""
        d = self.com_per_dwell_ee1_m - self.com_ee1_m
        return float(np.max(np.linalg.norm(d, axis=1)))

    def to_json_dict(self) -> dict[str, object]:
        """JSON form of the truth (the ``simulate-log --sim mujoco --truth`` file)."""
        return {
            "simulator": "mujoco",
            "object": self.object_name,
            "grasp": self.grasp,
            "mass_kg": self.mass_kg,
            "com_m": self.com_ee1_m.tolist(),
            "com_per_dwell_m": self.com_per_dwell_ee1_m.tolist(),
            "com_displacement_m": self.com_displacement_m,
            "force_bias_n": self.force_bias_n.tolist(),
            "torque_bias_nm": self.torque_bias_nm.tolist(),
            "n_samples": len(self.samples),
        }


def simulate_mujoco_log(
    obj: str,
    grasp: int = 0,
    schedule: MujocoLogSchedule | None = None,
    *,
    sensor: WristSensorConfig | None = None,
    config: MujocoConfig | None = None,
    seed: int = 0,
) -> MujocoLog:
    """Grip and lift ``obj`` at operator grasp ``grasp``, dwell through the wrist turns of
    ``schedule`` and return the EE1 log.

    Raises
    ------
    heftkit.errors.ReachLimitError, heftkit.errors.CollisionError, GraspSlipError
        The set-up or a turn is out of reach, touches the object, or the object slips.
    """
    sched = schedule or MujocoLogSchedule()
    robot = MujocoRobot(obj, grasp, config, ee1_sensor=sensor, seed=seed)
    R0 = robot.T_world_ee1().rotation
    turns = sched.turns_ee1_rad(R0.inv().apply(robot.limits.gravity_world_mps2))
    parts = []
    coms = []
    for k, rv in enumerate([np.zeros(3), *turns]):
        if k:
            target = R0 * Rotation.from_rotvec(rv)
            now = robot.T_world_ee1().rotation
            robot.turn_wrist((now.inv() * target).as_rotvec())
        w = robot.read_wrenches(sched.dwell_s)
        parts.append(w)
        coms.append(robot.truth_com_ee1_m())
    samples = WrenchSamples(
        np.concatenate([w.t_s for w in parts]),
        np.concatenate([w.ee1.force_n for w in parts]),
        np.concatenate([w.ee1.torque_nm for w in parts]),
        np.concatenate([w.ee1.quat_world_sensor_wxyz for w in parts]),
    )
    bias = robot.sensors["a1_"].bias
    return MujocoLog(
        samples=samples,
        mass_kg=robot.obj.mass_kg,
        com_ee1_m=coms[0],
        com_per_dwell_ee1_m=np.array(coms),
        force_bias_n=np.array(bias[:3]),
        torque_bias_nm=np.array(bias[3:]),
        object_name=robot.obj.name,
        grasp=grasp,
    )
