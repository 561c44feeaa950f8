"""``--figure FILE.png`` of ``estimate``, ``shape`` and ``plan``: headless matplotlib (Agg).

Only the commands that draw import this module, and it imports matplotlib inside each
function, so building the parser stays cheap. Files are written atomically.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from heftkit.io._atomic import atomic_path

if TYPE_CHECKING:
    import trimesh

    from heftkit.io._contacts import ContactSet
    from heftkit.shape import MeshConfig

__all__ = ["FIGURE_DPI", "SIGMA_LEVEL", "estimate_figure", "plan_figure", "shape_figure"]

#: Resolution of the PNGs, dots per inch.
FIGURE_DPI = 120
#: The COM ellipsoid drawn is this many standard deviations.
SIGMA_LEVEL = 3.0
#: Contact normals in the shape figure are drawn this long, as a fraction of the object's size.
NORMAL_FRACTION = 0.08


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _ellipsoid(center: NDArray[np.float64], cov: NDArray[np.float64], k: float) -> list[Any]:
    vals, vecs = np.linalg.eigh(0.5 * (cov + cov.T))
    radii = k * np.sqrt(np.clip(vals, 0.0, None))
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 24), np.linspace(0, np.pi, 12))
    sphere = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)], axis=-1)
    pts = center + (sphere * radii) @ vecs.T
    return [pts[..., 0], pts[..., 1], pts[..., 2]]


def estimate_figure(doc: dict[str, Any], path: str) -> None:
    """The COM with its 3σ ellipsoid (sensor frame, mm) and the gravity direction of each dwell."""
    from scipy.spatial.transform import Rotation

    plt = _pyplot()
    com = np.asarray(doc["com_m"], dtype=np.float64) * 1000
    cov = np.asarray(doc["com_cov_m2"], dtype=np.float64) * 1e6
    fig = plt.figure(figsize=(6, 5))
    ax = fig.add_subplot(projection="3d")
    ax.plot_wireframe(*_ellipsoid(com, cov, SIGMA_LEVEL), color="tab:blue", linewidth=0.4)
    ax.scatter(*com, color="tab:blue", label=f"COM (ellipsoid: {SIGMA_LEVEL:g}σ)")
    ax.scatter(0, 0, 0, color="k", marker="x", label="sensor origin")
    quats = np.asarray(doc.get("dwell_quats_wxyz", []), dtype=np.float64).reshape(-1, 4)
    g_world = np.asarray(doc.get("gravity_world_mps2", [0, 0, -9.80665]), dtype=np.float64)
    scale = max(float(np.linalg.norm(com)), 50.0)
    for i, q in enumerate(quats):
        g = Rotation.from_quat(q[[1, 2, 3, 0]]).inv().apply(g_world)
        d = scale * g / np.linalg.norm(g)
        ax.quiver(0, 0, 0, *d, color="tab:red", linewidth=1,
                  label="gravity per dwell (sensor frame)" if i == 0 else None)  # fmt: skip
    lim = 1.1 * scale  # one scale on every axis, so directions look as they are
    ax.set(xlim=(-lim, lim), ylim=(-lim, lim), zlim=(-lim, lim))
    ax.set_box_aspect((1, 1, 1))
    ax.set(xlabel="x, mm", ylabel="y, mm", zlabel="z, mm")
    half_axes = SIGMA_LEVEL * np.sqrt(np.clip(np.linalg.eigvalsh(cov), 0.0, None))
    ax.set_title(
        f"mass {doc['mass_kg']:.3f} ± {doc['mass_std_kg']:.3f} kg\n"
        f"COM {SIGMA_LEVEL:g}σ half-axes " + ", ".join(f"{h:.2g}" for h in half_axes[::-1]) + " mm",
        fontsize=10,
    )
    ax.legend(loc="upper left", fontsize=8)
    _save(fig, path)


def plan_figure(plan: dict[str, Any], contacts_m: NDArray[np.float64], path: str) -> None:
    """Touches, the chosen support and its push (EE1 frame), and EE1's load before/after."""
    plt = _pyplot()
    fig = plt.figure(figsize=(10, 4.5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.scatter(*contacts_m.T, s=8, color="0.5", label="touches")
    ax.scatter(0, 0, 0, color="k", marker="x", label="EE1 (holding hand)")
    point = np.asarray(plan["candidate_point_m"], dtype=np.float64)
    force = np.asarray(plan["candidate_force_n"], dtype=np.float64)
    label = "support (grasp)" if plan["action"]["name"] == "grasp" else "candidate (not yet)"
    ax.scatter(*point, color="tab:green", s=40, label=label)
    span = float(np.ptp(contacts_m, axis=0).max()) if len(contacts_m) > 1 else 0.2
    if np.linalg.norm(force) > 0:
        d = 0.3 * span * force / np.linalg.norm(force)
        ax.quiver(*(point - d), *d, color="tab:green", label=f"push {np.linalg.norm(force):.0f} N")
    if plan.get("planned_under", {}).get("com_m") is not None:
        ax.scatter(*plan["planned_under"]["com_m"], color="tab:blue", label="COM")
    ax.set(xlabel="x, m", ylabel="y, m", zlabel="z, m")
    ax.set_title(f"action: {plan['action']['name']}")
    ax.legend(loc="upper left", fontsize=8)
    bars = fig.add_subplot(1, 2, 2)
    values = [plan["initial_wrench_norm_ee1"], plan["predicted_wrench_norm_ee1"],
              plan["predicted_wrench_norm_ee2"]]  # fmt: skip
    bars.bar(["EE1 alone", "EE1 after", "EE2 after"], values,
             color=["0.6", "tab:blue", "tab:green"])  # fmt: skip
    bars.set_ylabel(f"wrench norm ‖f‖ + ‖τ‖/L, N (L = {plan['norm_length_m']:.2g} m)")
    bars.set_title(f"confidence {plan['confidence']:.2f}")
    _save(fig, path)


def shape_figure(
    mesh: trimesh.Trimesh, data: ContactSet, path: str, config: MeshConfig | None = None
) -> None:
    """The mesh coloured by σ on the fixed scale (colour bar), contacts with normals, free points.

    ``mesh`` and ``data`` are in CONTACTS.csv's frame (z up in the picture), metres.
    """
    from matplotlib import colormaps
    from matplotlib.colors import Normalize
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # type: ignore[import-untyped]

    from heftkit.shape import MeshConfig, sigma_colours

    cfg = config or MeshConfig()
    plt = _pyplot()
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces)
    sigma = np.asarray(mesh.vertex_attributes.get("sigma", np.zeros(len(vertices))), dtype=float)
    top = cfg.sigma_color_max_m or max(float(sigma.max(initial=0.0)), 1e-9)
    face_rgba = sigma_colours(sigma[faces].mean(axis=1), top, cfg.colormap) / 255.0
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    ax.add_collection3d(
        Poly3DCollection(
            vertices[faces], facecolors=face_rgba, edgecolors=face_rgba, linewidths=0.2
        )
    )
    contacts, normals = data.contacts_m, data.normals
    size = float(np.ptp(np.vstack([vertices, contacts]), axis=0).max())
    ax.scatter(*contacts.T, s=10, color="tab:cyan", depthshade=False,
               label=f"contacts ({data.n_contacts}), normals")  # fmt: skip
    ax.quiver(*contacts.T, *(NORMAL_FRACTION * size * normals).T, color="tab:cyan",
              linewidth=0.8)  # fmt: skip
    if data.n_free:
        ax.scatter(*data.free_m.T, s=4, color="tab:green", marker=".", depthshade=False,
                   label=f"free space ({data.n_free})")  # fmt: skip
    centre = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))
    half = 0.55 * size
    ax.set(xlim=(centre[0] - half, centre[0] + half), ylim=(centre[1] - half, centre[1] + half),
           zlim=(centre[2] - half, centre[2] + half))  # fmt: skip
    ax.set_box_aspect((1, 1, 1))
    ax.set(xlabel="x, m", ylabel="y, m", zlabel="z, m")
    n_parts = len(mesh.split(only_watertight=False))
    pieces = "" if n_parts == 1 else f", {n_parts} separate pieces"
    ax.set_title(f"GPIS mesh, CONTACTS.csv frame{pieces}", fontsize=10)
    ax.legend(loc="upper left", fontsize=8)
    mappable = plt.cm.ScalarMappable(norm=Normalize(0.0, 1e3 * top), cmap=colormaps[cfg.colormap])
    bar = fig.colorbar(mappable, ax=ax, shrink=0.6, pad=0.1, extend="max")
    bar.set_label("σ of the surface, mm (fixed scale; brighter = less certain)")
    _save(fig, path)


def _save(fig: Any, path: str) -> None:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=FIGURE_DPI, format="png")
    plt.close(fig)
