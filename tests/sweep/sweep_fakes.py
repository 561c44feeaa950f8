"""A fake simulator backend for the sweep and report tests: deterministic, fast, picklable."""

from __future__ import annotations

import math
import time

import numpy as np
import trimesh

from heftkit.behaviour.events import EventLog
from heftkit.behaviour.result import TrialResult
from heftkit.errors import ConfigError
from heftkit.report.com_probe import ComProbe
from heftkit.sweep.backend import Backend, ComProbeRun, MeshArrays
from heftkit.sweep.spec import ObjectSource, TrialSpec
from heftkit.sweep.trace import TrialOutput, TrialTrace

GRASPS = {"cube": 3, "rod": 2}
CALLS: list[str] = []
"""Names of the trials run in this process, in order."""
STOP_AT: list[int] = []
"""When set to [k], the k-th call (1-based) raises KeyboardInterrupt before running."""
SLEEP_S: list[float] = [0.0]


def names() -> tuple[str, ...]:
    return tuple(GRASPS)


def builtin(name: str) -> ObjectSource:
    if name not in GRASPS:
        raise ConfigError(f"unknown object {name!r}; valid: {', '.join(GRASPS)}")
    return ObjectSource(name, GRASPS[name])


def from_file(path: str) -> ObjectSource:
    return ObjectSource("filed", 2, file=path)


def sphere_points(n: int, radius_m: float = 0.2) -> tuple[np.ndarray, np.ndarray]:
    i = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * i / n)
    theta = np.pi * (1 + 5**0.5) * i
    u = np.column_stack([np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)])
    return radius_m * u, u


def run_trial(spec: TrialSpec, events: EventLog) -> TrialOutput:
    CALLS.append(spec.name)
    if STOP_AT and len(CALLS) == STOP_AT[0]:
        raise KeyboardInterrupt
    if SLEEP_S[0]:
        time.sleep(SLEEP_S[0])
    events.emit("state", 0.0, "lift")
    good = spec.policy == "heftkit"
    fail = spec.object == "rod" and spec.grasp == 1 and not good
    red = (50.0 + 5 * spec.grasp) if good else (20.0 + spec.grasp)
    t = np.linspace(0.0, 5.0, 51)
    ee1 = 100.0 * np.where(t < 2.5, 1.0, 1.0 - red / 100.0)
    ee2 = 100.0 * np.where(t < 2.5, 0.0, red / 100.0)
    n_touch = 12 if good else 4
    contacts, normals = sphere_points(n_touch)
    result = TrialResult(
        object=spec.object,
        grasp=spec.grasp,
        seed=spec.seed,
        policy=spec.policy,
        outcome="failure" if fail else "success",
        failure_reason="out_of_reach" if fail else None,
        failure_detail="support point 1.2 m from the shoulder" if fail else "",
        ee1_reduction_pct=math.nan if fail else red,
        ee2_increase_pct=math.nan if fail else red,
        ee2_ee1_ratio=math.nan if fail else red / (100.0 - red),
        touches=n_touch,
        wrist_turns=2,
        slip_injected=spec.slip_injected,
        slip_detected_s=0.2 if spec.slip_injected else math.nan,
        duration_s=5.0 + spec.grasp,
    )
    trace = TrialTrace(t, ee1, ee2, 100.0, contacts, normals, np.array([[0.5, 0.0, 0.0]]))
    return TrialOutput(result, trace)


def true_mesh(spec: TrialSpec) -> MeshArrays:
    mesh = trimesh.creation.icosphere(subdivisions=2, radius=0.2)
    return np.asarray(mesh.vertices), np.asarray(mesh.faces)


def com_probe(spec: TrialSpec, kick: bool) -> ComProbeRun:
    t = np.linspace(0.0, 9.0, 91)
    std = 0.1 * np.exp(-t) + (0.01 if kick else 0.0)
    com = np.array([0.2, 0.1, -0.3])
    probe = ComProbe(
        t_s=t,
        com_norm_m=np.full_like(t, np.linalg.norm(com)),
        com_std_m=std,
        dwell_com_m=np.tile(com, (3, 1)),
        dwell_cov_m2=np.tile(np.diag([1e-3, 1e-3, 4e-2]), (3, 1, 1)),
        dwell_gravity_ee1=np.array([[0, 0, -1.0], [0, -0.5, -0.866], [0.5, 0, -0.866]]),
        true_com_m=com,
    )
    return ComProbeRun(probe, (6.0, 6.5) if kick else None)


FAKE = Backend(
    name="fake",
    object_names=names,
    builtin_object=builtin,
    file_object=from_file,
    run_trial=run_trial,
    true_mesh_ee1=true_mesh,
    com_probe=com_probe,
)
