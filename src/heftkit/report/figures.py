"""The paper's figures from a sweep: Fig. 9 (wrench norms), Figs. 3 and 4c (COM probe), Fig. 6
(GPIS beside the true mesh). PNG through matplotlib's Agg backend, imported on first use,
written atomically.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from heftkit.io._atomic import atomic_path
from heftkit.report.com_probe import ComProbe
from heftkit.sweep.trace import TrialTrace

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["MeshPanel", "plot_fig3", "plot_fig4c", "plot_fig6", "plot_fig9"]

#: Resolution of the written PNGs, dots per inch.
DPI = 110
#: The equal-share level of Fig. 9 (each hand carries half of EE1's initial load).
EQUAL_SHARE = 0.5
#: A pause between readings longer than this many median sample intervals breaks a line.
GAP_FACTOR = 5.0
#: Points of the parametric ellipsoid grid (per angle) in Fig. 3.
ELLIPSOID_POINTS = 24


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Figure, path: str | os.PathLike[str]) -> None:
    plt = _pyplot()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=DPI)
    plt.close(fig)


def _with_gaps(t: NDArray[np.float64], *ys: NDArray[np.float64]) -> list[NDArray[np.float64]]:
    """Insert NaN where the readings pause (the robot moved), so no line bridges a motion."""
    if len(t) < 2:
        return [t, *ys]
    dt = np.diff(t)
    cut = np.flatnonzero(dt > GAP_FACTOR * np.median(dt)) + 1
    return [np.insert(t, cut, np.nan)] + [np.insert(y, cut, np.nan) for y in ys]


def plot_fig9(
    path: str | os.PathLike[str],
    traces: Mapping[tuple[str, str], Sequence[tuple[str, TrialTrace]]],
    objects: Sequence[str],
    policies: Sequence[str],
) -> None:
    """Fig. 9: EE1 (blue) and EE2 (red) wrench norms over each run, EE1's initial norm = 1.

    Parameters
    ----------
    path
        PNG to write.
    traces
        Per (object, policy), the runs as (label, trace).
    objects, policies
        Columns (one panel per object) and rows (one per policy).
    """
    plt = _pyplot()
    rows, cols = max(len(policies), 1), max(len(objects), 1)
    fig, axes = plt.subplots(
        rows, cols, figsize=(3.2 * cols, 2.6 * rows), squeeze=False, sharey=True
    )
    for i, policy in enumerate(policies):
        for j, obj in enumerate(objects):
            ax = axes[i][j]
            for _label, tr in traces.get((obj, policy), ()):
                if not len(tr.t_s) or not tr.initial_ee1_norm > 0:
                    continue
                t, e1, e2 = _with_gaps(tr.t_s - tr.t_s[0], tr.ee1_norm, tr.ee2_norm)
                ax.plot(t, e1 / tr.initial_ee1_norm, color="tab:blue", lw=0.9, alpha=0.8)
                ax.plot(t, e2 / tr.initial_ee1_norm, color="tab:red", lw=0.9, alpha=0.8)
            ax.axhline(EQUAL_SHARE, color="k", ls="--", lw=0.8)
            ax.set_title(f"{obj} ({policy})", fontsize=9)
            if j == 0:
                ax.set_ylabel("wrench norm / initial EE1")
            if i == rows - 1:
                ax.set_xlabel("time (s)")
    fig.suptitle("Fig. 9: EE1 (blue) and EE2 (red) wrench norms; 0.5 = equal share", fontsize=10)
    fig.tight_layout()
    _save(fig, path)


def _ellipsoid(center: NDArray[np.float64], cov: NDArray[np.float64]) -> tuple[Any, Any, Any]:
    vals, vecs = np.linalg.eigh(cov)
    radii = np.sqrt(np.clip(vals, 0.0, None))
    u = np.linspace(0.0, 2.0 * np.pi, ELLIPSOID_POINTS)
    v = np.linspace(0.0, np.pi, ELLIPSOID_POINTS)
    sphere = np.stack(
        [
            np.outer(np.cos(u), np.sin(v)),
            np.outer(np.sin(u), np.sin(v)),
            np.outer(np.ones_like(u), np.cos(v)),
        ]
    )
    pts = np.einsum("ij,jkl->ikl", vecs * radii, sphere) + center[:, None, None]
    return pts[0], pts[1], pts[2]


def plot_fig3(path: str | os.PathLike[str], probe: ComProbe, half_width_m: float = 0.6) -> None:
    """Fig. 3: the COM's 1σ ellipsoid after each dwell of a probe, gravity's line through it.

    One 3-D panel per dwell (EE1 frame); the dotted line is the line of COMs the dwell's
    gravity direction alone allows; the star is the true COM when known.
    """
    plt = _pyplot()
    k = len(probe.dwell_com_m)
    fig = plt.figure(figsize=(3.6 * k, 3.6))
    final = probe.dwell_com_m[-1]
    for i in range(k):
        ax = fig.add_subplot(1, k, i + 1, projection="3d")
        c, g = probe.dwell_com_m[i], probe.dwell_gravity_ee1[i]
        line = c[:, None] + np.outer(g, np.linspace(-1.0, 1.0, 2) * half_width_m)
        ax.plot(*line, "k:", lw=1.0)
        ax.plot_wireframe(*_ellipsoid(c, probe.dwell_cov_m2[i]), color="maroon", lw=0.4)
        ax.scatter(*c, color="maroon", s=12)
        ax.scatter(0, 0, 0, color="k", marker="s", s=14)
        if probe.true_com_m is not None:
            ax.scatter(*probe.true_com_m, color="gold", marker="*", s=80, edgecolor="k")
        for axis, set_lim in enumerate((ax.set_xlim, ax.set_ylim, ax.set_zlim)):
            set_lim(final[axis] - half_width_m, final[axis] + half_width_m)
        ax.set_title(f"after dwell {i + 1}", fontsize=9)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
    fig.suptitle("Fig. 3: COM 1σ ellipsoid over wrist rotations (EE1 frame)", fontsize=10)
    fig.tight_layout()
    _save(fig, path)


def plot_fig4c(
    path: str | os.PathLike[str],
    clean: ComProbe,
    kicked: ComProbe | None = None,
    kick_span_s: tuple[float, float] | None = None,
) -> None:
    """Fig. 4c: ‖r_s‖ ± σ through a probe (blue), and through a kicked one (red, dashed).

    ``r_s`` is the COM estimate in EE1's sensor frame, so ‖r_s‖ is its distance from the
    sensor origin. Left: the paper's model
    (:class:`~heftkit.estimation.HeteroscedasticCOMEstimator`); right, when the probe
    recorded it: heftkit's default estimator
    (:class:`~heftkit.estimation.JointPayloadEstimator`, which estimates the sensor's bias
    too) on the same readings. The undisturbed line is drawn wide and the kicked one thin and
    dashed on top of it, so neither hides the other where they agree; the kick's time span
    is shaded and in the legend.
    """
    plt = _pyplot()
    columns = [("the paper's model (no bias)", "com_norm_m", "com_std_m")]
    if clean.joint_com_norm_m is not None and clean.joint_com_std_m is not None:
        columns.append(("heftkit's default (with bias)", "joint_com_norm_m", "joint_com_std_m"))
    fig, axes = plt.subplots(
        2, len(columns), figsize=(5 + 3.5 * len(columns), 5), sharex=True, sharey="row",
        squeeze=False,
    )  # fmt: skip
    # (probe, colour, label, line style, width, z): the clean run wide underneath, the kicked
    # one thin and dashed on top, so both show where they agree.
    styles = (
        (clean, "tab:blue", "undisturbed", "-", 2.6, 2),
        (kicked, "tab:red", "kicked", "--", 1.2, 3),
    )
    for col, (title, norm_key, std_key) in enumerate(columns):
        top, bottom = axes[0, col], axes[1, col]
        for probe, colour, label, ls, lw, z in styles:
            if probe is None or not len(probe.t_s) or getattr(probe, norm_key) is None:
                continue
            t = probe.t_s - probe.t_s[0]
            norm, std = getattr(probe, norm_key), getattr(probe, std_key)
            top.plot(t, norm, color=colour, ls=ls, lw=lw, zorder=z, label=label)
            top.fill_between(t, norm - std, norm + std, color=colour, alpha=0.15)
            bottom.semilogy(t, std, color=colour, ls=ls, lw=lw, zorder=z)
        if clean.true_com_m is not None:
            top.axhline(float(np.linalg.norm(clean.true_com_m)), color="k", ls=":", label="true")
        if kick_span_s is not None and kicked is not None and len(kicked.t_s):
            t0 = kicked.t_s[0]
            for i, ax in enumerate((top, bottom)):
                ax.axvspan(kick_span_s[0] - t0, kick_span_s[1] - t0, color="r", alpha=0.12,
                           label="kick (kicked run)" if i == 0 else None)  # fmt: skip
        top.set_title(title, fontsize=9)
        top.legend(loc="lower right", fontsize=8)
        bottom.set_xlabel("time, s")
    axes[0, 0].set_ylabel("‖r_s‖, m")
    axes[1, 0].set_ylabel("COM std √tr Λ, m")
    fig.suptitle(
        "Fig. 4c: ‖r_s‖ = distance of the COM estimate from the EE1 sensor origin, ± σ, "
        "through a COM probe",
        fontsize=10,
    )
    fig.tight_layout()
    _save(fig, path)


@dataclass(frozen=True)
class MeshPanel:
    """One row of Fig. 6: an object's true mesh and the GPIS zero level set after a run."""

    title: str
    """Row title (object and run)."""
    true_vertices_m: NDArray[np.float64]
    """True mesh vertices (v, 3), EE1 frame, m."""
    true_faces: NDArray[np.int64]
    """True mesh triangles (f, 3)."""
    gpis_vertices_m: NDArray[np.float64] | None
    """GPIS zero-level-set vertices (v', 3), EE1 frame; None when it had no zero crossing."""
    gpis_faces: NDArray[np.int64] | None
    """Its triangles (f', 3)."""
    contacts_m: NDArray[np.float64]
    """The run's contact points (k, 3)."""


