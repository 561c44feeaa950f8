"""What the operator view shows at one instant: a :class:`SceneState`, plain arrays in the
holding hand's (EE1) frame. Replays, single plans and live updates all produce these; the
server (:mod:`heftkit.view.server`) only draws them."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

__all__ = ["SceneState", "empty_points"]

Array = NDArray[np.float64]


def empty_points() -> Array:
    """An empty (0, 3) point array."""
    return np.zeros((0, 3))


@dataclass(frozen=True)
class SceneState:
    """Everything drawn at one instant, EE1 frame, SI units; None means "not known (yet)".

    Quaternions are (w, x, y, z).
    """

    t_s: float = 0.0
    """Robot-clock time, s."""
    state: str = ""
    """Behaviour state (``lift``, ``com_probe``, ``shape_probe``, ``support`` …)."""
    caption: str = ""
    """One line on what just happened (the event), shown above the timeline."""
    contacts_m: Array = field(default_factory=empty_points)
    """Contact points (k, 3), m."""
    normals: Array = field(default_factory=empty_points)
    """Outward unit normals (k, 3) measured at the contacts."""
    free_m: Array = field(default_factory=empty_points)
    """Points known to be outside the object (f, 3), m."""
    com_m: Array | None = None
    """COM estimate (3,), m."""
    com_cov_m2: Array | None = None
    """COM covariance (3, 3), m² (from the event log: its diagonal, the logged std²)."""
    mass_kg: float | None = None
    """Mass estimate, kg."""
    mass_std_kg: float | None = None
    """Its standard deviation, kg."""
    gravity_ee1_mps2: Array | None = None
    """Gravity (3,) in EE1, m/s²."""
    support_point_m: Array | None = None
    """Chosen support point (3,), m (the plan's, or where EE2 pushes)."""
    support_force_n: Array | None = None
    """Force (3,) EE2 applies to the object there, N."""
    particles_m: Array | None = None
    """The planner's particles (p, 3), m (None when not known: replays do not log them)."""
    particle_scores: Array | None = None
    """Their combined heuristic (p,), [0, 1]."""
    ee2_position_m: Array | None = None
    """EE2's contact point / position (3,), m."""
    ee2_wxyz: Array | None = None
    """EE2's orientation (4,) as a quaternion (w, x, y, z), its z axis along its last move."""
    f1_n: Array | None = None
    """EE1 force (3,), N (its sensor frame, which is EE1)."""
    tau1_nm: Array | None = None
    """EE1 torque (3,), N·m."""
    f2_n: Array | None = None
    """EE2 force (3,), N, in EE2's sensor frame (drawn in the EE2 frame shown)."""
    tau2_nm: Array | None = None
    """EE2 torque (3,), N·m, EE2's sensor frame."""
    true_vertices_m: Array | None = None
    """True object mesh vertices (v, 3), m, when known (a simulated trial)."""
    true_faces: NDArray[np.int64] | None = None
    """Its triangles (f, 3)."""
    notes: tuple[str, ...] = ()
    """What is not shown and why (e.g. particles not in the event log)."""

    def with_(self, **changes: object) -> SceneState:
        """A copy with some fields replaced."""
        return replace(self, **changes)  # type: ignore[arg-type]
