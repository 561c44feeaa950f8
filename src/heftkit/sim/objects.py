"""A catalogue of simulated bulky objects built from boxes, cylinders and spheres.

Every object is the union of simple solid primitives (:class:`BoxPart`, :class:`CylinderPart`,
:class:`SpherePart`) in its own object frame (metres, z up, the floor at z = 0 for the
furniture). The surface mesh is the exact boolean union of the primitive meshes (trimesh with
the manifold3d engine), so it is watertight and the uniform-density centre of mass follows
from its mass properties. Point membership (:meth:`SimObject.contains`) is evaluated on the
analytic primitives, which is exact and much faster than ray-parity tests on the mesh.

Masses of the paper's bulky objects follow Fig. 7 of Kaiser et al. (chair 25 kg, hand-truck
14.6 kg, pallet 14.2 kg, stanchion 7.6 kg, truss 17.2 kg); the geometry is a plausible
stand-in of about the right size (0.3-1 m), not a measured model.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cache

import numpy as np
import trimesh
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from heftkit._validation import as_array
from heftkit.errors import ConfigError, NumericalError
from heftkit.spatial import Transform

__all__ = [
    "BoxPart",
    "CylinderPart",
    "Part",
    "SimObject",
    "SpherePart",
    "catalogue",
    "get_object",
    "object_names",
]

#: Facets around a cylinder's circumference in the generated meshes.
CYLINDER_SECTIONS = 32
#: Subdivisions of the icosphere used for spheres.
SPHERE_SUBDIVISIONS = 3


@dataclass(frozen=True)
class BoxPart:
    """An axis-aligned solid box."""

    center_m: tuple[float, float, float]
    """Box centre in the object frame, m."""
    extents_m: tuple[float, float, float]
    """Full side lengths along x, y, z, m."""

    def mesh(self) -> trimesh.Trimesh:
        """The box surface as a watertight triangle mesh."""
        mesh: trimesh.Trimesh = trimesh.creation.box(extents=self.extents_m)
        mesh.apply_translation(self.center_m)
        return mesh

    def contains(self, points_m: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Mask (n,) of the points (n, 3) inside or on the box."""
        half = 0.5 * np.asarray(self.extents_m)
        mask: NDArray[np.bool_] = np.all(
            np.abs(points_m - np.asarray(self.center_m)) <= half, axis=1
        )
        return mask


