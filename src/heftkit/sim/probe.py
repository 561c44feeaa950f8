"""A probing simulator: straight-line touches cast at a mesh from random directions.

Each probe is a ray from a random point on a sphere around the object, aimed at a random
point of the object's bounding box grown by a margin (so some probes pass beside the object,
through its gaps and concavities). A probe that hits gives a **contact**: the first hit point
and the outward face normal there, optionally with Gaussian position noise and a random tilt
of the normal. A probe that misses gives **free-space** points: samples along the part of the
ray that crosses the grown bounding box, known to lie outside the object (the paper's
negative information, Section IV). Optionally the free stretch of a *hitting* probe's
approach, short of the contact, is sampled too.

Everything is deterministic given the seed. The result can be expressed in another frame
(e.g. the first hand's, ``T_ee1_object``) and written as a CONTACTS.csv plus a ground-truth
JSON with :func:`write_probe_set`.
"""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import trimesh
from numpy.typing import NDArray

from heftkit._rays import first_hits
from heftkit.errors import ConfigError, InsufficientDataError
from heftkit.io._atomic import atomic_path, atomic_write_json
from heftkit.io._contacts import ContactSet, write_contacts
from heftkit.sim.objects import SimObject
from heftkit.spatial import Transform

__all__ = ["ProbeConfig", "ProbeResult", "probe_mesh", "probe_object", "write_probe_set"]


@dataclass(frozen=True)
class ProbeConfig:
    """Settings of :func:`probe_mesh`."""

    n_contacts: int = 40
    """Number of probes that must hit (contacts returned); default 40."""
    n_free_rays: int = 10
    """Number of missing probes kept as free-space evidence; default 10 (0 = none)."""
    free_points_per_ray: int = 4
    """Free points sampled along each missing probe inside the grown box; default 4."""
    approach_free_points: int = 0
    """Free points sampled on each hitting probe's approach, short of the contact; default 0."""
    approach_standoff_m: float = 0.02
    """Approach samples stop this far before the contact, m; default 0.02."""
    aim_margin: float = 0.15
    """Aim points are drawn in the bounding box grown by this fraction of its diagonal on
    every side; default 0.15."""
    origin_radius_factor: float = 2.0
    """Probe origins lie on a sphere of this many bounding-sphere radii; default 2."""
    position_noise_m: float = 0.0
    """Standard deviation of isotropic Gaussian noise on contact points, m; default 0."""
    normal_noise_rad: float = 0.0
    """Standard deviation of the tilt of measured normals, rad; default 0."""
    max_rays: int = 100_000
    """Give up after casting this many rays; default 100000."""
    batch_size: int = 256
    """Rays cast per batch; default 256."""

    def __post_init__(self) -> None:
        for name in ("n_contacts", "max_rays", "batch_size"):
            if int(getattr(self, name)) < 1:
                raise ConfigError(f"ProbeConfig.{name} must be >= 1, got {getattr(self, name)!r}")
        for name in ("n_free_rays", "free_points_per_ray", "approach_free_points"):
            if int(getattr(self, name)) < 0:
                raise ConfigError(f"ProbeConfig.{name} must be >= 0, got {getattr(self, name)!r}")
        for name in ("approach_standoff_m", "aim_margin", "position_noise_m", "normal_noise_rad"):
            value = float(getattr(self, name))
            if not np.isfinite(value) or value < 0:
                raise ConfigError(f"ProbeConfig.{name} must be finite and >= 0, got {value!r}")
        if not np.isfinite(self.origin_radius_factor) or self.origin_radius_factor <= 1.0:
            raise ConfigError(
                f"ProbeConfig.origin_radius_factor must be > 1, got {self.origin_radius_factor!r}"
            )


