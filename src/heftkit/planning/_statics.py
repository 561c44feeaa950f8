"""Frictionless two-hand statics of a held object, vectorised over particles (paper Sec. V-B).

Frames and signs
----------------
Everything is expressed in the **EE1 frame**: the holding hand's sensor frame, origin at the
sensor (0, 0, 0); the COM, the contacts and the gravity vector are given in it. Wrenches are
6-vectors ``(f, τ)`` about the EE1 origin (the layout of :class:`heftkit.spatial.Wrench`).

* Gravity wrench ``w_g¹ = (m g, c × m g)``, COM ``c``, gravity vector ``g`` (m/s²).
* Support wrench of EE2 pushing with force ``f₂`` (on the object) at the particle ``x``:
  ``w_2¹ = (f₂, x × f₂)``. A frictionless point contact transmits ``f₂ = s n_in``, ``s ≥ 0``
  along the inward surface normal.
* Remainder at EE1 (the wrench EE1 applies to the object): ``w_r¹ = −w_g¹ − w_2¹``. Alone,
  EE1 carries ``−w_g¹``; its norm is the *initial* EE1 wrench norm.

The EE2 frame
-------------
EE2's frame has its **origin at the support point** ``x`` and its **z axis along the inward
normal** (the pushing direction); x and y complete a right-handed frame (see
:func:`ee2_rotations`). Norms of ``f`` and ``τ`` do not depend on the frame's orientation,
only on its origin. The wrench EE2 exchanges with the object, in its own frame, is
``Ad(T_ee1_ee2)ᵀ w_2¹ = (Rᵀ f₂, 0)``: a frictionless contact carries no torque about the
contact point, so ``‖w_ee2‖ = ‖f₂‖ = s``. The paper writes ``w_r² = Ad_{g12}ᵀ w_r¹`` — EE1's
remainder re-expressed at EE2 (:func:`remainder_in_ee2`) — which is still EE1's wrench, not
a load EE2 carries, and vanishes together with ``w_r¹``; heftkit therefore scores EE2 by the
wrench it actually carries and keeps the paper's quantity for reference.

The wrench norm is ``‖w‖ = ‖f‖ + ‖τ‖ / L`` (:func:`wrench_norms`). The paper's
``‖f‖ + ‖τ‖`` (``L = 1 m``) adds N and N·m, so the split between force and torque depends
on the units and on where EE1's origin is; the planner's default ``L`` is EE1's torque limit
over its force limit, which makes the norm the hand's share of its capacity (in newtons of
its force limit): a torque counts as much as the force that loads the wrist as heavily.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit._validation import as_array
from heftkit.errors import InvalidValueError, PlausibilityError, ShapeError

__all__ = [
    "check_gravity",
    "ee2_rotations",
    "gravity_wrench",
    "remainder_in_ee2",
    "remainder_wrench_ee1",
    "support_wrench",
    "wrench_in_ee2",
    "wrench_norms",
]

Array = NDArray[np.float64]


def _points(value: ArrayLike, name: str) -> Array:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[None, :]
    return as_array(arr, (None, 3), name)


def check_gravity(
    gravity_mps2: ArrayLike,
    expected_mps2: float | None = None,
    rel_tolerance: float = 0.02,
) -> tuple[Array, float]:
    """The gravity vector (3,) in EE1, m/s², checked, and its magnitude ``‖g‖``.

    The one check every planning entry point runs on a gravity vector.

    Parameters
    ----------
    gravity_mps2 : array_like, shape (3,)
        Gravity in EE1, m/s².
    expected_mps2
        The magnitude the payload estimate was computed with
        (:attr:`~heftkit.estimation.PayloadEstimate.gravity_mps2`); None: not checked.
    rel_tolerance
        Largest accepted ``|‖g‖ − expected| / expected``.

    Raises
    ------
    ShapeError
        If it is not a 3-vector.
    InvalidValueError
        If it is non-finite or the zero vector.
    PlausibilityError
        If its magnitude is not within ``rel_tolerance`` of ``expected_mps2``.
    """
    g = as_array(gravity_mps2, (3,), "gravity_mps2")
    g_norm = float(np.linalg.norm(g))
    if not g_norm > 0:
        raise InvalidValueError(f"gravity_mps2 must not be the zero vector, got {g.tolist()}")
    if expected_mps2 is not None and abs(g_norm - expected_mps2) > rel_tolerance * expected_mps2:
        raise PlausibilityError(
            f"|gravity_mps2| = {g_norm:.6g} m/s² differs from the estimate's gravity "
            f"{expected_mps2:.6g} m/s² by more than {100 * rel_tolerance:g} % (a unit vector "
            "or a wrong unit would scale every force); pass the gravity vector in m/s², or "
            "raise PlannerConfig.gravity_rel_tolerance to override"
        )
    return g, g_norm


def gravity_wrench(mass_kg: ArrayLike, com_m: ArrayLike, gravity_mps2: ArrayLike) -> Array:
    """Gravity wrench(es) ``w_g¹ = (m g, c × m g)`` about the EE1 origin.

    Parameters
    ----------
    mass_kg
        Mass, scalar or (k,), kg.
    com_m
        COM (3,) or (k, 3) in the EE1 frame, m.
    gravity_mps2
        Gravity vector (3,) in the EE1 frame, m/s².

    Returns
    -------
    ndarray
        (6,) for a scalar mass and a (3,) COM, else (k, 6).
    """
    g = as_array(gravity_mps2, (3,), "gravity_mps2")
    single = np.ndim(mass_kg) == 0 and np.ndim(com_m) == 1
    m = np.atleast_1d(np.asarray(mass_kg, dtype=np.float64))
    c = _points(com_m, "com_m")
    if m.ndim != 1 or (len(m) != len(c) and len(m) != 1 and len(c) != 1):
        raise ShapeError(f"mass_kg {m.shape} and com_m {c.shape} do not broadcast")
    if not np.all(np.isfinite(m)):
        raise InvalidValueError(f"mass_kg must be finite, got {m}")
    f = m[:, None] * g[None, :]
    f, c = np.broadcast_arrays(f, c)
    w = np.concatenate([f, np.cross(c, f)], axis=1)
    return w[0] if single else w


def support_wrench(points_m: ArrayLike, forces_n: ArrayLike) -> Array:
    """Wrenches ``(f, x × f)`` (p, 6) of point forces ``forces_n`` (p, 3) at ``points_m`` (p, 3)."""
    x = _points(points_m, "points_m")
    f = _points(forces_n, "forces_n")
    if x.shape != f.shape:
        raise ShapeError(f"points_m {x.shape} and forces_n {f.shape} must match")
    return np.concatenate([f, np.cross(x, f)], axis=1)


def remainder_wrench_ee1(gravity_w: ArrayLike, support_w: ArrayLike) -> Array:
    """EE1's remainder ``w_r¹ = −w_g¹ − w_2¹`` (p, 6): gravity wrench (6,), supports (p, 6)."""
    wg = as_array(gravity_w, (6,), "gravity_w")
    w2 = np.asarray(support_w, dtype=np.float64)
    if w2.ndim == 1:
        w2 = w2[None, :]
    w2 = as_array(w2, (None, 6), "support_w")
    return -wg[None, :] - w2


