"""Checks that the planner's inputs can be physically right, before any particle is drawn.

Each raises :class:`~heftkit.errors.PlausibilityError` naming the offending value and what
to do about it: an estimate EE1 could not be holding alone (the estimate was made while it
did), and contacts that do not lie around EE1's origin (the hand holds the object, so its
origin is on the surface; contacts in the object's or the world's frame are not). The
gravity check lives with the statics (:func:`~heftkit.planning._statics.check_gravity`).
"""

from __future__ import annotations

import numpy as np

from heftkit.errors import InvalidValueError, PlausibilityError
from heftkit.estimation import PayloadEstimate
from heftkit.planning._config import HandLimits
from heftkit.planning._statics import gravity_wrench
from heftkit.surface import SurfaceModel

__all__ = ["check_estimate", "check_grasp_on_surface"]


def check_estimate(estimate: PayloadEstimate, gravity_mps2: np.ndarray, ee1: HandLimits) -> None:
    """Refuse a payload EE1 could not be holding alone within its force and torque limits.

    Raises
    ------
    InvalidValueError
        If the mass is not positive.
    PlausibilityError
        If the weight ``m ‖g‖`` exceeds ``ee1.max_force_n`` or the gravity torque
        ``‖c × m g‖`` exceeds ``ee1.max_torque_nm`` (at the posterior mean).
    """
    if not estimate.mass_kg > 0:
        raise InvalidValueError(f"estimated mass must be > 0, got {estimate.mass_kg!r} kg")
    w = gravity_wrench(estimate.mass_kg, estimate.com_m, gravity_mps2)
    force, torque = float(np.linalg.norm(w[:3])), float(np.linalg.norm(w[3:]))
    if force > ee1.max_force_n or torque > ee1.max_torque_nm:
        raise PlausibilityError(
            f"the estimate ({estimate.mass_kg:.6g} kg, COM {np.round(estimate.com_m, 4).tolist()}"
            f" m) puts {force:.4g} N and {torque:.4g} N·m on EE1, beyond its limits "
            f"({ee1.max_force_n:g} N, {ee1.max_torque_nm:g} N·m) while it holds the object "
            "alone: the estimate cannot be right, or ForceConfig.ee1 does not describe the hand"
        )


def check_grasp_on_surface(model: SurfaceModel, max_offset_m: float) -> None:
    """Refuse a surface model whose surface does not pass near EE1's origin (the grasp).

    Raises
    ------
    PlausibilityError
        If the origin is outside the model's domain or ``|μ(0)| > max_offset_m``.
    """
    origin = np.zeros((1, 3))
    hint = (
        "are the contacts in the EE1 frame (the holding hand's sensor frame)? If they are, "
        "none is near enough the hand for the model to reach it: touch nearer the grasp"
    )
    if not bool(np.asarray(model.in_domain(origin), dtype=bool)[0]):
        raise PlausibilityError(
            f"EE1's origin (the grasp) is outside the surface model's domain: {hint}"
        )
    mu = float(np.asarray(model.predict(origin, return_var=False).mean)[0])
    if not abs(mu) <= max_offset_m:
        raise PlausibilityError(
            f"the surface model puts EE1's origin (the grasp, which lies on the object) "
            f"{mu:+.3f} m off the surface, beyond DecisionConfig.max_grasp_offset_m = "
            f"{max_offset_m:g} m: {hint}"
        )
