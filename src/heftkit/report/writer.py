"""Write a sweep's report: Table I (CSV, Markdown), the §7 targets and the paper's figures.

Everything is drawn from what is on disk after the sweep (``trials.csv`` rows and the event
logs' traces), so a resumed sweep writes the same report as an uninterrupted one.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, Future
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

from heftkit.behaviour.events import read_events
from heftkit.behaviour.result import TrialResult
from heftkit.errors import HeftkitError
from heftkit.io._atomic import atomic_write_text
from heftkit.report.figures import MeshPanel, plot_fig3, plot_fig4c, plot_fig6, plot_fig9
from heftkit.report.table import table1, table1_markdown, write_table1
from heftkit.report.targets import TargetCheck, check_targets, targets_markdown, write_targets
from heftkit.report.targets_physics import check_physics_targets, scored_trials
from heftkit.sweep.backend import Backend, MeshArrays
from heftkit.sweep.runner import event_log_path
from heftkit.sweep.spec import TrialSpec
from heftkit.sweep.trace import TrialTrace

__all__ = ["FIG4_OBJECT", "FIGURES", "Report", "load_trace", "write_report"]

#: Figure files a report writes.
FIGURES: tuple[str, ...] = (
    "fig9_wrench_norms.png",
    "fig3_com_ellipsoids.png",
    "fig4c_com_probe.png",
    "fig6_gpis.png",
)
#: The object of the paper's Figs. 3/4 COM probe (the paper probed a pallet).
FIG4_OBJECT = "pallet"
#: Grid nodes per axis of the Fig. 6 GPIS meshes (a figure, not a measurement).
FIG6_RESOLUTION = 40
#: The line that tells a physics report's reader which targets are the physics issue's.
_STATICS_TARGETS_NOTE = (
    "These targets were set for the statics simulator; on physics they are reported for "
    "comparison, and the issue's own targets on physics follow them.\n\n"
)


_T = TypeVar("_T")


def _later(executor: Executor | None, fn: Callable[..., _T], *args: Any) -> Callable[[], _T]:
    """``fn(*args)`` on ``executor`` (started now; the result when called), or in this
    process when called (no executor)."""
    if executor is None:
        return lambda: fn(*args)
    future: Future[_T] = executor.submit(fn, *args)
    return future.result


@dataclass(frozen=True)
class Report:
    """What :func:`write_report` wrote."""

    files: tuple[Path, ...]
    """Every file written."""
    targets: tuple[TargetCheck, ...]
    """The §7 verdicts (and, on physics, issue 10's after them)."""
    markdown: str
    """Table I and the targets, as written to ``table1.md``."""


def load_trace(out_dir: str | os.PathLike[str], spec: TrialSpec) -> TrialTrace:
    """The trace a finished trial left at the end of its event log."""
    path = event_log_path(out_dir, spec)
    return TrialTrace.from_events(read_events(path), str(path))


def _fig6_runs(plan: Sequence[TrialSpec], traces: dict[TrialSpec, TrialTrace]) -> list[TrialSpec]:
    """The trial each object's Fig. 6 panel is drawn from: heftkit's, with the most
    contacts, the lowest grasp."""
    best = []
    for obj in dict.fromkeys(s.object for s in plan):
        runs = [s for s in plan if s.object == obj and s in traces]
        if runs:
            best.append(
                max(
                    runs, key=lambda s: (s.policy == "heftkit", len(traces[s].contacts_m), -s.grasp)
                )
            )
    return best


def _fig6_panels(
    runs: Sequence[TrialSpec],
    traces: dict[TrialSpec, TrialTrace],
    meshes: Sequence[Callable[[], MeshArrays]],
) -> list[MeshPanel]:
    """The Fig. 6 panels of ``runs`` (:func:`_fig6_runs`), the true mesh of each from
    ``meshes`` (one pending result per run)."""
    from heftkit.shape import GPIS, GPISConfig, MeshConfig, extract_mesh

    panels = []
    for best, true_mesh in zip(runs, meshes, strict=True):
        obj = best.object
        tr = traces[best]
        gv = gf = None
        if len(tr.contacts_m):
            try:
                gp = GPIS(GPISConfig()).fit(
                    tr.contacts_m, tr.normals, free_m=tr.free_m if len(tr.free_m) else None
                )
                mesh = extract_mesh(gp, None, MeshConfig(resolution=FIG6_RESOLUTION))
                gv, gf = mesh.vertices.copy(), mesh.faces.copy()
            except HeftkitError:
                gv = gf = None  # too few touches for a zero level set: the panel says so
        vertices, faces = true_mesh()  # after the fit: the workers' runs overlap it
        title = f"{obj} g{best.grasp} ({len(tr.contacts_m)} touches)"
        panels.append(MeshPanel(title, vertices, faces, gv, gf, tr.contacts_m))
    return panels


def write_report(
    out_dir: str | os.PathLike[str],
    plan: Sequence[TrialSpec],
    results: Sequence[TrialResult],
    backend: Backend | None,
    *,
    figures: bool = True,
    executor: Executor | None = None,
) -> Report:
    """Write ``table1.csv``, ``table1.md``, ``targets.csv`` and (``figures``) the PNGs.

    Parameters
    ----------
    out_dir
        The sweep's output folder (with its ``events/``).
    plan
        The sweep's trials, in order.
    results
        Their results, in plan order.
    backend
        The simulator (true meshes, COM probes); None or ``figures=False`` skips figures.
        On a physics backend (``Backend.physics``) Table I leaves out the trials with a
        forced slip (reported apart, never as successes) and the targets of issue 10 §4
        follow the §7 ones.
    executor
        Where the figures' simulator runs go (the true meshes, the COM probes: seconds
        each on MuJoCo), while this process draws; None runs them here, in turn.
    """
    out = Path(out_dir)
    physics = backend is not None and backend.physics
    rows = table1(scored_trials(results) if physics else results)
    checks = check_targets(results)
    extra = check_physics_targets(results) if physics else []
    write_table1(out / "table1.csv", rows)
    verdicts = [*checks, *extra]
    write_targets(out / "targets.csv", verdicts)
    forced = (
        " Trials with a forced slip (grip weakened) are left out: they are reported apart, in "
        "the targets below and in trials.csv, never as successes."
        if physics
        else ""
    )
    md = (
        "# Table I, reproduced\n\n"
        "Per object and policy: % reduction of EE1's wrench norm and % increase of EE2's "
        "(of EE1's initial norm), over the trials where EE2 supported the object; the "
        f"paper's values (Kaiser et al., Table I) beside.{forced}\n\n"
        + table1_markdown(rows)
        + "\n## Targets (issue 9 §7)\n\n"
        + (_STATICS_TARGETS_NOTE if physics else "")
        + targets_markdown(checks)
    )
    if extra:
        md += "\n## Targets on physics (issue 10 §4)\n\n" + targets_markdown(extra)
    atomic_write_text(out / "table1.md", md)
    files = [out / "table1.csv", out / "table1.md", out / "targets.csv"]
    if figures and backend is not None and plan:
        traces = {s: load_trace(out, s) for s in plan}
        # the simulator's runs first, on the executor, while this process draws
        probe_spec = next((s for s in plan if s.object == FIG4_OBJECT), plan[0])
        clean_run = _later(executor, backend.com_probe, probe_spec, False)
        kicked_run = (
            _later(executor, backend.com_probe, probe_spec, True)
            if backend.kick_model
            else clean_run
        )
        runs = _fig6_runs(plan, traces)
        meshes = [_later(executor, backend.true_mesh_ee1, s) for s in runs]
        objects = list(dict.fromkeys(s.object for s in plan))
        policies = list(dict.fromkeys(s.policy for s in plan))
        grouped: dict[tuple[str, str], list[tuple[str, TrialTrace]]] = {}
        for s in plan:
            grouped.setdefault((s.object, s.policy), []).append((f"g{s.grasp}", traces[s]))
        plot_fig9(out / FIGURES[0], grouped, objects, policies)
        clean, kicked = clean_run(), kicked_run()
        plot_fig3(out / FIGURES[1], clean.probe)
        plot_fig4c(out / FIGURES[2], clean.probe, kicked.probe, kicked.kick_span_s)
        plot_fig6(out / FIGURES[3], _fig6_panels(runs, traces, meshes))
        files += [out / f for f in FIGURES]
    return Report(files=tuple(files), targets=tuple(verdicts), markdown=md)