def plot_fig6(path: str | os.PathLike[str], panels: Sequence[MeshPanel]) -> None:
    """Fig. 6: per row, the true mesh (left) and the GPIS zero level set (right), touches."""
    plt = _pyplot()
    n = max(len(panels), 1)
    fig = plt.figure(figsize=(7.0, 3.2 * n))
    for i, p in enumerate(panels):
        lo = p.true_vertices_m.min(axis=0)
        hi = p.true_vertices_m.max(axis=0)
        mid, half = 0.5 * (lo + hi), 0.6 * float(np.max(hi - lo))
        for j, (verts, faces, colour, name) in enumerate(
            (
                (p.true_vertices_m, p.true_faces, "0.6", "true mesh"),
                (p.gpis_vertices_m, p.gpis_faces, "tab:orange", "GPIS zero level set"),
            )
        ):
            ax = fig.add_subplot(n, 2, 2 * i + j + 1, projection="3d")
            if verts is not None and faces is not None and len(faces):
                ax.plot_trisurf(
                    verts[:, 0],
                    verts[:, 1],
                    faces,
                    verts[:, 2],
                    color=colour,
                    alpha=0.5,
                    linewidth=0.0,
                )
            if len(p.contacts_m):
                ax.scatter(*p.contacts_m.T, color="k", s=10)
            for axis, set_lim in enumerate((ax.set_xlim, ax.set_ylim, ax.set_zlim)):
                set_lim(mid[axis] - half, mid[axis] + half)
            ax.set_title(f"{p.title}: {name}", fontsize=8)
    fig.suptitle(
        "Fig. 6: GPIS after the run's touches beside the true mesh (EE1 frame)", fontsize=10
    )
    fig.tight_layout()
    _save(fig, path)
