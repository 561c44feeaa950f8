"""The statics robot: a fast :class:`heftkit.behaviour.robot.Robot` by rigid-body statics
(grip limit, Coulomb friction at the support, RoboSimian reach, noisy wrist sensors)."""

from heftkit.sim.statics.config import GripConfig, SlipInjection, StaticsConfig, WristSensorConfig
from heftkit.sim.statics.reach import ReachModel, limb_length_m
from heftkit.sim.statics.robot import StaticsRobot
from heftkit.sim.statics.slip import SlipEvent

__all__ = [
    "GripConfig",
    "ReachModel",
    "SlipEvent",
    "SlipInjection",
    "StaticsConfig",
    "StaticsRobot",
    "WristSensorConfig",
    "limb_length_m",
]
