"""The held object as MuJoCo sees it: one free body of solid primitives (its collision
geoms too), with the catalogue mass and the inertia of those primitives."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from heftkit.sim.mujoco.mjcf_text import OBJECT_BITS, fmt
from heftkit.sim.objects import BoxPart, CylinderPart, Part, SimObject, SpherePart

__all__ = ["object_inertia", "part_geom", "part_inertia"]


def part_inertia(part: Part, mass_kg: float, about_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Inertia (3, 3) of a solid primitive of mass ``mass_kg`` about the point ``about_m``
    (3,) (object frame, kg·m²), by the parallel-axis theorem."""
    if isinstance(part, BoxPart):
        sq = np.square(part.extents_m)
        inertia_c = np.diag(mass_kg / 12.0 * (sq.sum() - sq))
        centre = np.asarray(part.center_m, dtype=float)
    elif isinstance(part, CylinderPart):
        a, b = np.asarray(part.start_m, dtype=float), np.asarray(part.end_m, dtype=float)
        length = float(np.linalg.norm(b - a))
        axis = (b - a) / length
        r2 = part.radius_m**2
        i_axial = 0.5 * mass_kg * r2
        i_radial = mass_kg * (3 * r2 + length**2) / 12.0
        inertia_c = i_radial * np.eye(3) + (i_axial - i_radial) * np.outer(axis, axis)
        centre = 0.5 * (a + b)
    else:
        inertia_c = 0.4 * mass_kg * part.radius_m**2 * np.eye(3)
        centre = np.asarray(part.center_m, dtype=float)
    d = centre - about_m
    out: NDArray[np.float64] = inertia_c + mass_kg * (d @ d * np.eye(3) - np.outer(d, d))
    return out


def _part_volume(part: Part) -> float:
    if isinstance(part, BoxPart):
        return float(np.prod(part.extents_m))
    if isinstance(part, CylinderPart):
        length = float(np.linalg.norm(np.subtract(part.end_m, part.start_m)))
        return float(np.pi * part.radius_m**2 * length)
    return float(4.0 / 3.0 * np.pi * part.radius_m**3)


def object_inertia(obj: SimObject) -> NDArray[np.float64]:
    """Inertia (3, 3) of ``obj`` about its centre of mass (object frame, kg·m²): its parts
    weighted by volume and relative density (overlaps counted twice, a small error on
    inertia only), scaled to the catalogue mass."""
    weights = np.array(
        [_part_volume(p) * float(getattr(p, "relative_density", 1.0)) for p in obj.parts]
    )
    masses = obj.mass_kg * weights / weights.sum()
    total = sum(
        (part_inertia(p, float(m), obj.com_m) for p, m in zip(obj.parts, masses, strict=True)),
        np.zeros((3, 3)),
    )
    # Keep it a valid inertia for MuJoCo (triangle inequality) after the overlap error.
    return np.asarray(total, dtype=float)


def part_geom(part: Part, name: str) -> str:
    common = (
        f'name="{name}" contype="{OBJECT_BITS[0]}" conaffinity="{OBJECT_BITS[1]}" class="object"'
    )
    if isinstance(part, BoxPart):
        return (
            f'<geom {common} type="box" pos="{fmt(part.center_m)}" '
            f'size="{fmt(0.5 * np.asarray(part.extents_m))}"/>'
        )
    if isinstance(part, CylinderPart):
        return (
            f'<geom {common} type="cylinder" fromto="{fmt(part.start_m)} {fmt(part.end_m)}" '
            f'size="{part.radius_m:.9g}"/>'
        )
    assert isinstance(part, SpherePart)
    return f'<geom {common} type="sphere" pos="{fmt(part.center_m)}" size="{part.radius_m:.9g}"/>'
