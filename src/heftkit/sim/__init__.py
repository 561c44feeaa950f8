"""Simulation at the edge of the data flow: wrist F/T logs, an object catalogue (and object
files), a probing simulator and the statics robot (:class:`StaticsRobot`, a
:class:`heftkit.behaviour.robot.Robot`), for tests, benchmarks and users without a robot at
hand.

Names load lazily (PEP 562), so ``heftkit.sim.logs`` does not pull in trimesh.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from heftkit.sim.conformance import Check, ConformanceReport, check_robot
    from heftkit.sim.logs import (
        KickConfig,
        LogTruth,
        PayloadTruth,
        PoseSchedule,
        SensorNoise,
        SimulatedLog,
        random_payload,
        simulate_log,
    )
    from heftkit.sim.object_file import load_object_file
    from heftkit.sim.objects import (
        BoxPart,
        CylinderPart,
        Grasp,
        Part,
        SimObject,
        SpherePart,
        catalogue,
        get_object,
        object_names,
    )
    from heftkit.sim.probe import (
        ProbeConfig,
        ProbeResult,
        probe_mesh,
        probe_object,
        write_probe_set,
    )
    from heftkit.sim.statics import (
        GripConfig,
        ReachModel,
        SlipEvent,
        SlipInjection,
        StaticsConfig,
        StaticsRobot,
        WristSensorConfig,
    )
    from heftkit.sim.touch import MeshToucher

_WHERE = {
    **dict.fromkeys(
        [
            "KickConfig",
            "LogTruth",
            "PayloadTruth",
            "PoseSchedule",
            "SensorNoise",
            "SimulatedLog",
            "random_payload",
            "simulate_log",
        ],
        "heftkit.sim.logs",
    ),
    **dict.fromkeys(
        [
            "BoxPart",
            "CylinderPart",
            "Grasp",
            "Part",
            "SimObject",
            "SpherePart",
            "catalogue",
            "get_object",
            "object_names",
        ],
        "heftkit.sim.objects",
    ),
    **dict.fromkeys(
        ["ProbeConfig", "ProbeResult", "probe_mesh", "probe_object", "write_probe_set"],
        "heftkit.sim.probe",
    ),
    **dict.fromkeys(
        [
            "GripConfig",
            "ReachModel",
            "SlipEvent",
            "SlipInjection",
            "StaticsConfig",
            "StaticsRobot",
            "WristSensorConfig",
        ],
        "heftkit.sim.statics",
    ),
    "MeshToucher": "heftkit.sim.touch",
    "load_object_file": "heftkit.sim.object_file",
    **dict.fromkeys(["Check", "ConformanceReport", "check_robot"], "heftkit.sim.conformance"),
}

__all__ = [
    "BoxPart",
    "Check",
    "ConformanceReport",
    "CylinderPart",
    "Grasp",
    "GripConfig",
    "KickConfig",
    "LogTruth",
    "MeshToucher",
    "Part",
    "PayloadTruth",
    "PoseSchedule",
    "ProbeConfig",
    "ProbeResult",
    "ReachModel",
    "SensorNoise",
    "SimObject",
    "SimulatedLog",
    "SlipEvent",
    "SlipInjection",
    "SpherePart",
    "StaticsConfig",
    "StaticsRobot",
    "WristSensorConfig",
    "catalogue",
    "check_robot",
    "get_object",
    "load_object_file",
    "object_names",
    "probe_mesh",
    "probe_object",
    "random_payload",
    "simulate_log",
    "write_probe_set",
]


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        return getattr(importlib.import_module(_WHERE[name]), name)
    raise AttributeError(f"module 'heftkit.sim' has no attribute {name!r}")


def __dir__() -> list[str]:
    return __all__