@dataclass(frozen=True)
class ProbeResult:
    """Touches and free-space points from :func:`probe_mesh` (all in one frame, m)."""

    contacts_m: NDArray[np.float64]
    """Contact points (n, 3), m."""
    normals: NDArray[np.float64]
    """Outward unit normals (n, 3) measured at the contacts."""
    free_m: NDArray[np.float64]
    """Points known to be outside the object (k, 3), m."""
    ray_origins_m: NDArray[np.float64]
    """Start points (r, 3) of every probe that was kept, m (hits first, then misses)."""
    ray_directions: NDArray[np.float64]
    """Unit directions (r, 3) of the kept probes."""
    n_rays_cast: int
    """How many rays were cast in total (kept or not)."""
    free_segments_m: NDArray[np.float64] = field(default_factory=lambda: np.empty((0, 2, 3)))
    """Each kept probe's free stretch (s, 2, 3), start and end, m: from where it enters the
    grown aim box to ``approach_standoff_m`` before its (measured) contact for a hit, to where
    it leaves the box for a miss (the evidence ``GPIS.fit(free_rays_m=...)`` takes); a hit
    that starts closer than that gives none. Empty (0, 2, 3) by default."""

    def as_contact_set(self) -> ContactSet:
        """The touches as a :class:`~heftkit.io.ContactSet` (with the free segments)."""
        return ContactSet(self.contacts_m, self.normals, self.free_m, self.free_segments_m)

    def transformed(self, T_frame_object: Transform) -> ProbeResult:
        """The same result expressed in another frame: ``p_frame = T_frame_object · p``."""
        rot = T_frame_object.rotation
        return ProbeResult(
            contacts_m=T_frame_object.apply(self.contacts_m),
            normals=rot.apply(self.normals).reshape(-1, 3),
            free_m=T_frame_object.apply(self.free_m),
            ray_origins_m=T_frame_object.apply(self.ray_origins_m),
            ray_directions=rot.apply(self.ray_directions).reshape(-1, 3),
            n_rays_cast=self.n_rays_cast,
            free_segments_m=T_frame_object.apply(self.free_segments_m.reshape(-1, 3)).reshape(
                -1, 2, 3
            ),
        )


def _tilt(normals: NDArray[np.float64], sigma_rad: float, rng: np.random.Generator) -> Any:
    """Tilt each unit normal by a Gaussian angle about a random perpendicular axis."""
    if sigma_rad == 0.0 or len(normals) == 0:
        return normals
    helper = rng.normal(size=normals.shape)
    axis = np.cross(normals, helper)
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    angle = rng.normal(scale=sigma_rad, size=(len(normals), 1))
    # Rodrigues' rotation with the axis perpendicular to the normal.
    tilted = normals * np.cos(angle) + np.cross(axis, normals) * np.sin(angle)
    return tilted / np.linalg.norm(tilted, axis=1, keepdims=True)


