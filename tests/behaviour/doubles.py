"""Scripted robot doubles for the behaviour tests: rigid-body statics of a held solid.

:class:`DoubleRobot` implements :class:`heftkit.behaviour.Robot` for a box (analytic) or a
catalogue object (its mesh): the hand holds it rigidly at EE1, wrist F/T readings are
``f = m g_s + F``, ``τ = c × m g_s + p × F`` with ``F`` EE2's frictionless push at ``p``,
plus seeded noise, bias, drift, kicks and an optional scripted slip (the object turning in
the hand about EE1's origin). Scripted faults: a reach sphere, a wrist tilt limit, a
guarded move started inside the solid raising CollisionError.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import trimesh
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from heftkit.behaviour import GuardedMove, PushResult, RobotLimits, SensorStream, WrenchStream
from heftkit.errors import CollisionError, ForceLimitError, InvalidValueError, ReachLimitError
from heftkit.sim.objects import get_object
from heftkit.spatial import Transform

Array = NDArray[np.float64]
G_WORLD = np.array([0.0, 0.0, -9.81])


class Solid:
    """A solid in the object frame: membership and ray casting."""

    def __init__(self, mesh: trimesh.Trimesh) -> None:
        self.mesh = mesh

    def contains(self, p: Array) -> bool:
        return bool(self.mesh.contains(p[None])[0])

    def ray(self, start: Array, u: Array) -> tuple[Array, Array] | None:
        hits, _, tri = self.mesh.ray.intersects_location([start], [u], multiple_hits=False)
        if len(hits) == 0:
            return None
        return np.array(hits[0], dtype=float), np.array(self.mesh.face_normals[tri[0]], dtype=float)


def box_solid(center: ArrayLike, extents: ArrayLike) -> Solid:
    m: trimesh.Trimesh = trimesh.creation.box(extents=np.asarray(extents, dtype=float))
    m.apply_translation(np.asarray(center, dtype=float))
    return Solid(m)


@dataclass
class Kick:
    t0_s: float
    duration_s: float
    torque_nm: Array
    force_n: Array


@dataclass
class Slip:
    t0_s: float
    duration_s: float
    rotvec_rad: Array
    """Total turn of the object in the hand (EE1 frame) over ``duration_s``."""


@dataclass
class DoubleRobot:
    """A scripted statics robot (module docstring). The solid and COM are in EE1."""

    solid: Solid
    mass_kg: float
    com_ee1_m: Array
    R_world_ee1: Rotation = field(
        default_factory=lambda: Rotation.from_euler("y", 90, degrees=True)
    )
    rate_hz: float = 100.0
    force_std_n: float = 0.3
    torque_std_nm: float = 0.02
    bias_f_n: Array = field(default_factory=lambda: np.array([1.0, -0.5, 0.8]))
    bias_t_nm: Array = field(default_factory=lambda: np.array([0.05, 0.02, -0.03]))
    drift_f_n_per_s: float = 0.0
    drift_t_nm_per_s: float = 0.0
    kicks: list[Kick] = field(default_factory=list)
    slip: Slip | None = None
    reach_center_ee1_m: Array | None = None
    reach_radius_m: float = 5.0
    max_tilt_rad: float = np.pi
    ee2_max_force_n: float = 400.0
    friction_coeff: float = 0.0
    """Reported μ: 0, as the double's pushes are frictionless (only the normal share)."""
    seed: int = 0
    t: float = 0.0
    push_force: Array | None = None
    push_point: Array | None = None
    touches: int = 0
    turns: int = 0
    pushes: int = 0
    log: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng(self.seed)
        self.R0 = self.R_world_ee1
        self.com_ee1_m = np.asarray(self.com_ee1_m, dtype=float)
        self._slip_done = Rotation.identity()

    # ----------------------------------------------------------------- helpers
    def _object_turn(self, t: float) -> Rotation:
        s = self.slip
        if s is None or t < s.t0_s:
            return Rotation.identity()
        frac = min(1.0, (t - s.t0_s) / s.duration_s)
        return Rotation.from_rotvec(frac * np.asarray(s.rotvec_rad, dtype=float))

    def _to_object(self, p: Array) -> Array:
        """EE1 point → the solid's (un-slipped) frame."""
        out: Array = self._object_turn(self.t).inv().apply(p)
        return out

    def _from_object(self, p: Array) -> Array:
        out: Array = self._object_turn(self.t).apply(p)
        return out

    @property
    def limits(self) -> RobotLimits:
        return RobotLimits(
            gravity_world_mps2=G_WORLD,
            ee1_max_force_n=600.0,
            ee1_max_torque_nm=200.0,
            ee2_max_force_n=self.ee2_max_force_n,
            ee2_max_torque_nm=100.0,
            max_wrist_turn_rad=0.8,
            max_guarded_distance_m=1.5,
            min_contact_force_n=1.0,
            sample_rate_hz=self.rate_hz,
            ee2_friction_coeff=self.friction_coeff,
        )

    def read_wrenches(self, duration_s: float) -> WrenchStream:
        n = max(2, round(duration_s * self.rate_hz))
        ts = self.t + (np.arange(n) + 1) / self.rate_hz
        f1 = np.empty((n, 3))
        t1 = np.empty((n, 3))
        f2 = np.empty((n, 3))
        t2 = np.zeros((n, 3))
        g_s = self.R_world_ee1.inv().apply(G_WORLD)
        for i, ti in enumerate(ts):
            c = self._object_turn(ti).apply(self.com_ee1_m)
            w = self.mass_kg * g_s
            F = np.zeros(3) if self.push_force is None else self.push_force
            p = np.zeros(3) if self.push_point is None else self.push_point
            f1[i] = w + F
            t1[i] = np.cross(c, w) + np.cross(p, F)
            f2[i] = -F
            for k in self.kicks:
                if k.t0_s <= ti < k.t0_s + k.duration_s:
                    shape = np.sin(np.pi * (ti - k.t0_s) / k.duration_s) ** 2
                    f1[i] += shape * k.force_n
                    t1[i] += shape * k.torque_nm
        f1 += (
            self.bias_f_n
            + self.drift_f_n_per_s * ts[:, None]
            + self.rng.normal(0, self.force_std_n, (n, 3))
        )
        t1 += (
            self.bias_t_nm
            + self.drift_t_nm_per_s * ts[:, None]
            + self.rng.normal(0, self.torque_std_nm, (n, 3))
        )
        f2 += self.rng.normal(0, self.force_std_n, (n, 3))
        t2 += self.rng.normal(0, self.torque_std_nm, (n, 3))
        q = np.tile(self.R_world_ee1.as_quat(scalar_first=True), (n, 1))
        self.t = float(ts[-1])
        return WrenchStream(ts, SensorStream(f1, t1, q), SensorStream(f2, t2, q.copy()))

    def T_world_ee1(self) -> Transform:
        return Transform(self.R_world_ee1, np.array([0.0, 0.0, 1.0]))

    def turn_wrist(self, rotvec_ee1_rad: ArrayLike) -> None:
        r = np.asarray(rotvec_ee1_rad, dtype=float)
        if np.linalg.norm(r) > self.limits.max_wrist_turn_rad + 1e-9:
            raise InvalidValueError(f"turn {np.linalg.norm(r)} rad above the limit")
        new = self.R_world_ee1 * Rotation.from_rotvec(r)
        if (self.R0.inv() * new).magnitude() > self.max_tilt_rad:
            raise ReachLimitError("wrist joint limit")
        self.R_world_ee1 = new
        self.turns += 1
        self.t += 1.0
        self.log.append("turn")

    def reachable(self, points_ee1_m: ArrayLike) -> NDArray[np.bool_]:
        p = np.atleast_2d(np.asarray(points_ee1_m, dtype=float))
        if self.reach_center_ee1_m is None:
            return np.ones(len(p), dtype=bool)
        return np.asarray(
            np.linalg.norm(p - self.reach_center_ee1_m, axis=1) <= self.reach_radius_m
        )

    def guarded_move(
        self,
        start_ee1_m: ArrayLike,
        direction_ee1: ArrayLike,
        max_distance_m: float,
        contact_force_n: float,
    ) -> GuardedMove:
        start = np.asarray(start_ee1_m, dtype=float)
        u = np.asarray(direction_ee1, dtype=float)
        self.touches += 1
        self.log.append("touch")
        self.push_force = None
        if not self.reachable(start)[0]:
            raise ReachLimitError(f"start {start} out of reach")
        if self.solid.contains(self._to_object(start)):
            raise CollisionError(f"start {start} inside the object")
        self.t += 0.5
        hit = self.solid.ray(self._to_object(start), self._object_turn(self.t).inv().apply(u))
        if hit is not None:
            p, n = self._from_object(hit[0]), self._object_turn(self.t).apply(hit[1])
            if float(np.linalg.norm(p - start)) <= max_distance_m:
                return GuardedMove("contact", start, p, n)
        return GuardedMove("free", start, start + max_distance_m * u, None)

    def push(self, point_ee1_m: ArrayLike, direction_ee1: ArrayLike, force_n: float) -> PushResult:
        if force_n > self.limits.ee2_max_force_n:
            raise ForceLimitError(f"push {force_n} N above {self.limits.ee2_max_force_n} N")
        p = np.asarray(point_ee1_m, dtype=float)
        u = np.asarray(direction_ee1, dtype=float)
        if not self.reachable(p)[0]:
            raise ReachLimitError(f"point {p} out of reach")
        self.pushes += 1
        self.log.append("push")
        self.t += 0.5
        hit = self.solid.ray(
            self._to_object(p - 0.05 * u), self._object_turn(self.t).inv().apply(u)
        )
        if hit is None or np.linalg.norm(self._from_object(hit[0]) - p) > 0.1:
            self.push_force = None
            return PushResult(p, 0.0, False)
        q = self._from_object(hit[0])
        n_out = self._object_turn(self.t).apply(hit[1])
        along = float(-n_out @ u)
        if along <= 0:
            self.push_force = None
            return PushResult(q, 0.0, False)
        # frictionless: only the normal share is transmitted, the hand keeps pushing
        # until the force along its direction reaches the command.
        self.push_force = -n_out * force_n
        self.push_point = q
        return PushResult(q, force_n, True)

    def retract(self) -> None:
        self.push_force = None
        self.log.append("retract")
        self.t += 0.5


def box_robot(**kw: object) -> DoubleRobot:
    """A 10 kg box 0.6 x 0.3 x 0.3 m held at one end face (EE1 z into the box)."""
    solid = box_solid([0.0, 0.0, 0.3], [0.3, 0.3, 0.6])
    defaults: dict[str, object] = dict(mass_kg=10.0, com_ee1_m=np.array([0.0, 0.0, 0.3]))
    defaults.update(kw)
    return DoubleRobot(solid=solid, **defaults)  # type: ignore[arg-type]


def object_robot(name: str, **kw: object) -> DoubleRobot:
    """A catalogue object held at its grasp (EE1 at the grasp point, z into the object)."""
    obj = get_object(name)
    T = obj.T_ee1_object()
    mesh = obj.mesh.copy()
    mesh.apply_transform(T.as_matrix())
    defaults: dict[str, object] = dict(mass_kg=obj.mass_kg, com_ee1_m=T.apply(obj.com_m))
    defaults.update(kw)
    return DoubleRobot(solid=Solid(mesh), **defaults)  # type: ignore[arg-type]
