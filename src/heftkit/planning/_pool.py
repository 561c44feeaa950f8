"""The planner's particle pool: every evaluated candidate with its provenance (EE1 frame)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from numpy.typing import NDArray

from heftkit.errors import ShapeError
from heftkit.planning._support import SupportForces
from heftkit.surface import SurfaceSample

__all__ = ["ParticleEvaluation", "ParticleOrigin"]

Array = NDArray[np.float64]


class ParticleOrigin(IntEnum):
    """Where a particle of the pool came from (stored per particle as int8)."""

    PROBED_CONTACT = 0
    """A probed contact with a measured normal: its point and normal are measurements, and
    the pool's ``surface.grad`` row there is that measured **outward** unit normal."""
    SEED = 1
    """A caller's extra candidate without a measured normal (GPIS normal)."""
    SAMPLED = 2
    """Drawn uniformly in the workspace (∩ the model's domain)."""
    REFINED = 3
    """Proposed by a cross-entropy refinement move."""


@dataclass(frozen=True)
class ParticleEvaluation:
    """Everything known about a set of p evaluated particles (EE1 frame)."""

    points_m: Array
    """Particles (p, 3), m."""
    surface: SurfaceSample
    """GPIS mean (p,), variance (p,) and gradient (p, 3)."""
    inward_normals: Array
    """Unit inward normals (p, 3)."""
    valid: NDArray[np.bool_]
    """Mask (p,): the gradient gives a usable normal."""
    forces: SupportForces
    """Chosen support forces and expected wrench norms."""
    origin: NDArray[np.int8]
    """:class:`ParticleOrigin` of each particle (p,)."""

    def __post_init__(self) -> None:
        if self.origin.shape != (len(self.points_m),):
            raise ShapeError(
                f"origin must have shape ({len(self.points_m)},), got {self.origin.shape}"
            )

    def __len__(self) -> int:
        return len(self.points_m)

    def is_from(self, origin: ParticleOrigin) -> NDArray[np.bool_]:
        """Mask (p,) of the particles of one origin."""
        return np.asarray(self.origin == origin, dtype=bool)

    @staticmethod
    def concat(parts: list[ParticleEvaluation]) -> ParticleEvaluation:
        """Stack evaluations of disjoint particle sets (their origins travel with them)."""

        def cat(get: Callable[[ParticleEvaluation], Array]) -> Array:
            return np.concatenate([get(p) for p in parts])

        return ParticleEvaluation(
            points_m=cat(lambda p: p.points_m),
            surface=SurfaceSample(
                mean=cat(lambda p: p.surface.mean),
                var=cat(lambda p: p.surface.var),
                grad=cat(lambda p: p.surface.grad),
            ),
            inward_normals=cat(lambda p: p.inward_normals),
            valid=np.concatenate([p.valid for p in parts]),
            forces=SupportForces(
                magnitudes_n=cat(lambda p: p.forces.magnitudes_n),
                forces_n=cat(lambda p: p.forces.forces_n),
                norm_ee1=cat(lambda p: p.forces.norm_ee1),
                norm_ee2=cat(lambda p: p.forces.norm_ee2),
                within_limits=np.concatenate([p.forces.within_limits for p in parts]),
            ),
            origin=np.concatenate([p.origin for p in parts]),
        )
