"""A seeded generator of furniture-like objects the catalogue does not have.

The shape benchmark (``benchmarks/bench_shape_hard.py``) needs objects nobody tuned the GPIS
on: thin members (legs, rails, slats, plates 2-4 cm thick), open frames, hollow boxes and
crates, brackets and barrels, 0.3-1 m across. :func:`generated_objects` draws them from a
handful of families with random proportions, each the union of the catalogue's primitives
(:class:`~heftkit.sim.objects.BoxPart`, :class:`~heftkit.sim.objects.CylinderPart`,
:class:`~heftkit.sim.objects.SpherePart`), meshed and checked exactly as the catalogue is.

Object ``i`` depends only on ``(seed, i)``: its family is ``FAMILIES[i % len(FAMILIES)]`` and
its proportions come from ``numpy.random.default_rng([seed, i])``. :func:`dev_and_held_out`
splits the set into a development part (tune on it) and a held-out part (never tune on it).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import trimesh

from heftkit.errors import ConfigError, NumericalError
from heftkit.sim.objects import BoxPart, CylinderPart, Part, SimObject, SpherePart, _part_com

__all__ = [
    "DEFAULT_SEED",
    "FAMILIES",
    "HELD_OUT_EVERY",
    "dev_and_held_out",
    "generated_object",
    "generated_objects",
]

#: Seed of the benchmark's generated set.
DEFAULT_SEED = 2024
#: Every ``HELD_OUT_EVERY``-th object (index % HELD_OUT_EVERY == HELD_OUT_EVERY − 1) is
#: held out.
HELD_OUT_EVERY = 4
#: Nominal density of the generated objects (soft wood), kg/m³; only the mass uses it.
DENSITY_KG_M3 = 600.0

Rng = np.random.Generator


def _thin(rng: Rng) -> float:
    """A member thickness of 2-4 cm, m."""
    return float(rng.uniform(0.02, 0.04))


def _legs_box(half_x: float, half_y: float, height: float, size: float) -> tuple[BoxPart, ...]:
    return tuple(
        BoxPart((sx * half_x, sy * half_y, height / 2), (size, size, height))
        for sx in (-1, 1)
        for sy in (-1, 1)
    )


def _stool(rng: Rng) -> tuple[Part, ...]:
    h, r_seat, t = rng.uniform(0.35, 0.6), rng.uniform(0.14, 0.22), _thin(rng)
    n_legs = int(rng.integers(3, 5))
    r_leg = 0.5 * _thin(rng)
    seat = CylinderPart((0.0, 0.0, h - t), (0.0, 0.0, h), r_seat)
    ang = 2 * np.pi * np.arange(n_legs) / n_legs + rng.uniform(0, np.pi)
    rr = 0.75 * r_seat
    feet = [(rr * np.cos(a), rr * np.sin(a)) for a in ang]
    legs = tuple(CylinderPart((x, y, 0.0), (x, y, h - t), r_leg) for x, y in feet)
    z_rung = float(rng.uniform(0.25, 0.45)) * h
    rungs = tuple(
        CylinderPart((*feet[k], z_rung), (*feet[(k + 1) % n_legs], z_rung), 0.6 * r_leg)
        for k in range(n_legs)
    )
    return (seat, *legs, *rungs)


def _chair(rng: Rng) -> tuple[Part, ...]:
    w, d, h = rng.uniform(0.36, 0.5), rng.uniform(0.36, 0.5), rng.uniform(0.4, 0.5)
    leg, t = _thin(rng), _thin(rng)
    seat = BoxPart((0.0, 0.0, h - t / 2), (d, w, t))
    legs = _legs_box(d / 2 - leg / 2, w / 2 - leg / 2, h - t, leg)
    back_h = rng.uniform(0.3, 0.5)
    n_slats = int(rng.integers(2, 5))
    x_back = -d / 2 + leg / 2
    posts = tuple(
        BoxPart((x_back, s * (w / 2 - leg / 2), h + back_h / 2), (leg, leg, back_h))
        for s in (-1, 1)
    )
    top = BoxPart((x_back, 0.0, h + back_h - 0.04), (leg, w, 0.08))
    ys = np.linspace(-w / 2 + leg, w / 2 - leg, n_slats + 2)[1:-1]
    slats = tuple(
        BoxPart((x_back, float(y), h + back_h / 2), (0.6 * leg, 0.04, back_h)) for y in ys
    )
    return (seat, *legs, *posts, top, *slats)


def _table(rng: Rng) -> tuple[Part, ...]:
    lx, ly, h = rng.uniform(0.5, 0.9), rng.uniform(0.35, 0.6), rng.uniform(0.35, 0.7)
    t, leg = _thin(rng), _thin(rng)
    top = BoxPart((0.0, 0.0, h - t / 2), (lx, ly, t))
    legs = _legs_box(lx / 2 - 0.05, ly / 2 - 0.05, h - t, leg)
    parts: list[Part] = [top, *legs]
    if rng.uniform() < 0.5:  # a shelf low down
        parts.append(BoxPart((0.0, 0.0, 0.12), (lx - 0.1, ly - 0.1, 0.6 * t)))
    return tuple(parts)


def _open_frame(rng: Rng) -> tuple[Part, ...]:
    """The twelve edges of a box, each a square bar."""
    ext = rng.uniform(0.3, 0.8, size=3)
    b = _thin(rng)
    parts: list[Part] = []
    for axis in range(3):
        others = [a for a in range(3) if a != axis]
        for s0 in (-1, 1):
            for s1 in (-1, 1):
                c = np.zeros(3)
                c[others[0]] = s0 * (ext[others[0]] - b) / 2
                c[others[1]] = s1 * (ext[others[1]] - b) / 2
                size = np.full(3, b)
                size[axis] = ext[axis]
                c[2] += ext[2] / 2
                parts.append(BoxPart(tuple(c), tuple(size)))  # type: ignore[arg-type]
    return tuple(parts)


def _crate(rng: Rng) -> tuple[Part, ...]:
    """An open-top hollow box; half of them with slatted walls."""
    lx, ly, lz = rng.uniform(0.3, 0.7), rng.uniform(0.3, 0.6), rng.uniform(0.2, 0.45)
    t = _thin(rng) * 0.75
    parts: list[Part] = [BoxPart((0.0, 0.0, t / 2), (lx, ly, t))]
    slatted = rng.uniform() < 0.5
    for axis, (length, span) in enumerate(((lx, ly), (ly, lx))):
        for s in (-1, 1):
            if not slatted:
                c = [0.0, 0.0, lz / 2]
                c[1 - axis] = s * (span - t) / 2
                size = [length, length, lz]
                size[1 - axis] = t
                parts.append(BoxPart(tuple(c), tuple(size)))  # type: ignore[arg-type]
                continue
            n = 3
            for k in range(n):
                z = t + (k + 0.5) * (lz - t) / n
                c = [0.0, 0.0, z]
                c[1 - axis] = s * (span - t) / 2
                size = [length, length, 0.5 * (lz - t) / n]
                size[1 - axis] = t
                parts.append(BoxPart(tuple(c), tuple(size)))  # type: ignore[arg-type]
    if slatted:  # corner posts hold the slats together
        parts.extend(_legs_box(lx / 2 - t, ly / 2 - t, lz, 2 * t))
    return tuple(parts)


def _bracket(rng: Rng) -> tuple[Part, ...]:
    """An L (or T) of two thin plates with a gusset."""
    a, b, w = rng.uniform(0.25, 0.5), rng.uniform(0.2, 0.45), rng.uniform(0.15, 0.35)
    t = _thin(rng)
    base = BoxPart((a / 2, 0.0, t / 2), (a, w, t))
    x_up = t / 2 if rng.uniform() < 0.6 else a / 2
    upright = BoxPart((x_up, 0.0, b / 2), (t, w, b))
    g = 0.6 * min(a, b)
    gusset = CylinderPart((x_up, 0.0, g * 0.3), (x_up + g * 0.4, 0.0, t), t / 2)
    return (base, upright, gusset)


def _barrel(rng: Rng) -> tuple[Part, ...]:
    """A drum with hoops, sometimes open (a hollow ring wall on a base)."""
    r, h = rng.uniform(0.12, 0.25), rng.uniform(0.3, 0.7)
    hoop = 0.012
    parts: list[Part]
    if rng.uniform() < 0.5:
        parts = [CylinderPart((0.0, 0.0, 0.0), (0.0, 0.0, h), r)]
    else:  # an open tub: wall of staves round a base
        t = _thin(rng)
        n = 14
        parts = [CylinderPart((0.0, 0.0, 0.0), (0.0, 0.0, t), r)]
        for k in range(n):
            ang = 2 * np.pi * k / n
            x, y = (r - t / 2) * np.cos(ang), (r - t / 2) * np.sin(ang)
            parts.append(CylinderPart((x, y, 0.0), (x, y, h), 0.6 * np.pi * r / n + t / 4))
    for z in (0.15 * h, 0.85 * h):
        parts.append(CylinderPart((0.0, 0.0, z - 0.015), (0.0, 0.0, z + 0.015), r + hoop))
    return tuple(parts)


def _shelf(rng: Rng) -> tuple[Part, ...]:
    """Two side plates and 2-4 shelves: a small bookcase without a back."""
    w, d, h = rng.uniform(0.4, 0.8), rng.uniform(0.2, 0.35), rng.uniform(0.5, 1.0)
    t = _thin(rng)
    parts: list[Part] = [BoxPart((0.0, s * (w - t) / 2, h / 2), (d, t, h)) for s in (-1, 1)]
    n = int(rng.integers(2, 5))
    for z in np.linspace(t / 2, h - t / 2, n):
        parts.append(BoxPart((0.0, 0.0, float(z)), (d, w, t)))
    return tuple(parts)


def _ladder(rng: Rng) -> tuple[Part, ...]:
    """Two rails and round rungs."""
    w, h = rng.uniform(0.3, 0.5), rng.uniform(0.6, 1.0)
    r_rail, r_rung = 0.5 * _thin(rng), 0.4 * _thin(rng)
    rails = tuple(CylinderPart((0.0, s * w / 2, 0.0), (0.0, s * w / 2, h), r_rail) for s in (-1, 1))
    n = int(rng.integers(3, 6))
    rungs = tuple(
        CylinderPart((0.0, -w / 2, float(z)), (0.0, w / 2, float(z)), r_rung)
        for z in np.linspace(0.15 * h, 0.9 * h, n)
    )
    return (*rails, *rungs)


def _sign(rng: Rng) -> tuple[Part, ...]:
    """A thin plate on a post with a round base and a knob on top."""
    h, pw, ph = rng.uniform(0.5, 0.9), rng.uniform(0.3, 0.6), rng.uniform(0.2, 0.4)
    t = _thin(rng)
    base = CylinderPart((0.0, 0.0, 0.0), (0.0, 0.0, t), rng.uniform(0.12, 0.2))
    post = CylinderPart((0.0, 0.0, t), (0.0, 0.0, h), 0.5 * _thin(rng))
    plate = BoxPart((0.0, 0.0, h - ph / 2 - 0.05), (t, pw, ph))
    knob = SpherePart((0.0, 0.0, h), 0.03)
    return (base, post, plate, knob)


def _bench(rng: Rng) -> tuple[Part, ...]:
    """Seat slats on two trestle legs."""
    lx, ly, h = rng.uniform(0.7, 1.0), rng.uniform(0.25, 0.4), rng.uniform(0.35, 0.5)
    t = _thin(rng)
    n = int(rng.integers(2, 5))
    gap = 0.02
    slat_w = (ly - (n - 1) * gap) / n
    slats = tuple(
        BoxPart((0.0, float(-ly / 2 + slat_w / 2 + k * (slat_w + gap)), h - t / 2), (lx, slat_w, t))
        for k in range(n)
    )
    legs = tuple(BoxPart((s * (lx / 2 - 0.1), 0.0, (h - t) / 2), (t, ly, h - t)) for s in (-1, 1))
    stretcher = BoxPart((0.0, 0.0, 0.4 * h), (lx - 0.2, t, t))
    return (*slats, *legs, stretcher)


#: The families, in the order object indices cycle through them.
FAMILIES: dict[str, Callable[[Rng], tuple[Part, ...]]] = {
    "stool": _stool,
    "chair": _chair,
    "table": _table,
    "open_frame": _open_frame,
    "crate": _crate,
    "bracket": _bracket,
    "barrel": _barrel,
    "shelf": _shelf,
    "ladder": _ladder,
    "sign": _sign,
    "bench": _bench,
}


def _top_grasp(mesh: trimesh.Trimesh) -> tuple[np.ndarray, np.ndarray]:
    """A grasp on the highest upward-facing face: point (3,) and outward normal (3,)."""
    normals = np.asarray(mesh.face_normals)
    up = normals[:, 2] > 0.99
    centers = np.asarray(mesh.triangles_center)
    idx = np.flatnonzero(up) if np.any(up) else np.arange(len(normals))
    best = idx[int(np.argmax(centers[idx, 2]))]
    return centers[best].astype(float), normals[best].astype(float)


def generated_object(index: int, seed: int = DEFAULT_SEED) -> SimObject:
    """Object ``index`` of the generated set drawn with ``seed``.

    Parameters
    ----------
    index : int
        Position in the set (>= 0); the family is ``FAMILIES[index % len(FAMILIES)]``.
    seed : int
        Seed of the set.

    Returns
    -------
    SimObject
        Named ``"<family>-<index>"``; mesh watertight, parts exact, mass from
        :data:`DENSITY_KG_M3`.

    Raises
    ------
    ConfigError
        If ``index`` < 0.
    NumericalError
        If the union of the parts is not a closed solid.
    """
    if int(index) < 0:
        raise ConfigError(f"index must be >= 0, got {index!r}")
    family = list(FAMILIES)[index % len(FAMILIES)]
    parts = FAMILIES[family](np.random.default_rng([seed, index]))
    meshes = [p.mesh() for p in parts]
    mesh = trimesh.boolean.union(meshes, engine="manifold")
    if not mesh.is_watertight or mesh.volume <= 0:
        raise NumericalError(f"generated object {family}-{index}: the union is not closed")
    point, normal = _top_grasp(mesh)
    return SimObject(
        name=f"{family}-{index}",
        description=f"generated {family} (seed {seed}, index {index})",
        parts=parts,
        mesh=mesh,
        mass_kg=float(DENSITY_KG_M3 * mesh.volume),
        com_m=_part_com(parts),
        grasp_point_m=point,
        grasp_normal=normal,
    )


def generated_objects(n: int = 44, seed: int = DEFAULT_SEED) -> list[SimObject]:
    """The first ``n`` generated objects (four of every family by default)."""
    return [generated_object(i, seed) for i in range(n)]


def dev_and_held_out(
    objects: list[SimObject],
) -> tuple[list[SimObject], list[SimObject]]:
    """Split a generated set: every :data:`HELD_OUT_EVERY`-th object is held out.

    Returns
    -------
    (dev, held_out) : two lists of SimObject
    """
    dev = [o for i, o in enumerate(objects) if i % HELD_OUT_EVERY != HELD_OUT_EVERY - 1]
    held = [o for i, o in enumerate(objects) if i % HELD_OUT_EVERY == HELD_OUT_EVERY - 1]
    return dev, held
