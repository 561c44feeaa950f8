"""Simulation helpers for tests and benchmarks: an object catalogue and a probing simulator."""

from heftkit.sim.objects import (
    BoxPart,
    CylinderPart,
    Part,
    SimObject,
    SpherePart,
    catalogue,
    get_object,
    object_names,
)
from heftkit.sim.probe import ProbeConfig, ProbeResult, probe_mesh, probe_object, write_probe_set

__all__ = [
    "BoxPart",
    "CylinderPart",
    "Part",
    "ProbeConfig",
    "ProbeResult",
    "SimObject",
    "SpherePart",
    "catalogue",
    "get_object",
    "object_names",
    "probe_mesh",
    "probe_object",
    "write_probe_set",
]