def wrench_norms(wrenches: ArrayLike, torque_length_m: float = 1.0) -> Array:
    """Norms ``‖f‖ + ‖τ‖ / L`` of wrenches (..., 6), shape (...), N.

    ``L = 1 m`` is the paper's ``‖f‖ + ‖τ‖``; the planner's default ``L`` is EE1's torque
    limit over its force limit (:attr:`heftkit.planning.ForceConfig.norm_length_m`).
    """
    w = np.asarray(wrenches, dtype=np.float64)
    if w.shape[-1:] != (6,):
        raise ShapeError(f"wrenches must have shape (..., 6), got {w.shape}")
    if not torque_length_m > 0:
        raise InvalidValueError(f"torque_length_m must be > 0, got {torque_length_m!r}")
    return np.asarray(
        np.linalg.norm(w[..., :3], axis=-1) + np.linalg.norm(w[..., 3:], axis=-1) / torque_length_m,
        dtype=np.float64,
    )


def ee2_rotations(inward_normals: ArrayLike) -> Array:
    """Orientations ``R_ee1_ee2`` (p, 3, 3) of EE2 frames whose z axis is the inward normal.

    The x axis is the EE1 x axis (or, when the normal is within 45° of it, the EE1 y axis)
    made orthogonal to z; y = z × x. Any such choice gives the same norms.

    Parameters
    ----------
    inward_normals
        Unit inward normals (p, 3) (or (3,)) in the EE1 frame.
    """
    z = _points(inward_normals, "inward_normals")
    lengths = np.linalg.norm(z, axis=1)
    if np.any(np.abs(lengths - 1.0) > 1e-6):
        raise InvalidValueError(f"inward_normals must be unit vectors, got lengths {lengths}")
    helper = np.zeros_like(z)
    use_y = np.abs(z[:, 0]) > np.sqrt(0.5)
    helper[~use_y, 0] = 1.0
    helper[use_y, 1] = 1.0
    x = helper - np.sum(helper * z, axis=1, keepdims=True) * z
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=2)


def wrench_in_ee2(wrenches_ee1: ArrayLike, points_m: ArrayLike, rotations: ArrayLike) -> Array:
    """Express wrenches given in EE1 in the EE2 frames: ``w² = Ad(T_ee1_ee2)ᵀ w¹``.

    With ``T_ee1_ee2 = (R, x)`` this is ``(Rᵀ f, Rᵀ (τ − x × f))`` — the vectorised form of
    :func:`heftkit.spatial.transform_wrench`.

    Parameters
    ----------
    wrenches_ee1
        Wrenches (p, 6) about the EE1 origin.
    points_m
        EE2 origins (p, 3) in EE1, m.
    rotations
        EE2 orientations ``R_ee1_ee2`` (p, 3, 3).

    Returns
    -------
    ndarray
        Wrenches (p, 6) about the EE2 origins, in EE2 axes.
    """
    w = np.asarray(wrenches_ee1, dtype=np.float64)
    w = as_array(w[None, :] if w.ndim == 1 else w, (None, 6), "wrenches_ee1")
    x = _points(points_m, "points_m")
    R = np.asarray(rotations, dtype=np.float64)
    R = as_array(R[None] if R.ndim == 2 else R, (None, 3, 3), "rotations")
    if not len(w) == len(x) == len(R):
        raise ShapeError(f"wrenches {w.shape}, points {x.shape}, rotations {R.shape} must match")
    f = w[:, :3]
    tau = w[:, 3:] - np.cross(x, f)
    return np.concatenate([np.einsum("pji,pj->pi", R, f), np.einsum("pji,pj->pi", R, tau)], axis=1)


def remainder_in_ee2(
    gravity_w: ArrayLike, points_m: ArrayLike, forces_n: ArrayLike, rotations: ArrayLike
) -> Array:
    """The paper's literal ``w_r² = Ad_{g12}ᵀ w_r¹`` (p, 6): EE1's remainder seen at EE2."""
    w_r1 = remainder_wrench_ee1(gravity_w, support_wrench(points_m, forces_n))
    return wrench_in_ee2(w_r1, points_m, rotations)
