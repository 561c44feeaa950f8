"""Exports of a payload estimate that users load into their stack (docs/formats-export.md).

* URDF: one link whose ``<inertial>`` holds the mass, the COM (``<origin>``) and an inertia
  tensor about the COM. A force/torque log sees mass and COM only, so the inertia needs a
  shape, and its assumption is written beside it: a closed mesh (e.g. the GPIS zero level
  set of ``heftkit shape``) of uniform density, a solid box, or by default a small solid
  sphere.
* YAML: the payload as ROS 2 ``control_toolbox``'s ``GravityCompensation`` filter takes it
  (``world_frame``, ``sensor_frame``, ``CoG.pos`` in the sensor frame, ``CoG.force`` = m g
  in the world frame), plus a ``heftkit_payload`` block with the uncertainty and bias.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from heftkit.errors import DataFormatError, InvalidValueError
from heftkit.estimation._linear_model import com_from_params
from heftkit.io._atomic import atomic_write_text
from heftkit.io._estimate import EstimateDocument
from heftkit.spatial import Transform

__all__ = [
    "DEFAULT_SPHERE_RADIUS_M",
    "InertiaModel",
    "box_inertia",
    "mesh_inertia",
    "sphere_inertia",
    "urdf_text",
    "write_urdf",
    "write_yaml",
    "yaml_text",
]

#: Radius of the solid sphere assumed when no shape is given, m.
DEFAULT_SPHERE_RADIUS_M = 0.05


@dataclass(frozen=True)
class InertiaModel:
    """An inertia tensor about the COM and the assumption it rests on."""

    inertia_kg_m2: NDArray[np.float64]
    """Inertia tensor about the COM (3, 3), kg·m², axes of the COM's frame."""
    assumption: str
    """One sentence saying where it came from (written into the export)."""

    def __post_init__(self) -> None:
        I = np.asarray(self.inertia_kg_m2, dtype=np.float64)
        if I.shape != (3, 3) or not np.all(np.isfinite(I)):
            raise InvalidValueError(f"inertia must be a finite (3, 3) tensor, got {I.tolist()}")
        object.__setattr__(self, "inertia_kg_m2", 0.5 * (I + I.T))


def sphere_inertia(mass_kg: float, radius_m: float = DEFAULT_SPHERE_RADIUS_M) -> InertiaModel:
    """A solid sphere of uniform density: ``I = 2/5 m r² 𝟙``."""
    return InertiaModel(
        0.4 * mass_kg * radius_m**2 * np.eye(3),
        f"no shape given: a solid sphere of radius {radius_m:g} m of uniform density about "
        "the COM (an F/T log determines mass and COM, not inertia)",
    )


def box_inertia(mass_kg: float, size_m: NDArray[np.float64]) -> InertiaModel:
    """A solid box of uniform density, edges (3,) m along the frame's axes, centred on the
    COM: ``I_xx = m (l_y² + l_z²) / 12`` …"""
    lx, ly, lz = (float(v) for v in size_m)
    if not min(lx, ly, lz) > 0:
        raise InvalidValueError(f"box edges must be > 0, got {[lx, ly, lz]}")
    diag = np.array([ly**2 + lz**2, lx**2 + lz**2, lx**2 + ly**2]) * mass_kg / 12.0
    return InertiaModel(
        np.diag(diag),
        f"a solid box {lx:g} × {ly:g} × {lz:g} m of uniform density, centred on the COM, "
        "edges along the frame's axes",
    )


def mesh_inertia(
    mass_kg: float,
    mesh_path: str | os.PathLike[str],
    com_m: NDArray[np.float64],
    T_frame_mesh: Transform | None = None,
) -> InertiaModel:
    """The mesh as a solid of uniform density scaled to ``mass_kg``, inertia about its own
    centroid, rotated into the COM's frame (``T_frame_mesh``: the mesh's frame in the COM's
    frame; identity if None).

    An open mesh is replaced by its convex hull (said in the assumption), as is the offset
    between the mesh's centroid and the estimated COM.
    """
    from heftkit.shape import read_mesh  # heavy: only when a mesh is exported

    mesh = read_mesh(mesh_path, process=True)  # a (y-up) GLB is turned back into the frame
    how = "the closed mesh"
    if not mesh.is_volume:
        mesh = mesh.convex_hull
        how = "the convex hull of the (open) mesh"
    if not mesh.volume > 0:
        raise DataFormatError(f"{mesh_path}: the mesh encloses no volume")
    T = T_frame_mesh or Transform.identity()
    R = T.rotation_matrix
    I_mesh = np.asarray(mesh.moment_inertia, dtype=np.float64) * (mass_kg / mesh.mass)
    centroid = T.apply(np.asarray(mesh.center_mass, dtype=np.float64))
    offset = float(np.linalg.norm(centroid - com_m))
    return InertiaModel(
        R @ I_mesh @ R.T,
        f"{how} {os.path.basename(mesh_path)} as a solid of uniform density "
        f"({mesh.volume:.4g} m³), inertia about its centroid, which lies {offset:.3g} m from "
        "the estimated COM",
    )