@dataclass(frozen=True)
class CylinderPart:
    """A solid circular cylinder between two end-cap centres."""

    start_m: tuple[float, float, float]
    """Centre of one end cap in the object frame, m."""
    end_m: tuple[float, float, float]
    """Centre of the other end cap, m."""
    radius_m: float
    """Radius, m."""

    def mesh(self) -> trimesh.Trimesh:
        """The cylinder surface as a watertight triangle mesh."""
        mesh: trimesh.Trimesh = trimesh.creation.cylinder(
            radius=self.radius_m, segment=[self.start_m, self.end_m], sections=CYLINDER_SECTIONS
        )
        return mesh

    def contains(self, points_m: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Mask (n,) of the points (n, 3) inside or on the cylinder."""
        a = np.asarray(self.start_m)
        axis = np.asarray(self.end_m) - a
        length = float(np.linalg.norm(axis))
        axis = axis / length
        rel = points_m - a
        t = rel @ axis
        radial = np.linalg.norm(rel - np.outer(t, axis), axis=1)
        mask: NDArray[np.bool_] = (t >= 0.0) & (t <= length) & (radial <= self.radius_m)
        return mask


@dataclass(frozen=True)
class SpherePart:
    """A solid sphere."""

    center_m: tuple[float, float, float]
    """Centre in the object frame, m."""
    radius_m: float
    """Radius, m."""

    def mesh(self) -> trimesh.Trimesh:
        """The sphere surface as a watertight icosphere mesh."""
        sphere: trimesh.Trimesh = trimesh.creation.icosphere(
            subdivisions=SPHERE_SUBDIVISIONS, radius=self.radius_m
        )
        sphere.apply_translation(self.center_m)
        return sphere

    def contains(self, points_m: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Mask (n,) of the points (n, 3) inside or on the sphere."""
        mask: NDArray[np.bool_] = (
            np.linalg.norm(points_m - np.asarray(self.center_m), axis=1) <= self.radius_m
        )
        return mask


Part = BoxPart | CylinderPart | SpherePart


@dataclass(frozen=True, eq=False)
class SimObject:
    """A simulated rigid object: its surface, mass, centre of mass and first-hand grasp.

    Build instances with :func:`get_object` / :func:`catalogue`; each call returns a fresh copy
    of the mesh, so callers may transform it freely.
    """

    name: str
    """Catalogue name, e.g. ``"chair"``."""
    description: str
    """One line on what the geometry stands for."""
    parts: tuple[Part, ...]
    """The solid primitives whose union is the object (object frame, m)."""
    mesh: trimesh.Trimesh
    """Watertight surface mesh (object frame, m), outward-facing triangles."""
    mass_kg: float
    """Total mass, kg."""
    com_m: NDArray[np.float64]
    """Centre of mass (3,) in the object frame for uniform density over the solid, m."""
    grasp_point_m: NDArray[np.float64]
    """Suggested point (3,) on the surface where the first hand (EE1) holds the object, m."""
    grasp_normal: NDArray[np.float64] = field(repr=False)
    """Outward unit surface normal (3,) at :attr:`grasp_point_m`."""

    @property
    def bbox_diagonal_m(self) -> float:
        """Length of the axis-aligned bounding-box diagonal, m."""
        return float(np.linalg.norm(np.ptp(self.mesh.bounds, axis=0)))

    def T_ee1_object(self, roll_rad: float = 0.0) -> Transform:
        """Pose of the object in the first hand's frame when EE1 holds it at the grasp.

        EE1's origin is :attr:`grasp_point_m`, its z axis points into the object (along
        −:attr:`grasp_normal`) and ``roll_rad`` turns the hand about that axis.
        """
        roll = Rotation.from_rotvec([0.0, 0.0, float(roll_rad)])
        align = Rotation.align_vectors([-self.grasp_normal], [[0.0, 0.0, 1.0]])[0]
        return Transform(align * roll, self.grasp_point_m).inverse()

    def contains(self, points_m: ArrayLike) -> NDArray[np.bool_]:
        """Mask (n,) of the points (n, 3) (object frame, m) inside the solid (exact)."""
        pts = as_array(points_m, (None, 3), "points_m")
        inside = np.zeros(len(pts), dtype=bool)
        for part in self.parts:
            inside |= part.contains(pts)
        return inside


@dataclass(frozen=True)
class _Spec:
    description: str
    mass_kg: float
    parts: Callable[[], tuple[Part, ...]]
    grasp_ray: tuple[tuple[float, float, float], tuple[float, float, float]]
    """(origin, direction) of a ray whose first hit is the EE1 grasp point."""


def _legs(
    xy: list[tuple[float, float]], height_m: float, radius_m: float
) -> tuple[CylinderPart, ...]:
    return tuple(CylinderPart((x, y, 0.0), (x, y, height_m), radius_m) for x, y in xy)


def _stool() -> tuple[Part, ...]:
    seat = CylinderPart((0.0, 0.0, 0.44), (0.0, 0.0, 0.48), 0.18)
    corners = [(0.12, 0.0), (-0.06, 0.104), (-0.06, -0.104)]
    return (seat, *_legs(corners, 0.45, 0.02))


def _chair() -> tuple[Part, ...]:
    seat = BoxPart((0.0, 0.0, 0.45), (0.45, 0.45, 0.05))
    back = BoxPart((-0.205, 0.0, 0.70), (0.04, 0.45, 0.45))
    c = 0.2
    legs = tuple(BoxPart((x, y, 0.215), (0.04, 0.04, 0.43)) for x in (-c, c) for y in (-c, c))
    return (seat, back, *legs)


def _l_bracket() -> tuple[Part, ...]:
    return (
        BoxPart((0.2, 0.0, 0.02), (0.4, 0.3, 0.04)),
        BoxPart((0.02, 0.0, 0.17), (0.04, 0.3, 0.3)),
    )


def _pallet() -> tuple[Part, ...]:
    top = tuple(
        BoxPart((0.0, y, 0.13), (0.8, 0.1, 0.02)) for y in (-0.25, -0.125, 0.0, 0.125, 0.25)
    )
    blocks = tuple(
        BoxPart((x, y, 0.07), (0.1, 0.1, 0.10)) for x in (-0.35, 0.0, 0.35) for y in (-0.25, 0.25)
    )
    stringers = tuple(BoxPart((0.0, y, 0.07), (0.8, 0.1, 0.10)) for y in (0.0,))
    bottom = tuple(BoxPart((x, 0.0, 0.01), (0.1, 0.6, 0.02)) for x in (-0.35, 0.0, 0.35))
    return (*top, *blocks, *stringers, *bottom)


def _hand_truck() -> tuple[Part, ...]:
    rails = tuple(CylinderPart((0.0, y, 0.05), (0.0, y, 1.0), 0.015) for y in (-0.18, 0.18))
    bars = tuple(CylinderPart((0.0, -0.18, z), (0.0, 0.18, z), 0.012) for z in (0.4, 0.7, 0.98))
    nose = BoxPart((0.12, 0.0, 0.06), (0.24, 0.40, 0.012))
    axle = CylinderPart((-0.06, -0.24, 0.10), (-0.06, 0.24, 0.10), 0.012)
    wheels = tuple(
        CylinderPart((-0.06, y - 0.025, 0.1), (-0.06, y + 0.025, 0.1), 0.1) for y in (-0.24, 0.24)
    )
    brace = tuple(CylinderPart((0.0, y, 0.1), (-0.06, y, 0.1), 0.015) for y in (-0.18, 0.18))
    return (*rails, *bars, nose, axle, *wheels, *brace)


def _stanchion() -> tuple[Part, ...]:
    base = CylinderPart((0.0, 0.0, 0.0), (0.0, 0.0, 0.04), 0.17)
    post = CylinderPart((0.0, 0.0, 0.04), (0.0, 0.0, 0.95), 0.03)
    cap = SpherePart((0.0, 0.0, 0.95), 0.045)
    return (base, post, cap)


def _truss() -> tuple[Part, ...]:
    h, length, r = 0.15, 1.0, 0.018
    corners = [(y, z) for y in (-h, h) for z in (-h, h)]
    chords = tuple(CylinderPart((0.0, y, z), (length, y, z), r) for y, z in corners)
    diagonals: list[Part] = []
    n_bays = 4
    for i in range(n_bays):
        x0, x1 = i * length / n_bays, (i + 1) * length / n_bays
        for (ya, za), (yb, zb) in [
            ((-h, -h), (h, -h)),
            ((-h, h), (h, h)),
            ((-h, -h), (-h, h)),
            ((h, -h), (h, h)),
        ]:
            a, b = ((x0, ya, za), (x1, yb, zb)) if i % 2 == 0 else ((x1, ya, za), (x0, yb, zb))
            diagonals.append(CylinderPart(a, b, 0.01))
    return (*chords, *diagonals)


_SPECS: dict[str, _Spec] = {
    "box": _Spec(
        "a 0.6 x 0.4 x 0.3 m crate",
        10.0,
        lambda: (BoxPart((0.0, 0.0, 0.15), (0.6, 0.4, 0.3)),),
        ((1.0, 0.0, 0.15), (-1.0, 0.0, 0.0)),
    ),
    "cylinder": _Spec(
        "a 0.3 m diameter, 0.5 m tall drum",
        8.0,
        lambda: (CylinderPart((0.0, 0.0, 0.0), (0.0, 0.0, 0.5), 0.15),),
        ((1.0, 0.0, 0.25), (-1.0, 0.0, 0.0)),
    ),
    "sphere": _Spec(
        "a 0.5 m diameter ball",
        9.0,
        lambda: (SpherePart((0.0, 0.0, 0.25), 0.25),),
        ((1.0, 0.0, 0.25), (-1.0, 0.0, 0.0)),
    ),
    "stool": _Spec(
        "a round stool: seat disc on three legs, 0.48 m tall",
        7.0,
        _stool,
        ((0.0, 0.0, 1.0), (0.0, 0.0, -1.0)),
    ),
    "chair": _Spec(
        "a chair: seat, back and four square legs, 0.925 m tall (paper Fig. 7, 25 kg)",
        25.0,
        _chair,
        ((-1.0, 0.0, 0.85), (1.0, 0.0, 0.0)),
    ),
    "l_bracket": _Spec(
        "an L-shaped bracket of two 40 mm plates",
        7.0,
        _l_bracket,
        ((0.3, 0.0, 1.0), (0.0, 0.0, -1.0)),
    ),
    "pallet": _Spec(
        "a 0.8 x 0.6 x 0.14 m pallet: deck boards, blocks, runners (paper Fig. 7, 14.2 kg)",
        14.2,
        _pallet,
        ((1.0, 0.0, 0.13), (-1.0, 0.0, 0.0)),
    ),
    "hand_truck": _Spec(
        "a 1 m hand-truck: two rails, cross bars, nose plate, wheels (paper Fig. 7, 14.6 kg)",
        14.6,
        _hand_truck,
        ((0.0, -1.0, 0.7), (0.0, 1.0, 0.0)),
    ),
    "stanchion": _Spec(
        "a queue stanchion: base disc, 0.95 m post, ball cap (paper Fig. 7, 7.6 kg)",
        7.6,
        _stanchion,
        ((1.0, 0.0, 0.6), (-1.0, 0.0, 0.0)),
    ),
    "truss": _Spec(
        "a 1 m box truss segment, 0.3 m square, four chords and diagonals (paper Fig. 7, 17.2 kg)",
        17.2,
        _truss,
        ((0.5, 0.15, 1.0), (0.0, 0.0, -1.0)),
    ),
}


def object_names() -> tuple[str, ...]:
    """Names of every object in the catalogue, in catalogue order."""
    return tuple(_SPECS)


@cache
def _build(name: str) -> SimObject:
    spec = _SPECS[name]
    parts = spec.parts()
    meshes = [p.mesh() for p in parts]
    mesh = meshes[0] if len(meshes) == 1 else trimesh.boolean.union(meshes, engine="manifold")
    if not mesh.is_watertight or mesh.volume <= 0:
        raise NumericalError(f"object {name!r}: the boolean union is not a closed solid")
    origin, direction = (np.asarray(v, dtype=float) for v in spec.grasp_ray)
    direction /= np.linalg.norm(direction)
    loc, _, tri = mesh.ray.intersects_location([origin], [direction], multiple_hits=False)
    if len(loc) != 1:
        raise NumericalError(f"object {name!r}: the grasp ray misses the mesh")
    return SimObject(
        name=name,
        description=spec.description,
        parts=parts,
        mesh=mesh,
        mass_kg=spec.mass_kg,
        com_m=np.asarray(mesh.center_mass, dtype=float),
        grasp_point_m=np.asarray(loc[0], dtype=float),
        grasp_normal=np.asarray(mesh.face_normals[tri[0]], dtype=float),
    )


def get_object(name: str) -> SimObject:
    """The catalogue object ``name`` (a fresh mesh copy each call).

    Raises
    ------
    ConfigError
        If ``name`` is not in the catalogue; the message lists the valid names.
    """
    if name not in _SPECS:
        raise ConfigError(f"unknown object {name!r}; valid names: {', '.join(_SPECS)}")
    obj = _build(name)
    return dataclasses.replace(
        obj,
        mesh=obj.mesh.copy(),
        com_m=obj.com_m.copy(),
        grasp_point_m=obj.grasp_point_m.copy(),
        grasp_normal=obj.grasp_normal.copy(),
    )


def catalogue() -> dict[str, SimObject]:
    """Every catalogue object by name, in catalogue order."""
    return {name: get_object(name) for name in _SPECS}
