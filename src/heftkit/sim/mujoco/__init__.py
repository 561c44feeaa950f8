"""A RoboSimian-like dual-arm robot on MuJoCo physics behind the robot interface.

:class:`MujocoRobot` implements :class:`heftkit.behaviour.robot.Robot` with friction
contacts in the holding hand (real slip), joint and torque limits, IK by mink and collision
checks; see ``docs/mujoco.md``. Importing this package imports ``mujoco`` and ``mink``
(seconds); nothing else in heftkit imports it at start-up.
"""

from __future__ import annotations

from heftkit.sim.mujoco.config import MujocoConfig
from heftkit.sim.mujoco.frames import FrameConfig, FrameRecorder
from heftkit.sim.mujoco.robot import GraspSlipError, MujocoRobot

__all__ = ["FrameConfig", "FrameRecorder", "GraspSlipError", "MujocoConfig", "MujocoRobot"]