def _fmt(x: float) -> str:
    return repr(float(x))  # shortest text that reads back to the same double


def urdf_text(doc: EstimateDocument, inertia: InertiaModel, *, robot_name: str = "payload") -> str:
    """The URDF of one link ``payload`` whose frame is the estimate's frame (sensor or hand)."""
    est = doc.estimate
    if not est.mass_kg > 0:
        raise InvalidValueError(f"a URDF inertial needs mass > 0, got {est.mass_kg:g} kg")
    robot = ET.Element("robot", name=robot_name)
    std = np.sqrt(np.clip(np.diag(est.com_cov_m2), 0.0, None))
    robot.append(
        ET.Comment(
            f" heftkit export: mass {est.mass_kg:.6g} ± {est.mass_std_kg:.3g} kg, COM "
            f"std {' '.join(_fmt(s) for s in std)} m, link frame = the estimate's "
            f"{doc.frame} frame. Inertia: {inertia.assumption}. "
        )
    )
    # MuJoCo's URDF extension: keep the (static, root) payload link as a body of its own
    # instead of fusing it into the world; other URDF readers ignore the element.
    mujoco = ET.SubElement(robot, "mujoco")
    ET.SubElement(mujoco, "compiler", fusestatic="false")
    link = ET.SubElement(robot, "link", name="payload")
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", xyz=" ".join(_fmt(c) for c in est.com_m), rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=_fmt(est.mass_kg))
    I = inertia.inertia_kg_m2
    ET.SubElement(
        inertial,
        "inertia",
        ixx=_fmt(I[0, 0]),
        ixy=_fmt(I[0, 1]),
        ixz=_fmt(I[0, 2]),
        iyy=_fmt(I[1, 1]),
        iyz=_fmt(I[1, 2]),
        izz=_fmt(I[2, 2]),
    )
    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


def write_urdf(path: str | os.PathLike[str], doc: EstimateDocument, inertia: InertiaModel) -> None:
    """Write :func:`urdf_text` atomically."""
    atomic_write_text(path, urdf_text(doc, inertia))


def _sensor_frame_com(doc: EstimateDocument) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """COM and covariance in the sensor frame (from θ when the file reports another frame)."""
    est = doc.estimate
    if doc.frame == "sensor":
        return est.com_m, est.com_cov_m2
    if est.theta is None or est.theta_cov is None:
        raise InvalidValueError(
            "the estimate reports the COM in the hand frame and has no posterior to recover "
            "the sensor-frame COM; re-run heftkit estimate with --frame sensor"
        )
    return com_from_params(est.theta, est.theta_cov)


def _yaml_list(v: NDArray[np.float64] | list[float]) -> str:
    return "[" + ", ".join(_fmt(float(x)) for x in v) + "]"


def yaml_text(doc: EstimateDocument, *, world_frame: str, sensor_frame: str) -> str:
    """The payload as control_toolbox's GravityCompensation filter parameters (YAML)."""
    est = doc.estimate
    com, cov = _sensor_frame_com(doc)
    force = est.mass_kg * doc.gravity_world_mps2
    bias_f = "null" if est.force_bias_n is None else _yaml_list(est.force_bias_n)
    bias_t = "null" if est.torque_bias_nm is None else _yaml_list(est.torque_bias_nm)
    cov_rows = "\n".join(f"    - {_yaml_list(row)}" for row in cov)
    return (
        "# heftkit export: the held payload for ROS 2 control_toolbox's GravityCompensation\n"
        "# filter (rename the top-level key to your filter chain's node / filter name).\n"
        "# CoG.pos: COM in sensor_frame, m; CoG.force: m·g in world_frame, N.\n"
        "gravity_compensation:\n"
        "  ros__parameters:\n"
        f'    world_frame: "{world_frame}"\n'
        f'    sensor_frame: "{sensor_frame}"\n'
        "    CoG:\n"
        f"      pos: {_yaml_list(com)}\n"
        f"      force: {_yaml_list(force)}\n"
        "# What a controller does not read: uncertainty and the sensor's own offsets.\n"
        "heftkit_payload:\n"
        f"  mass_kg: {_fmt(est.mass_kg)}\n"
        f"  mass_std_kg: {_fmt(est.mass_std_kg)}\n"
        f"  com_sensor_m: {_yaml_list(com)}\n"
        "  com_cov_m2:\n"
        f"{cov_rows}\n"
        f"  gravity_world_mps2: {_yaml_list(doc.gravity_world_mps2)}\n"
        f"  force_bias_n: {bias_f}\n"
        f"  torque_bias_nm: {bias_t}\n"
    )


def write_yaml(
    path: str | os.PathLike[str], doc: EstimateDocument, *, world_frame: str, sensor_frame: str
) -> None:
    """Write :func:`yaml_text` atomically."""
    atomic_write_text(path, yaml_text(doc, world_frame=world_frame, sensor_frame=sensor_frame))