def _box_chord(
    origins: NDArray[np.float64],
    dirs: NDArray[np.float64],
    lo: NDArray[np.float64],
    hi: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Entry and exit ray parameters of each ray through the box [lo, hi] (slab method)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / dirs
        t0 = (lo - origins) * inv
        t1 = (hi - origins) * inv
    t_near = np.nanmax(np.minimum(t0, t1), axis=1)
    t_far = np.nanmin(np.maximum(t0, t1), axis=1)
    return np.maximum(t_near, 0.0), t_far


def probe_mesh(
    mesh: trimesh.Trimesh, config: ProbeConfig | None = None, *, seed: int = 0
) -> ProbeResult:
    """Probe ``mesh`` (metres, watertight, outward faces) with random straight-line touches.

    Parameters
    ----------
    mesh
        The object's surface in its own frame, m.
    config
        Probe settings (:class:`ProbeConfig` defaults when None).
    seed
        Seed of the random generator; equal seeds give equal results.

    Returns
    -------
    ProbeResult
        ``config.n_contacts`` contacts and the free points of ``config.n_free_rays`` misses,
        in the mesh frame.

    Raises
    ------
    InsufficientDataError
        If ``config.max_rays`` rays did not give enough hits or misses.
    """
    cfg = config or ProbeConfig()
    rng = np.random.default_rng(seed)
    lo, hi = (np.asarray(b, dtype=float) for b in mesh.bounds)
    margin = cfg.aim_margin * float(np.linalg.norm(hi - lo))
    lo_aim, hi_aim = lo - margin, hi + margin
    center = 0.5 * (lo + hi)
    radius = cfg.origin_radius_factor * 0.5 * float(np.linalg.norm(hi_aim - lo_aim))

    hit_o, hit_d, hit_p, hit_n = [], [], [], []
    miss_o, miss_d, free = [], [], []
    approach: list[NDArray[np.float64]] = []
    n_hits = n_miss = cast = 0
    while n_hits < cfg.n_contacts or n_miss < cfg.n_free_rays:
        if cast >= cfg.max_rays:
            raise InsufficientDataError(
                f"probing gave {n_hits}/{cfg.n_contacts} contacts and {n_miss}/{cfg.n_free_rays}"
                f" free rays after {cast} rays (max_rays)"
            )
        b = min(cfg.batch_size, cfg.max_rays - cast)
        cast += b
        dirs_sphere = rng.normal(size=(b, 3))
        origins = center + radius * dirs_sphere / np.linalg.norm(dirs_sphere, axis=1, keepdims=True)
        targets = rng.uniform(lo_aim, hi_aim, size=(b, 3))
        dirs = targets - origins
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        loc, ray_idx, tri_idx = first_hits(mesh, origins, dirs)
        hit = np.zeros(b, dtype=bool)
        hit[ray_idx] = True
        order = np.argsort(ray_idx)
        loc, ray_idx, tri_idx = loc[order], ray_idx[order], tri_idx[order]
        take = max(0, min(len(ray_idx), cfg.n_contacts - n_hits))
        if take:
            r = ray_idx[:take]
            hit_o.append(origins[r])
            hit_d.append(dirs[r])
            hit_p.append(loc[:take])
            hit_n.append(np.asarray(mesh.face_normals[tri_idx[:take]], dtype=float))
            if cfg.approach_free_points:
                t_in, _ = _box_chord(origins[r], dirs[r], lo_aim, hi_aim)
                t_hit = np.einsum("ij,ij->i", loc[:take] - origins[r], dirs[r])
                t_end = np.maximum(t_in, t_hit - cfg.approach_standoff_m)
                u = rng.uniform(size=(take, cfg.approach_free_points))
                t = t_in[:, None] + u * (t_end - t_in)[:, None]
                approach.append(
                    (origins[r, None, :] + t[..., None] * dirs[r, None, :]).reshape(-1, 3)
                )
            n_hits += take
        miss = np.flatnonzero(~hit)[: max(0, cfg.n_free_rays - n_miss)]
        if len(miss):
            t_in, t_out = _box_chord(origins[miss], dirs[miss], lo_aim, hi_aim)
            keep = t_out > t_in
            miss, t_in, t_out = miss[keep], t_in[keep], t_out[keep]
            u = rng.uniform(size=(len(miss), cfg.free_points_per_ray))
            t = t_in[:, None] + u * (t_out - t_in)[:, None]
            free.append(
                (origins[miss, None, :] + t[..., None] * dirs[miss, None, :]).reshape(-1, 3)
            )
            miss_o.append(origins[miss])
            miss_d.append(dirs[miss])
            n_miss += len(miss)

    def stack(parts: list[NDArray[np.float64]]) -> NDArray[np.float64]:
        return np.concatenate(parts).reshape(-1, 3) if parts else np.empty((0, 3))

    contacts = stack(hit_p)
    normals = stack(hit_n)
    if cfg.position_noise_m > 0:
        contacts = contacts + rng.normal(scale=cfg.position_noise_m, size=contacts.shape)
    normals = _tilt(normals, cfg.normal_noise_rad, rng)
    origins_all = np.concatenate([stack(hit_o), stack(miss_o)])
    dirs_all = np.concatenate([stack(hit_d), stack(miss_d)])
    return ProbeResult(
        contacts_m=contacts,
        normals=normals,
        free_m=np.concatenate([stack(free), stack(approach)]),
        ray_origins_m=origins_all,
        ray_directions=dirs_all,
        n_rays_cast=cast,
        free_segments_m=_free_segments(
            origins_all, dirs_all, contacts, lo_aim, hi_aim, cfg.approach_standoff_m
        ),
    )


def _free_segments(
    origins: NDArray[np.float64],
    dirs: NDArray[np.float64],
    contacts: NDArray[np.float64],
    lo_aim: NDArray[np.float64],
    hi_aim: NDArray[np.float64],
    standoff_m: float,
) -> NDArray[np.float64]:
    """The free stretch (s, 2, 3) of each probe (hits first, ``len(contacts)`` of them, then
    misses) inside the aim box: to ``standoff_m`` before the contact, or through the box."""
    t_in, t_end = _box_chord(origins, dirs, lo_aim, hi_aim)
    n_hit = len(contacts)
    t_hit = np.einsum("ij,ij->i", contacts - origins[:n_hit], dirs[:n_hit])
    t_end[:n_hit] = np.maximum(t_in[:n_hit], t_hit - standoff_m)
    keep = t_end > t_in
    ends = np.stack([t_in, t_end], axis=1)[keep]
    return np.asarray(origins[keep, None, :] + ends[..., None] * dirs[keep, None, :], dtype=float)


def probe_object(
    obj: SimObject,
    config: ProbeConfig | None = None,
    *,
    seed: int = 0,
    T_frame_object: Transform | None = None,
) -> ProbeResult:
    """Probe a catalogue object; the result is in ``T_frame_object``'s frame when given."""
    result = probe_mesh(obj.mesh, config, seed=seed)
    return result.transformed(T_frame_object) if T_frame_object is not None else result


def write_probe_set(
    result: ProbeResult,
    contacts_csv: str | os.PathLike[str],
    truth_json: str | os.PathLike[str] | None = None,
    *,
    obj: SimObject | None = None,
    T_frame_object: Transform | None = None,
    mesh_path: str | os.PathLike[str] | None = None,
    seed: int | None = None,
    config: ProbeConfig | None = None,
) -> None:
    """Write ``result`` as CONTACTS.csv and, optionally, a ground-truth JSON beside it.

    The JSON records the object name, mass, centre of mass and grasp (object frame), the
    transform ``T_frame_object`` of the CSV's frame (4x4, identity if None), counts, seed and
    probe settings. With ``mesh_path`` the true mesh is exported there (in the CSV's frame;
    format by extension, as trimesh supports; a GLB is y-up like
    :func:`heftkit.shape.export_mesh`'s), with or without ``truth_json``, and its
    path recorded in the truth. ``mesh_path`` needs ``obj`` (else :class:`ConfigError`).
    """
    if mesh_path is not None and obj is None:
        raise ConfigError(f"mesh_path={str(mesh_path)!r} needs obj, the object whose mesh it is")
    write_contacts(contacts_csv, result.as_contact_set())
    T = T_frame_object or Transform.identity()
    if mesh_path is not None and obj is not None:
        # The true mesh is written with or without a truth file (it used to need one).
        mesh = obj.mesh.copy()
        mesh.apply_transform(T.as_matrix())
        from heftkit.shape import MESH_FORMATS, export_mesh

        if Path(mesh_path).suffix.lower() in MESH_FORMATS:  # as heftkit shape: GLB y-up
            export_mesh(mesh, mesh_path)
        else:
            with atomic_path(mesh_path) as tmp:
                mesh.export(tmp)
    if truth_json is None:
        return
    truth: dict[str, Any] = {
        "contacts_csv": str(contacts_csv),
        "frame": "CSV frame; p_csv = T_frame_object @ p_object",
        "T_frame_object": T.as_matrix().tolist(),
        "n_contacts": len(result.contacts_m),
        "n_free": len(result.free_m),
        "n_free_segments": len(result.free_segments_m),
        "n_rays_cast": result.n_rays_cast,
        "seed": seed,
        "probe_config": asdict(config) if config is not None else None,
    }
    if obj is not None:
        truth.update(
            shape=obj.name,
            description=obj.description,
            mass_kg=obj.mass_kg,
            com_object_m=obj.com_m.tolist(),
            grasp_point_object_m=obj.grasp_point_m.tolist(),
            grasp_normal_object=obj.grasp_normal.tolist(),
            bbox_diagonal_m=obj.bbox_diagonal_m,
        )
        if mesh_path is not None:
            truth["mesh_path"] = str(Path(mesh_path))
    atomic_write_json(truth_json, truth)
