"""A catalogue of simulated bulky objects built from boxes, cylinders and spheres.

Every object is the union of simple solid primitives (:class:`BoxPart`, :class:`CylinderPart`,
:class:`SpherePart`) in its own object frame (metres, z up, the floor at z = 0 for the
furniture). The surface mesh is the exact boolean union of the primitive meshes (trimesh with
the manifold3d engine), so it is watertight. Point membership (:meth:`SimObject.contains`)
is evaluated on the analytic primitives, which is exact and much faster than ray-parity tests
on the mesh.

Mass is carried the way such objects carry it: each part has a relative density (a steel
axle or a cast base is denser than a hollow tube or a wooden board), the density field is
the sum over the parts that contain a point (an overlap of two parts carries both), so the
centre of mass is exactly ``Σ ρ_i V_i c_i / Σ ρ_i V_i`` over the primitives and the
densities are scaled so the total is the object's mass.

Masses of the paper's bulky objects follow Fig. 7 of Kaiser et al. (chair 25 kg, hand-truck
14.6 kg, pallet 14.2 kg, stanchion 7.6 kg, truss 17.2 kg); the geometry is a plausible
stand-in of about the right size (0.3-1 m), not a measured model. Each of them has 5-6
operator grasp locations (:class:`Grasp`: a point on the surface and the holding hand's
approach direction into the object), as the paper ran 4-7 per object.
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

from heftkit._rays import contains, first_hits
from heftkit._validation import as_array, as_unit_vectors
from heftkit.errors import ConfigError, NumericalError
from heftkit.sim.parts import BoxPart, CylinderPart, Part, SpherePart
from heftkit.spatial import Transform

__all__ = [
    "BoxPart",
    "CylinderPart",
    "Grasp",
    "Part",
    "SimObject",
    "SpherePart",
    "canonical_object_name",
    "catalogue",
    "get_object",
    "object_names",
]


#: Helper axis for a grasp frame's x axis when the approach is (anti)parallel to z.
_ALT_UP = np.array([1.0, 0.0, 0.0])
#: An approach closer than this (|cos|) to the object's z axis uses :data:`_ALT_UP`.
_PARALLEL_COS = 0.99


@dataclass(frozen=True)
class Grasp:
    """An operator grasp location: where and from which side the holding hand (EE1) grips."""

    point_m: NDArray[np.float64]
    """Grasp point (3,) on the object's surface, object frame, m."""
    approach: NDArray[np.float64]
    """Unit approach direction (3,) of the hand, pointing into the object (object frame)."""
    label: str = ""
    """What the operator grips there, e.g. ``"backrest top edge"``."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "point_m", as_array(self.point_m, (3,), "Grasp.point_m"))
        object.__setattr__(self, "approach", as_unit_vectors(self.approach, (3,), "Grasp.approach"))

    def T_object_ee1(self) -> Transform:
        """Pose of EE1 (the holding hand's sensor frame) in the object frame at this grasp.

        EE1's origin is :attr:`point_m` and its z axis is :attr:`approach`; its x axis is the
        object's z axis (up) made orthogonal to the approach (the object's x axis when the
        approach is vertical), so the hand's pose at lift is fixed by the grasp alone.
        """
        z = self.approach
        up = np.array([0.0, 0.0, 1.0]) if abs(z[2]) < _PARALLEL_COS else _ALT_UP
        x = up - (up @ z) * z
        x /= np.linalg.norm(x)
        y = np.cross(z, x)
        return Transform(Rotation.from_matrix(np.column_stack([x, y, z])), self.point_m.copy())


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
    """Centre of mass (3,) in the object frame (from the parts' relative densities), m."""
    grasp_point_m: NDArray[np.float64]
    """Suggested point (3,) on the surface where the first hand (EE1) holds the object, m."""
    grasp_normal: NDArray[np.float64] = field(repr=False)
    """Outward unit surface normal (3,) at :attr:`grasp_point_m`."""
    grasps: tuple[Grasp, ...] = ()
    """Operator grasp locations (the first is at :attr:`grasp_point_m`)."""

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
        """Mask (n,) of the points (n, 3) (object frame, m) inside the solid (exact on the
        primitives; ray parity on the mesh for an object without parts, e.g. from a file)."""
        pts = as_array(points_m, (None, 3), "points_m")
        if not self.parts:
            out: NDArray[np.bool_] = contains(self.mesh, pts)
            return out
        inside = np.zeros(len(pts), dtype=bool)
        for part in self.parts:
            inside |= part.contains(pts)
        return inside


Ray = tuple[tuple[float, float, float], tuple[float, float, float], str]
"""(origin, direction, label) of a ray whose first hit on the mesh is a grasp point."""


@dataclass(frozen=True)
class _Spec:
    description: str
    mass_kg: float
    parts: Callable[[], tuple[Part, ...]]
    grasp_rays: tuple[Ray, ...]
    """Operator grasps: the approach is the ray's direction, the point its first hit."""


def _legs(
    xy: list[tuple[float, float]], height_m: float, radius_m: float
) -> tuple[CylinderPart, ...]:
    return tuple(CylinderPart((x, y, 0.0), (x, y, height_m), radius_m) for x, y in xy)


def _stool() -> tuple[Part, ...]:
    seat = CylinderPart((0.0, 0.0, 0.44), (0.0, 0.0, 0.48), 0.18)
    corners = [(0.12, 0.0), (-0.06, 0.104), (-0.06, -0.104)]
    return (seat, *_legs(corners, 0.45, 0.02))


# Relative densities: what each part is made of, relative to the object's lightest material.
_WOOD = 1.0
_HARDWOOD_BLOCK = 1.3
_STEEL_TUBE_FRAME = 2.5  # a 25 kg chair: welded steel legs under a wooden seat and back
_STEEL_SOLID = 6.0
_RUBBER_WHEEL = 1.5
_CAST_IRON_BASE = 3.0
_LIGHT_DIAGONAL = 0.6


def _chair() -> tuple[Part, ...]:
    seat = BoxPart((0.0, 0.0, 0.45), (0.45, 0.45, 0.05), _WOOD)
    back = BoxPart((-0.205, 0.0, 0.70), (0.04, 0.45, 0.45), 0.8 * _WOOD)
    c = 0.2
    legs = tuple(
        BoxPart((x, y, 0.215), (0.04, 0.04, 0.43), _STEEL_TUBE_FRAME)
        for x in (-c, c)
        for y in (-c, c)
    )
    return (seat, back, *legs)


def _l_bracket() -> tuple[Part, ...]:
    return (
        BoxPart((0.2, 0.0, 0.02), (0.4, 0.3, 0.04)),
        BoxPart((0.02, 0.0, 0.17), (0.04, 0.3, 0.3)),
    )


def _pallet() -> tuple[Part, ...]:
    top = tuple(
        BoxPart((0.0, y, 0.13), (0.8, 0.1, 0.02), _WOOD) for y in (-0.25, -0.125, 0.0, 0.125, 0.25)
    )
    blocks = tuple(
        BoxPart((x, y, 0.07), (0.1, 0.1, 0.10), _HARDWOOD_BLOCK)
        for x in (-0.35, 0.0, 0.35)
        for y in (-0.25, 0.25)
    )
    stringers = tuple(BoxPart((0.0, y, 0.07), (0.8, 0.1, 0.10), _WOOD) for y in (0.0,))
    bottom = tuple(BoxPart((x, 0.0, 0.01), (0.1, 0.6, 0.02), _WOOD) for x in (-0.35, 0.0, 0.35))
    return (*top, *blocks, *stringers, *bottom)


def _hand_truck() -> tuple[Part, ...]:
    rails = tuple(CylinderPart((0.0, y, 0.05), (0.0, y, 1.0), 0.015) for y in (-0.18, 0.18))
    bars = tuple(CylinderPart((0.0, -0.18, z), (0.0, 0.18, z), 0.012) for z in (0.4, 0.7, 0.98))
    nose = BoxPart((0.12, 0.0, 0.06), (0.24, 0.40, 0.012), _STEEL_SOLID)
    axle = CylinderPart((-0.06, -0.24, 0.10), (-0.06, 0.24, 0.10), 0.012, _STEEL_SOLID)
    wheels = tuple(
        CylinderPart((-0.06, y - 0.025, 0.1), (-0.06, y + 0.025, 0.1), 0.1, _RUBBER_WHEEL)
        for y in (-0.24, 0.24)
    )
    brace = tuple(CylinderPart((0.0, y, 0.1), (-0.06, y, 0.1), 0.015) for y in (-0.18, 0.18))
    return (*rails, *bars, nose, axle, *wheels, *brace)


def _stanchion() -> tuple[Part, ...]:
    base = CylinderPart((0.0, 0.0, 0.0), (0.0, 0.0, 0.04), 0.17, _CAST_IRON_BASE)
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
            diagonals.append(CylinderPart(a, b, 0.01, _LIGHT_DIAGONAL))
    return (*chords, *diagonals)


_PX, _MX, _PY, _MY, _MZ = (
    (1.0, 0.0, 0.0),
    (-1.0, 0.0, 0.0),
    (0.0, 1.0, 0.0),
    (0.0, -1.0, 0.0),
    (
        0.0,
        0.0,
        -1.0,
    ),
)

_SPECS: dict[str, _Spec] = {
    "box": _Spec(
        "a 0.6 x 0.4 x 0.3 m crate",
        10.0,
        lambda: (BoxPart((0.0, 0.0, 0.15), (0.6, 0.4, 0.3)),),
        (
            ((1.0, 0.0, 0.15), _MX, "side face"),
            ((0.0, 1.0, 0.15), _MY, "long face"),
            ((-0.2, 0.0, 1.0), _MZ, "top face near an end"),
            ((-1.0, 0.0, 0.15), _PX, "other side face"),
        ),
    ),
    "cylinder": _Spec(
        "a 0.3 m diameter, 0.5 m tall drum",
        8.0,
        lambda: (CylinderPart((0.0, 0.0, 0.0), (0.0, 0.0, 0.5), 0.15),),
        (((1.0, 0.0, 0.25), _MX, "side"),),
    ),
    "sphere": _Spec(
        "a 0.5 m diameter ball",
        9.0,
        lambda: (SpherePart((0.0, 0.0, 0.25), 0.25),),
        (((1.0, 0.0, 0.25), _MX, "equator"),),
    ),
    "stool": _Spec(
        "a round stool: seat disc on three legs, 0.48 m tall",
        7.0,
        _stool,
        (((0.0, 0.0, 1.0), _MZ, "seat top"),),
    ),
    "chair": _Spec(
        "a chair: wooden seat and back on four steel legs, 0.925 m tall (paper Fig. 7, 25 kg)",
        25.0,
        _chair,
        (
            ((-1.0, 0.0, 0.85), _PX, "backrest, rear face near the top"),
            ((-0.205, 0.0, 2.0), _MZ, "backrest top edge"),
            ((1.0, 0.0, 0.45), _MX, "seat front edge"),
            ((0.0, 1.0, 0.45), _MY, "seat side edge"),
            ((-0.205, 1.0, 0.75), _MY, "backrest side edge"),
            ((0.2, 1.0, 0.25), _MY, "front leg"),
        ),
    ),
    "l_bracket": _Spec(
        "an L-shaped bracket of two 40 mm plates",
        7.0,
        _l_bracket,
        (((0.3, 0.0, 1.0), _MZ, "long plate top"),),
    ),
    "pallet": _Spec(
        "a 0.8 x 0.6 x 0.14 m pallet: deck boards, hardwood blocks, runners "
        "(paper Fig. 7, 14.2 kg)",
        14.2,
        _pallet,
        (
            ((1.0, 0.0, 0.13), _MX, "middle deck board end"),
            ((0.0, 1.0, 0.13), _MY, "deck side edge"),
            ((1.0, 0.25, 0.07), _MX, "corner block"),
            ((0.3, 0.25, 1.0), _MZ, "deck top near a corner"),
            ((-1.0, -0.25, 0.13), _PX, "far deck board end"),
        ),
    ),
    "hand_truck": _Spec(
        "a 1 m hand-truck: tube rails and cross bars, steel nose plate and axle, wheels "
        "(paper Fig. 7, 14.6 kg)",
        14.6,
        _hand_truck,
        (
            ((0.0, -1.0, 0.7), _PY, "rail, outer side"),
            ((0.0, 0.0, 2.0), _MZ, "top handle bar"),
            ((1.0, 0.0, 0.4), _MX, "middle cross bar"),
            ((-1.0, 0.18, 0.85), _PX, "rail from behind"),
            ((1.0, 0.0, 0.06), _MX, "nose plate edge"),
        ),
    ),
    "stanchion": _Spec(
        "a queue stanchion: cast base disc, 0.95 m post, ball cap (paper Fig. 7, 7.6 kg)",
        7.6,
        _stanchion,
        (
            ((1.0, 0.0, 0.6), _MX, "post, middle"),
            ((0.0, 0.0, 2.0), _MZ, "ball cap top"),
            ((0.0, 1.0, 0.3), _MY, "post, low"),
            ((1.0, 0.0, 0.02), _MX, "base rim"),
            ((-1.0, 0.0, 0.85), _PX, "post, high"),
        ),
    ),
    "truss": _Spec(
        "a 1 m box truss segment, 0.3 m square, four chords and lighter diagonals "
        "(paper Fig. 7, 17.2 kg)",
        17.2,
        _truss,
        (
            ((0.5, 0.15, 1.0), _MZ, "top chord, middle"),
            ((-1.0, 0.15, 0.15), _PX, "chord end"),
            ((0.5, -0.15, 1.0), _MZ, "other top chord, middle"),
            ((0.375, 1.0, 0.15), _MY, "top chord, side"),
            ((0.875, 1.0, -0.15), _MY, "bottom chord near the far end"),
        ),
    ),
}


def object_names() -> tuple[str, ...]:
    """Names of every object in the catalogue, in catalogue order."""
    return tuple(_SPECS)


def _part_com(parts: tuple[Part, ...]) -> NDArray[np.float64]:
    """Centre of mass of the density field Σ ρ_i 1[x ∈ part_i] (overlaps carry both)."""
    weights = np.array([p.relative_density * p.volume_m3 for p in parts])
    centroids = np.array([p.centroid_m for p in parts])
    com: NDArray[np.float64] = weights @ centroids / weights.sum()
    return com


def _grasp_on(mesh: trimesh.Trimesh, name: str, ray: Ray) -> tuple[Grasp, NDArray[np.float64]]:
    origin, direction, label = ray
    d = np.asarray(direction, dtype=float)
    d /= np.linalg.norm(d)
    loc, _, tri = first_hits(mesh, [origin], [d])
    if len(loc) != 1:
        raise NumericalError(f"object {name!r}: the grasp ray {label!r} misses the mesh")
    normal = np.asarray(mesh.face_normals[tri[0]], dtype=float)
    return Grasp(np.asarray(loc[0], dtype=float), d, label), normal


@cache
def _build(name: str) -> SimObject:
    spec = _SPECS[name]
    parts = spec.parts()
    meshes = [p.mesh() for p in parts]
    mesh = meshes[0] if len(meshes) == 1 else trimesh.boolean.union(meshes, engine="manifold")
    if not mesh.is_watertight or mesh.volume <= 0:
        raise NumericalError(f"object {name!r}: the boolean union is not a closed solid")
    found = [_grasp_on(mesh, name, ray) for ray in spec.grasp_rays]
    grasps = tuple(g for g, _ in found)
    return SimObject(
        name=name,
        description=spec.description,
        parts=parts,
        mesh=mesh,
        mass_kg=spec.mass_kg,
        com_m=_part_com(parts),
        grasp_point_m=grasps[0].point_m.copy(),
        grasp_normal=found[0][1],
        grasps=grasps,
    )


def canonical_object_name(name: str) -> str:
    """The catalogue spelling of ``name``: ``hand-truck``, ``Hand_Truck`` → ``hand_truck``.

    Names are written with underscores everywhere heftkit prints them; hyphens and case are
    accepted on input. Unknown names are returned normalised (``get_object`` rejects them).
    """
    return name.strip().lower().replace("-", "_")


def get_object(name: str) -> SimObject:
    """The catalogue object ``name`` (a fresh mesh copy each call).

    ``name`` may be written with hyphens (``hand-truck``); the object's ``name`` is the
    catalogue spelling (``hand_truck``).

    Raises
    ------
    ConfigError
        If ``name`` is not in the catalogue; the message lists the valid names.
    """
    key = canonical_object_name(name)
    if key not in _SPECS:
        raise ConfigError(f"unknown object {name!r}; valid names: {', '.join(_SPECS)}")
    obj = _build(key)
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
